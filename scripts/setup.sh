#!/usr/bin/env bash
# Installs the Debian 12 packages hoikit needs. Idempotent: when every package is
# already installed it only runs `dpkg-query` and exits in well under a second.
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build ccache pkg-config git
  libeigen3-dev libfmt-dev libspdlog-dev nlohmann-json3-dev libcli11-dev
  libsqlite3-dev sqlite3 libpq-dev postgresql libzip-dev zipcmp zipmerge ziptool zlib1g-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libassimp-dev libfcl-dev libnanoflann-dev
  libopencv-dev
  qt6-base-dev libgl-dev libvtk9-dev
  xvfb xauth
  slurm-wlm munge
  help2man dpkg-dev file desktop-file-utils
  clang-14 libclang-rt-14-dev clang-format-14 clang-tidy-14
  chromium
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#PACKAGES[@]} packages present"
  exit 0
fi

echo "setup: installing ${#missing[@]} missing packages: ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
echo "setup: done"
