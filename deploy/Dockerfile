# syntax=docker/dockerfile:1
# AToM Gym container image: atomd (the gRPC server), atom-health (its health probe) and
# atom-bench (the benchmark driver), on Debian 12.
#
#   docker build -f deploy/Dockerfile -t atom-gym:latest .      (from the repository root)
#   docker run --rm -p 127.0.0.1:50051:50051 atom-gym:latest
#
# Stage 1 builds exactly as ./run does: the same package list (deploy/install-deps.sh, run as
# is) and the same CMake preset (release). Stage 2 holds the three binaries and their shared
# libraries only, runs as an unprivileged user, and checks itself through the gRPC health
# service. tests/server/deploy_check.py verifies these claims against ./run and ldd.

FROM debian:12 AS build
ENV DEBIAN_FRONTEND=noninteractive
WORKDIR /src
# The dependency layer first, so that source edits do not reinstall packages.
COPY deploy/install-deps.sh deploy/install-deps.sh
RUN deploy/install-deps.sh && rm -rf /var/lib/apt/lists/*
# Only what CMake reads: edits to ./run, deploy/ or the docs keep the compiled layer cached.
COPY CMakeLists.txt CMakePresets.json ./
COPY proto proto
COPY atom atom
COPY env env
COPY server server
COPY clients clients
COPY bench bench
COPY tests tests
# the CMake package template (configure_package_config_file runs at configure time)
COPY deploy/cmake deploy/cmake
RUN cmake --preset release \
 && cmake --build --preset release --target atomd atom-health atom-bench

FROM debian:12-slim AS runtime
# The shared libraries of the three binaries (every package ldd names; libc6/libgcc-s1 are in
# the base image). atom-bench's --render draws with Cairo and DejaVu Sans (fontconfig).
RUN apt-get update \
 && apt-get install -y --no-install-recommends \
      libabsl20220623 libbox2d2 libc-ares2 libgrpc++1.51 libgrpc29 libprotobuf32 libre2-9 libssl3 \
      libstdc++6 zlib1g \
      libcairo2 libbrotli1 libbsd0 libexpat1 libfontconfig1 libfreetype6 libmd0 libpixman-1-0 \
      libpng16-16 libx11-6 libxau6 libxcb-render0 libxcb-shm0 libxcb1 libxdmcp6 libxext6 libxrender1 \
      fonts-dejavu-core \
 && rm -rf /var/lib/apt/lists/*
RUN groupadd --system --gid 10001 atom \
 && useradd --system --uid 10001 --gid 10001 --no-create-home --home-dir /nonexistent --shell /usr/sbin/nologin atom \
 && mkdir -p /out && chown 10001:10001 /out
COPY --from=build /src/build/release/bin/atomd /src/build/release/bin/atom-health /src/build/release/bin/atom-bench /usr/local/bin/
USER 10001:10001
WORKDIR /out
EXPOSE 50051
# Debian 12 packages no grpc_health_probe: atom-health calls grpc.health.v1.Health/Check.
HEALTHCHECK --interval=10s --timeout=5s --start-period=5s --retries=3 \
  CMD ["atom-health", "--address", "127.0.0.1:50051", "--timeout", "3"]
# Extra arguments (docker run … IMAGE --workers 4) are appended to these.
ENTRYPOINT ["atomd", "--listen", "0.0.0.0:50051"]
