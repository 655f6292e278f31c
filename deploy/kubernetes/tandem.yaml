# Tandem on Kubernetes: one StatefulSet pod with its own persistent volume, a headless Service (the
# StatefulSet's stable network identity) and a ClusterIP Service for callers (MES, HMI, the CLI).
#   kubectl apply -f deploy/kubernetes/tandem.yaml
# The image is the one docker/Dockerfile builds; push it to a registry the cluster can pull from and set
# `image:` below accordingly.
#
# Callers reach it over TLS with a bearer token of their role (viewer, operator, admin). Make the two
# secrets first (deploy/README.md, "TLS and roles"):
#   kubectl create secret generic tandem-tls --from-file=tls.crt --from-file=tls.key --from-file=ca.crt
#   kubectl create secret generic tandem-tokens --from-file=tokens
# The server certificate must name 127.0.0.1 (IP SAN) for the in-pod health probes, and the Service's DNS
# names for callers.
apiVersion: v1
kind: Service
metadata:
  name: tandem-headless
  labels:
    app.kubernetes.io/name: tandem
spec:
  clusterIP: None
  selector:
    app.kubernetes.io/name: tandem
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
---
apiVersion: v1
kind: Service
metadata:
  name: tandem
  labels:
    app.kubernetes.io/name: tandem
spec:
  type: ClusterIP
  selector:
    app.kubernetes.io/name: tandem
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
      appProtocol: grpc
    # tandem-web, the browser console and worker screen (plain HTTP: put it behind the cluster's TLS
    # ingress; its pages send the user's bearer token).
    - name: http
      port: 8080
      targetPort: http
---
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: tandem
  labels:
    app.kubernetes.io/name: tandem
spec:
  # Exactly one replica: the scene lives in one SQLite file, and SQLite allows a single writer on a local
  # volume. More replicas would each get their own volume, i.e. their own diverging scene. Do not scale.
  replicas: 1
  serviceName: tandem-headless
  selector:
    matchLabels:
      app.kubernetes.io/name: tandem
  template:
    metadata:
      labels:
        app.kubernetes.io/name: tandem
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "9464"
        prometheus.io/path: /metrics
    spec:
      # The server drains in-flight calls on SIGTERM; give planning calls time to finish.
      terminationGracePeriodSeconds: 30
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        # The volume is made group-writable for the image's tandem group (gid 10001).
        fsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: tandem
          image: tandem:0.1.0
          imagePullPolicy: IfNotPresent
          # In-flight calls get 25 s of terminationGracePeriodSeconds (30) to finish before SIGKILL.
          args: ["--shutdown-grace", "25", "--tls-cert", "/etc/tandem/tls/tls.crt", "--tls-key", "/etc/tandem/tls/tls.key",
                 "--tokens", "/etc/tandem/tokens/tokens"]
          env:
            - name: TANDEM_LISTEN
              value: "0.0.0.0:50051"
            - name: TANDEM_DB
              value: /var/lib/tandem/tandem.db
            - name: TANDEM_LOG_LEVEL
              value: info
            # One JSON object per line for the cluster's log collector.
            - name: TANDEM_LOG_FORMAT
              value: json
            # Prometheus metrics (counts and times only, no credentials) on the pod's network.
            - name: TANDEM_METRICS_LISTEN
              value: "0.0.0.0:9464"
            # The in-pod health checks (probes below, the image's HEALTHCHECK) verify the server with it.
            - name: TANDEM_TLS_CA
              value: /etc/tandem/tls/ca.crt
          ports:
            - name: grpc
              containerPort: 50051
              protocol: TCP
            - name: metrics
              containerPort: 9464
              protocol: TCP
          # The probes call grpc.health.v1.Health/Check through the image's CLI, over TLS (the kubelet's
          # native gRPC probe speaks plaintext only). Readiness asks the overall status "": NOT_SERVING
          # while the scene database cannot be written (the pod leaves the Service until its storage is
          # fixed). Liveness asks "liveness": SERVING while the server runs; a restart would not fix a
          # storage fault, so liveness does not look at it. Health needs no role.
          readinessProbe:
            exec:
              command: ["/opt/tandem/bin/tandem", "--server", "127.0.0.1:50051", "--timeout", "4", "health"]
            periodSeconds: 5
            timeoutSeconds: 5
            failureThreshold: 3
          livenessProbe:
            exec:
              command: ["/opt/tandem/bin/tandem", "--server", "127.0.0.1:50051", "--timeout", "4", "health",
                        "--service", "liveness"]
            # Startup opens the database and runs its migrations before serving.
            initialDelaySeconds: 15
            periodSeconds: 10
            timeoutSeconds: 5
            failureThreshold: 3
          resources:
            # Planning (timeline search, OMPL) is CPU-bound and runs per call.
            requests:
              cpu: 500m
              memory: 512Mi
            limits:
              cpu: "2"
              memory: 2Gi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: data
              mountPath: /var/lib/tandem
            # SQLite may put temporary files in /tmp; the root filesystem is read-only.
            - name: tmp
              mountPath: /tmp
            - name: tls
              mountPath: /etc/tandem/tls
              readOnly: true
            - name: tokens
              mountPath: /etc/tandem/tokens
              readOnly: true
        # The browser's way in: calls the server beside it over the pod's loopback, with TLS, like any caller.
        - name: tandem-web
          image: tandem:0.1.0
          imagePullPolicy: IfNotPresent
          command: ["/opt/tandem/bin/tandem-web", "--server", "127.0.0.1:50051", "--listen", "0.0.0.0:8080",
                    "--tls-ca", "/etc/tandem/tls/ca.crt"]
          ports:
            - name: http
              containerPort: 8080
              protocol: TCP
          readinessProbe:
            httpGet:
              path: /healthz
              port: http
            periodSeconds: 10
          livenessProbe:
            httpGet:
              path: /healthz
              port: http
            periodSeconds: 20
          resources:
            requests:
              cpu: 50m
              memory: 64Mi
            limits:
              cpu: 500m
              memory: 256Mi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: tls
              mountPath: /etc/tandem/tls
              readOnly: true
      volumes:
        - name: tmp
          emptyDir: {}
        - name: tls
          secret:
            secretName: tandem-tls
            defaultMode: 0440
        - name: tokens
          secret:
            secretName: tandem-tokens
            defaultMode: 0440
  volumeClaimTemplates:
    - metadata:
        name: data
      spec:
        accessModes: ["ReadWriteOnce"]
        resources:
          requests:
            storage: 1Gi
---
# The one pod runs the cell's executions: a voluntary disruption (a node drain, a cluster upgrade) must not
# stop it in the middle of one. With one replica, minAvailable 1 refuses every eviction: drain the node
# after the cell is idle, by deleting the pod yourself (kubectl delete pod tandem-0); the StatefulSet
# brings it back with its volume, and executions in progress are reported INTERRUPTED.
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: tandem
  labels:
    app.kubernetes.io/name: tandem
spec:
  minAvailable: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: tandem
