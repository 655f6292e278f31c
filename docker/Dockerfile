# Tandem server image: a build stage with the toolchain and -dev packages, a runtime stage with only the
# shared libraries the binaries load (tandem-server, tandem, tandem-cell, and tandem-web with its built page
# in /opt/tandem/share/tandem-web: run it with --entrypoint /opt/tandem/bin/tandem-web). Build from the repository root:
#   buildah bud --isolation chroot --format docker -f docker/Dockerfile -t tandem .
#   docker build -f docker/Dockerfile -t tandem .
# (--format docker keeps the HEALTHCHECK; buildah's default OCI format drops it.)

# ---- build ------------------------------------------------------------------------------------------
FROM debian:bookworm-slim AS build

# scripts/setup's list without what only tests, benchmarks and developers need (gtest/gmock, benchmark,
# ccache, git, sqlite3, Python and Node clients). OMPL's CMake config links Boost serialization/filesystem/
# system and ODE without the package pulling them in; find_package(gRPC CONFIG) needs
# protobuf-compiler-grpc's plugins.
RUN apt-get update -q \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends \
      build-essential cmake ninja-build pkg-config libssl-dev \
      libgrpc++-dev libgrpc-dev protobuf-compiler-grpc protobuf-compiler libprotobuf-dev \
      libompl-dev libboost-serialization-dev libboost-filesystem-dev libboost-system-dev libode-dev \
      libfcl-dev liburdfdom-dev libeigen3-dev libsqlite3-dev \
      libcli11-dev libspdlog-dev libsqlitecpp-dev libcpp-httplib-dev \
      nodejs npm \
 && rm -rf /var/lib/apt/lists/*

WORKDIR /src
COPY . .
# The web page's build tools (esbuild, TypeScript), pinned by its lock file; only the built page ships. A
# network that reaches the npm registry through a TLS-inspecting proxy needs its CA: pass the certificates
# as the build secret `ca` (scripts/image passes the host's bundle); without it the image's own CAs are used.
RUN --mount=type=secret,id=ca cd client/web/page \
 && if [ -s /run/secrets/ca ]; then export NODE_EXTRA_CA_CERTS=/run/secrets/ca; fi \
 && npm ci --no-audit --no-fund --loglevel=error

# Empty: Ninja's default (cores + 2). Set it lower on small machines, e.g. --build-arg JOBS=2.
ARG JOBS=
RUN cmake -S . -B /build -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_INSTALL_PREFIX=/opt/tandem \
      -DTANDEM_BUILD_TESTS=OFF -DTANDEM_BUILD_BENCH=OFF \
 && cmake --build /build --target tandem-server tandem tandem-cell tandem-web ${JOBS:+--parallel "$JOBS"} \
 && cmake --install /build --prefix /opt/tandem --strip

# ---- runtime ----------------------------------------------------------------------------------------
FROM debian:bookworm-slim

# OCI labels: what the image is and which commit it was built from (scripts/image passes them).
ARG VERSION=0.1.0
ARG REVISION=unknown
ARG CREATED=unknown
LABEL org.opencontainers.image.title="tandem" \
      org.opencontainers.image.description="gRPC planning service for human-robot collaborative work cells" \
      org.opencontainers.image.version="$VERSION" \
      org.opencontainers.image.revision="$REVISION" \
      org.opencontainers.image.created="$CREATED" \
      org.opencontainers.image.base.name="debian:bookworm-slim"

# The runtime packages behind the -dev packages above (libompl-dev 1.5.2 -> libompl16, liburdfdom-dev ->
# liburdfdom-model3.0, ...); each pulls in its own dependencies (libgrpc29, abseil, c-ares, re2, libccd2,
# liboctomap, console-bridge, tinyxml). libsqlitecpp-dev is a static library: nothing to install for it.
RUN apt-get update -q \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends \
      libgrpc++1.51 libprotobuf32 libsqlite3-0 libspdlog1.10 libfmt9 libcpp-httplib0.11 \
      libompl16 libode8 libfcl0.7 liburdfdom-model3.0 \
      libboost-serialization1.74.0 libboost-filesystem1.74.0 libboost-system1.74.0 \
 && rm -rf /var/lib/apt/lists/*

# A fixed, numeric non-root user: Kubernetes' runAsNonRoot can only verify a numeric USER, and the
# manifests' runAsUser/fsGroup 10001 match it.
RUN groupadd --system --gid 10001 tandem \
 && useradd --system --uid 10001 --gid 10001 --home-dir /var/lib/tandem --no-create-home \
      --shell /usr/sbin/nologin tandem \
 && install -d -o tandem -g tandem -m 0750 /var/lib/tandem

COPY --from=build /opt/tandem /opt/tandem

ENV PATH=/opt/tandem/bin:$PATH \
    TANDEM_DB=/var/lib/tandem/tandem.db \
    TANDEM_LISTEN=0.0.0.0:50051
# Declared after the directory is created and owned by tandem, so a fresh volume starts out owned by it.
VOLUME /var/lib/tandem
WORKDIR /var/lib/tandem
USER 10001:10001
EXPOSE 50051 8080

# The CLI exits 0 only when the server's overall health status is SERVING. It checks the default port:
# change it here too if TANDEM_LISTEN moves the server elsewhere.
HEALTHCHECK --interval=15s --timeout=5s --start-period=20s --retries=3 \
  CMD ["/opt/tandem/bin/tandem", "--server", "127.0.0.1:50051", "health"]

# Exec form: the server is PID 1 and gets SIGTERM directly, which it handles with a graceful shutdown.
ENTRYPOINT ["/opt/tandem/bin/tandem-server"]
