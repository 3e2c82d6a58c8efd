#!/usr/bin/env bash
# Builds hoikit's Debian packages: setup + release build (scripts/build.sh release), then
# `cpack -G DEB` in build/release, into dist/ (or --out DIR):
#   hoikit_<version>_amd64.deb      the tools, apps, desktop entries, man pages, share/hoikit
#   hoikit-dev_<version>_amd64.deb  libraries, headers, CMake package (find_package(hoikit))
# Prints each package's size and Depends. Install: sudo apt install ./dist/hoikit_*_amd64.deb
#
# Usage: bash scripts/package.sh [--out DIR] [--no-build] [--chroot-test]
#   --no-build     package the binaries already in build/release
#   --chroot-test  also install hoikit into a fresh Debian 12 root (debootstrap --variant=minbase
#                  bookworm, then apt-get install of the .deb inside it, which downloads its
#                  runtime dependencies) and run hoi-store init, hoi-eval --help and the apps'
#                  --help there. Needs root and network access to the Debian mirror; takes minutes.
set -euo pipefail
cd "$(dirname "$0")/.."
out=dist build=1 chroot_test=0
while [ $# -gt 0 ]; do
  case "$1" in
    --out) out="$2"; shift 2 ;;
    --no-build) build=0; shift ;;
    --chroot-test) chroot_test=1; shift ;;
    -h|--help) sed -n '2,15p' "$0"; exit 0 ;;
    *) echo "package: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
[ "$build" = 0 ] || bash scripts/build.sh release
[ -f build/release/CPackConfig.cmake ] || { echo "package: build/release is not configured (run without --no-build)" >&2; exit 1; }
mkdir -p "$out"
out="$(cd "$out" && pwd)"
(cd build/release && cpack -G DEB -B "$out/cpack") > "$out/cpack.log" 2>&1 ||
  { cat "$out/cpack.log"; echo "package: cpack failed" >&2; exit 1; }
mv "$out"/cpack/*.deb "$out/"
rm -rf "$out/cpack"
for deb in "$out"/hoikit_*.deb "$out"/hoikit-dev_*.deb; do
  echo "$deb: $(du -k "$deb" | cut -f1) KiB (installed $(dpkg-deb -f "$deb" Installed-Size) KiB)"
  echo "  Depends: $(dpkg-deb -f "$deb" Depends)"
done

if [ "$chroot_test" = 1 ]; then
  [ "$(id -u)" -eq 0 ] || { echo "package: --chroot-test needs root" >&2; exit 1; }
  command -v debootstrap > /dev/null || apt-get install -y -qq --no-install-recommends debootstrap
  root="$(mktemp -d "${TMPDIR:-/tmp}/hoikit-chroot.XXXXXX")"
  trap 'umount "$root/proc" 2>/dev/null || true; rm -rf "$root"' EXIT
  t0=$(date +%s)
  debootstrap --variant=minbase bookworm "$root" http://deb.debian.org/debian > "$out/debootstrap.log" 2>&1 ||
    { tail -20 "$out/debootstrap.log"; echo "package: debootstrap failed" >&2; exit 1; }
  t1=$(date +%s)
  cp "$out"/hoikit_*.deb "$root/tmp/hoikit.deb"
  mount -t proc proc "$root/proc"
  chroot "$root" bash -euo pipefail -c '
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends /tmp/hoikit.deb > /tmp/apt.log
    cd /tmp
    hoi-store --version
    hoi-store init t.hoidb > /dev/null && hoi-store status t.hoidb | head -3
    for t in hoi-eval hoi-filter hoi-align; do "$t" --help > /dev/null; echo "$t --help ok"; done'
  t2=$(date +%s)
  umount "$root/proc"
  echo "chroot test OK: debootstrap $((t1 - t0)) s, apt-get install + runs $((t2 - t1)) s," \
       "root $(du -sh "$root" | cut -f1) ($(du -sh "$root/var/cache/apt/archives" | cut -f1) of it downloaded packages)"
fi
