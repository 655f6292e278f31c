# Tandem with Docker Compose (or podman-compose), from the repository root:
#   docker compose -f deploy/compose.yaml up -d --build
name: tandem
services:
  tandem:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: tandem:0.1.0
    # Published on the host's loopback only. Inside the container the server listens on 0.0.0.0, which it
    # refuses in plaintext without --insecure: fine here, where only this host can reach the port. For a
    # plant network use TLS and tokens instead (deploy/README.md, "TLS and roles").
    ports:
      - "127.0.0.1:50051:50051"
    # In-flight calls (a plan, a worker's report) get 25 s of the 30 s stop grace below to finish.
    command: ["--shutdown-grace", "25", "--insecure"]
    environment:
      TANDEM_LOG_LEVEL: info
    volumes:
      # The scene database; survives container re-creation.
      - tandem-data:/var/lib/tandem
    healthcheck:
      test: ["CMD", "/opt/tandem/bin/tandem", "--server", "127.0.0.1:50051", "health"]
      interval: 15s
      timeout: 5s
      start_period: 20s
      retries: 3
    restart: unless-stopped
    # Time for the graceful shutdown on SIGTERM before Compose sends SIGKILL.
    stop_grace_period: 30s
  # The browser console (/) and worker screen (/worker/<id>): a caller of the server's API like any other.
  tandem-web:
    image: tandem:0.1.0
    depends_on:
      - tandem
    entrypoint: ["/opt/tandem/bin/tandem-web"]
    command: ["--server", "tandem:50051", "--listen", "0.0.0.0:8080"]
    ports:
      - "127.0.0.1:8080:8080"
    healthcheck:
      test: ["CMD", "/usr/bin/env", "bash", "-c", "exec 3<>/dev/tcp/127.0.0.1/8080 && printf 'GET /healthz HTTP/1.0\\r\\n\\r\\n' >&3 && grep -q ok <&3"]
      interval: 15s
      timeout: 5s
      retries: 3
    restart: unless-stopped
volumes:
  tandem-data:
