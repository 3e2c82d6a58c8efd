#!/usr/bin/env bash
# The Debian packages: cpack -G DEB from the build folder into a temporary folder; checks the
# packages' fields (computed runtime dependencies, hoikit-dev's dependencies) and contents;
# then installs hoikit with dpkg -i into a throw-away copy of this machine (an overlay of / in
# a private mount namespace, the overlay's upper layer on tmpfs, the source tree and build
# folder hidden) and runs hoi-store init/status, hoi-eval --help and the apps' --help there.
# The real system is not changed. (A debootstrap'ed Debian 12 root would download ~0.5 GB of
# Qt/VTK/OpenCV runtime packages per run: scripts/package.sh --chroot-test does that.)
# Usage: package_test.sh BUILD_DIR SOURCE_DIR PROJECT_VERSION
BUILD=$1 SRC=$2 VERSION=$3
source "$(dirname "$0")/common.sh"
out="$hoi_tmp/packages"
(cd "$BUILD" && cpack -G DEB -B "$out" > "$hoi_tmp/cpack.log" 2>&1) || { cat "$hoi_tmp/cpack.log"; fail "cpack -G DEB"; }
deb="$(ls "$out"/hoikit_"$VERSION"_*.deb)" || fail "no hoikit_${VERSION}_*.deb in $(ls "$out")"
dev="$(ls "$out"/hoikit-dev_"$VERSION"_*.deb)" || fail "no hoikit-dev_${VERSION}_*.deb in $(ls "$out")"
echo "$(basename "$deb"): $(stat -c %s "$deb") bytes; $(basename "$dev"): $(stat -c %s "$dev") bytes"
depends="$(dpkg-deb -f "$deb" Depends)"
echo "Depends: $depends"
names="$(tr ',' '\n' <<< "$depends" | awk '{print $1}')"
for lib in libc6 libstdc++6 libsqlite3-0 libzip4 libqt6widgets6 libopencv-core406 libvtk9.1 libspdlog1.10-fmt9 libfmt9 \
           libfcl0.7; do
  grep -qxF "$lib" <<< "$names" || fail "hoikit Depends lacks $lib (dpkg-shlibdeps): $depends"
done
# The CLIs link neither Qt nor VTK, but one package carries the apps too; no -dev package at run time.
! grep -q -- '-dev$' <<< "$names" || fail "hoikit depends on a -dev package: $depends"
grep -q 'hoikit (= '"$VERSION"')' <<< "$(dpkg-deb -f "$dev" Depends)" || fail "hoikit-dev does not depend on hoikit (= $VERSION)"
dpkg-deb -c "$deb" | awk '{print $6}' > "$hoi_tmp/tools.txt"
dpkg-deb -c "$dev" | awk '{print $6}' > "$hoi_tmp/dev.txt"
for f in ./usr/bin/hoi-store ./usr/bin/hoi-filter ./usr/bin/hoi-align ./usr/share/applications/hoi-filter.desktop \
         ./usr/share/applications/hoi-align.desktop ./usr/share/icons/hicolor/scalable/apps/hoi-align.svg \
         ./usr/share/man/man1/hoi-eval.1.gz ./usr/share/hoikit/body_parts.json ./usr/share/hoikit/schemas/0001_init.sql; do
  grep -qx "$f" "$hoi_tmp/tools.txt" || fail "hoikit lacks $f"
done
for f in ./usr/lib/cmake/hoikit/hoikitConfig.cmake ./usr/include/hoi/store/annotation_store.h ./usr/lib/libhoi_store.a; do
  grep -qx "$f" "$hoi_tmp/dev.txt" || fail "hoikit-dev lacks $f"
done
! grep -q '^\./usr/include\|\.a$' "$hoi_tmp/tools.txt" || fail "hoikit carries development files"

cp "$deb" "$hoi_tmp/hoikit.deb"
cat > "$hoi_tmp/in_root.sh" <<'ROOT'
set -euo pipefail
fail() { echo "FAIL: $*" >&2; exit 1; }
export PATH=/usr/sbin:/usr/bin:/sbin:/bin LC_ALL=C.UTF-8 DEBIAN_FRONTEND=noninteractive
! dpkg -s hoikit > /dev/null 2>&1 || fail "hoikit is already installed on this machine"
dpkg -i /tmp/hoikit-test/hoikit.deb > /tmp/hoikit-test/dpkg.log 2>&1 || { cat /tmp/hoikit-test/dpkg.log; fail "dpkg -i"; }
dpkg -s hoikit | grep -q '^Status: install ok installed' || fail "dpkg -s hoikit"
cd /tmp/hoikit-test
[ "$(command -v hoi-store)" = /usr/bin/hoi-store ] || fail "hoi-store is not /usr/bin/hoi-store"
hoi-store --version | grep -qx 'resources: /usr/share/hoikit' || fail "hoi-store --version: $(hoi-store --version)"
hoi-store init t.hoidb | grep -q '"created": true' || fail "hoi-store init"
hoi-store status t.hoidb | grep -q '^schema' || fail "hoi-store status"
for t in hoi-eval hoi-filter hoi-align; do "$t" --help > help.txt || fail "$t --help"; grep -q -- --version help.txt; done
grep -q 'Exec=hoi-filter %f' /usr/share/applications/hoi-filter.desktop || fail "hoi-filter.desktop Exec"
if command -v desktop-file-validate > /dev/null; then
  desktop-file-validate /usr/share/applications/hoi-filter.desktop /usr/share/applications/hoi-align.desktop ||
    fail "desktop-file-validate"
fi
if command -v man > /dev/null; then man -w hoi-eval | grep -q hoi-eval.1 || fail "man -w hoi-eval"; fi
dpkg -r hoikit > /dev/null 2>&1 || fail "dpkg -r hoikit"
[ ! -e /usr/bin/hoi-store ] || fail "dpkg -r left /usr/bin/hoi-store"
echo "package installed, run and removed in the overlay root"
ROOT
unshare -m -- bash -euo pipefail -c '
  T=$1 SRC=$2 BUILD=$3
  mkdir -p "$T/ov" "$T/root"
  mount -t tmpfs -o size=2g hoikit-overlay "$T/ov"
  mkdir -p "$T/ov/upper" "$T/ov/work"
  mount -t overlay overlay -o "lowerdir=/,upperdir=$T/ov/upper,workdir=$T/ov/work" "$T/root" ||
    { echo "FAIL: cannot mount an overlay of / (needs overlayfs)" >&2; exit 1; }
  # Hide the checkout and the build folder (absent from the overlay when on another mount).
  for d in "$SRC" "$BUILD"; do
    if [ -d "$T/root$d" ] && [ -n "$(ls -A "$T/root$d")" ]; then mount -t tmpfs -o size=1m hoikit-hidden "$T/root$d"; fi
  done
  mount -t proc proc "$T/root/proc"
  mount --rbind /dev "$T/root/dev"
  mkdir -p "$T/root/tmp/hoikit-test"
  cp "$T/hoikit.deb" "$T/in_root.sh" "$T/root/tmp/hoikit-test/"
  chroot "$T/root" bash /tmp/hoikit-test/in_root.sh
' hoikit-package-test "$hoi_tmp" "$SRC" "$BUILD"
[ ! -e /usr/bin/hoi-store ] || fail "the real system has /usr/bin/hoi-store after the test"
echo "package test OK"
