# AToM Gym with Docker Compose: the server, and a benchmark job that runs the paper's
# experiments against it through the three gRPC services.
#
#   docker compose -f deploy/compose.yaml up --build --abort-on-container-exit bench
#   docker compose -f deploy/compose.yaml run --rm bench --scenario doorway --seeds 3 …
#   docker compose -f deploy/compose.yaml down -v
#   podman-compose -f deploy/compose.yaml up -d atomd     (podman-compose 1.0.3; ./run image-check)
#
# The results (metrics.csv, episodes.jsonl, rounds.jsonl, summary.json) land in the
# `bench-out` volume: docker compose -f deploy/compose.yaml cp bench:/out ./out
name: atom-gym

services:
  atomd:
    build:
      context: ..
      dockerfile: deploy/Dockerfile
    image: atom-gym:latest
    # Appended to the image's ENTRYPOINT (atomd --listen 0.0.0.0:50051).
    command: ["--workers", "2", "--idle-timeout", "600", "--shutdown-grace", "30"]
    ports:
      - "127.0.0.1:50051:50051"  # host access from this machine only
    healthcheck:
      test: ["CMD", "atom-health", "--address", "127.0.0.1:50051", "--timeout", "3"]
      interval: 5s
      timeout: 5s
      retries: 10
      start_period: 5s
    stop_signal: SIGTERM
    stop_grace_period: 40s  # > --shutdown-grace: in-flight calls finish, then exit 0
    restart: unless-stopped

  bench:
    build:
      context: ..
      dockerfile: deploy/Dockerfile
    image: atom-gym:latest
    depends_on:
      atomd:
        condition: service_healthy
    entrypoint: ["atom-bench"]
    command: ["--server", "atomd:50051", "--scenario", "all", "--seeds", "1", "--no-plots", "--out", "/out"]
    volumes:
      - bench-out:/out
    restart: "no"

volumes:
  bench-out: {}
