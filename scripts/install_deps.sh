#!/usr/bin/env bash
# Installs perch's build and test dependencies from Debian 12 packages.
# Idempotent: packages already installed are left alone. Works as root or via sudo.
# Then vendors three.js (for perch report's 3D view) into third_party/three/ of the
# checkout from the npm registry, once per pinned version; the build embeds it.
set -euo pipefail

THREE_VERSION=0.160.0
THREE_DIR="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)/third_party/three"

PACKAGES=(
  build-essential cmake ninja-build pkg-config git clang-format
  libeigen3-dev libceres-dev libgoogle-glog-dev libgflags-dev libsuitesparse-dev
  libopencv-dev libpcl-dev libopengv-dev
  libyaml-cpp-dev libgtest-dev libgmock-dev libbenchmark-dev libcli11-dev nlohmann-json3-dev
  slurm-wlm munge  # perch study --scheduler slurm and its single-node test cluster
  chromium         # the headless-browser tests of perch report's HTML pages
)

# three.js comes from the npm registry; Debian's npm only when no npm is on PATH.
command -v npm >/dev/null || PACKAGES+=(npm)

missing=()
for pkg in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$pkg")
  fi
done

install_packages() {
  if [ ${#missing[@]} -eq 0 ]; then
    echo "install_deps: all ${#PACKAGES[@]} packages already installed"
    return
  fi
  local sudo=""
  if [ "$(id -u)" -ne 0 ]; then
    command -v sudo >/dev/null || { echo "install_deps: not root and sudo not found" >&2; exit 1; }
    sudo="sudo"
  fi
  echo "install_deps: installing ${#missing[@]} packages: ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get update -q
  $sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
}

# Keeps only the two modules perch embeds and the license; VERSION marks a finished copy.
vendor_three() {
  if [ "$(cat "$THREE_DIR/VERSION" 2>/dev/null)" = "$THREE_VERSION" ]; then
    echo "install_deps: three.js $THREE_VERSION already in $THREE_DIR"
    return
  fi
  tmp="$(mktemp -d)"
  trap 'rm -rf "$tmp"' EXIT
  (cd "$tmp" && npm pack --silent "three@$THREE_VERSION" >/dev/null)
  tar -xzf "$tmp/three-$THREE_VERSION.tgz" -C "$tmp" package/LICENSE \
    package/build/three.module.min.js package/examples/jsm/controls/OrbitControls.js
  rm -rf "$THREE_DIR"
  mkdir -p "$THREE_DIR"
  cp "$tmp/package/LICENSE" "$tmp/package/build/three.module.min.js" \
    "$tmp/package/examples/jsm/controls/OrbitControls.js" "$THREE_DIR/"
  echo "$THREE_VERSION" >"$THREE_DIR/VERSION"
  echo "install_deps: vendored three.js $THREE_VERSION into $THREE_DIR"
}

install_packages
vendor_three
