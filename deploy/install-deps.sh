#!/usr/bin/env bash
# Installs the Debian 12 packages AToM Gym builds and runs with. Idempotent: prints
# nothing and changes nothing when every package is already installed.
set -euo pipefail

packages=(
  # toolchain
  g++ cmake ninja-build pkg-config
  # libraries
  libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler libabsl-dev
  libeigen3-dev libbox2d-dev libgtest-dev libgmock-dev libbenchmark-dev
  nlohmann-json3-dev libcli11-dev libcairo2-dev
  # python client, plots and their tests (Debian's packages; PyPI is not used)
  python3 python3-grpcio python3-protobuf python3-numpy python3-matplotlib python3-pytest
  # the PPO example and its smoke test (clients/python/examples/train_ppo.py; CPU PyTorch 1.13)
  python3-torch
  # tests: TLS certificates generated at test time; the deployment manifests' YAML check
  openssl python3-yaml
)

missing=()
for p in "${packages[@]}"; do
  status=$(dpkg-query -W -f='${db:Status-Status}' "$p" 2>/dev/null || true)
  [[ "$status" == installed ]] || missing+=("$p")
done
[[ ${#missing[@]} -eq 0 ]] && exit 0

echo "install-deps: installing ${missing[*]}" >&2
sudo=()
[[ $(id -u) -eq 0 ]] || sudo=(sudo)
export DEBIAN_FRONTEND=noninteractive
"${sudo[@]}" apt-get update -qq
"${sudo[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
