#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Installs every Debian 12 package twincal builds, tests and plots with, then the npm
# packages of the HTML report (web/package-lock.json, `npm ci`).
# Idempotent: packages already present are left as they are.
set -euo pipefail

packages=(
  build-essential cmake pkg-config ninja-build git
  clang libclang-rt-14-dev llvm  # sanitize.sh: ASan, UBSan, libFuzzer, llvm-symbolizer
  libeigen3-dev
  libbullet-dev libbullet-extras-dev
  liburdfdom-dev liburdfdom-headers-dev libtinyxml-dev
  libassimp-dev
  libsuitesparse-dev
  libceres-dev
  liblbfgspp-dev
  libcli11-dev libyaml-cpp-dev nlohmann-json3-dev libsqlite3-dev sqlite3 libspdlog-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  python3 python3-matplotlib python3-numpy python3-sklearn python3-threadpoolctl
  libopenblas0-pthread libopenblas-pthread-dev
  hyperfine
  pybind11-dev python3-pybind11 python3-pytest
  slurm-wlm munge
  chromium
)
# The HTML report's bundler and browser test run on node; a machine with node and npm from
# elsewhere (e.g. NodeSource) keeps them, Debian's would conflict with it.
if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
  packages+=(nodejs npm)
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages already installed"
else
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
  echo "setup: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# npm packages pinned by web/package-lock.json (three.js, urdf-loader, plotly.js, esbuild,
# puppeteer-core) into web/node_modules; skipped when that lock file is already installed.
web="$(cd "$(dirname "$0")/../web" && pwd)"
stamp="$web/node_modules/.twincal-installed-lock.json"
if [ -f "$stamp" ] && cmp -s "$stamp" "$web/package-lock.json"; then
  echo "setup: web/node_modules up to date"
else
  echo "setup: npm ci in web/"
  (cd "$web" && npm ci --no-audit --no-fund)
  cp "$web/package-lock.json" "$stamp"
fi
