#!/usr/bin/env bash
# Installs the Debian 12 packages AToM Gym builds and runs with. Idempotent: prints
# nothing and changes nothing when every package is already installed.
#
#   deploy/install-deps.sh          the build and test packages (./run, the Dockerfile's build stage)
#   deploy/install-deps.sh train    CPU PyTorch for ./run train and the PPO smoke test of ./run test
#   deploy/install-deps.sh image    the container tools of ./run image / image-check
#   deploy/install-deps.sh sanitize clang with its sanitizer and libFuzzer runtimes (./run sanitize, ./run fuzz)
#   deploy/install-deps.sh lint     clang-format and clang-tidy (the format check of ./run test, ./run format, ./run tidy)
set -euo pipefail

set_name=${1:-build}
case "$set_name" in
  build) ;;
  train) ;;
  image) ;;
  sanitize) ;;
  lint) ;;
  *) echo "install-deps: unknown package set '$set_name' (build, train, image, sanitize or lint)" >&2; exit 2 ;;
esac

build_packages=(
  # toolchain
  g++ cmake ninja-build pkg-config
  # libraries
  libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler libabsl-dev
  libeigen3-dev libbox2d-dev libgtest-dev libgmock-dev libbenchmark-dev
  nlohmann-json3-dev libcli11-dev libcairo2-dev
  # python client, plots and their tests (Debian's packages; PyPI is not used)
  python3 python3-grpcio python3-protobuf python3-numpy python3-matplotlib python3-pytest python3-h2
  # tests: TLS certificates generated at test time; the deployment manifests' YAML check
  openssl python3-yaml
)

train_packages=(
  # the PPO example and its smoke test (clients/python/examples/train_ppo.py; CPU PyTorch 1.13)
  python3-torch
)

image_packages=(
  # podman with runc (Debian's default crun fails here: "cgroups in hybrid mode not
  # supported"), podman-compose for deploy/compose.yaml, debootstrap for the base images
  podman runc podman-compose debootstrap
  # pods (kube play, podman-compose) need a pause image; podman builds it locally from catatonit
  catatonit
  # the TLS step of deploy/image-check.sh makes its certificates with openssl
  openssl
)

sanitize_packages=(
  # the asan-ci / tsan-ci presets and the fuzz targets: clang 14, its ASan/UBSan/TSan and
  # libFuzzer runtimes, llvm-symbolizer for the reports' stacks
  clang libclang-rt-14-dev llvm
)

lint_packages=(
  # .clang-format and .clang-tidy at the repository's root
  clang-format clang-tidy
)

case "$set_name" in
  build) packages=("${build_packages[@]}") ;;
  train) packages=("${train_packages[@]}") ;;
  image) packages=("${image_packages[@]}") ;;
  sanitize) packages=("${sanitize_packages[@]}") ;;
  lint) packages=("${lint_packages[@]}") ;;
esac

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
# Wait up to 10 minutes for another apt/dpkg run on this machine to finish instead of failing.
lock=(-o DPkg::Lock::Timeout=600)
"${sudo[@]}" apt-get "${lock[@]}" update -qq
"${sudo[@]}" apt-get "${lock[@]}" install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
