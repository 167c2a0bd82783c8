#!/usr/bin/env bash
# Shared set-up for scripts/demo and scripts/test: install missing Debian packages, then
# configure and build Glint (Release) into build/. Source it; it defines glint_setup.
set -euo pipefail

GLINT_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# Everything Glint needs to build and test, from Debian 12.
GLINT_PACKAGES=(
  build-essential cmake ninja-build pkg-config
  libembree-dev libopenimageio-dev libopencv-core-dev openimageio-tools libopenexr-dev libdeflate-dev libisal-dev libpng-dev libjpeg-dev
  nlohmann-json3-dev libtinygltf-dev libtbb-dev libglm-dev libcli11-dev libfmt-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libchealpix-dev zlib1g-dev libopencolorio-dev
  python3 python3-jsonschema assimp-testmodels chromium
)

glint_missing_packages() {
  local missing=()
  for p in "${GLINT_PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  echo "${missing[@]:-}"
}

glint_install_packages() {
  local missing
  missing="$(glint_missing_packages)"
  [ -z "$missing" ] && return 0
  if [ "$(id -u)" -eq 0 ]; then
    echo "glint: installing missing packages: $missing" >&2
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    # shellcheck disable=SC2086
    apt-get install -y -qq $missing >&2
  else
    echo "glint: missing packages. Run:" >&2
    echo "  sudo apt-get update && sudo apt-get install -y $missing" >&2
    exit 1
  fi
}

# glint_build DIR [cmake args...]: configure and build into DIR.
glint_build() {
  local dir="$1"; shift
  cmake -S "$GLINT_ROOT" -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=Release "$@" >&2
  cmake --build "$dir" -j2 >&2
}

glint_setup() {
  glint_install_packages
  glint_build "$GLINT_ROOT/build" "$@"
}
