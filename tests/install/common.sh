# Shared by the install tests (sourced). Usage in a test: source common.sh; then
#   hoi_tmp       a fresh temporary folder outside the source tree (removed on exit)
#   hoi_hidden CMD...  runs CMD with SRC hidden (an empty tmpfs over it, private mount namespace)
#   fail MSG      prints "FAIL: MSG" and exits 1
set -euo pipefail
fail() { echo "FAIL: $*" >&2; exit 1; }
if [ "$(id -u)" -ne 0 ] || ! unshare -m true 2>/dev/null; then
  echo "SKIP: needs root and unshare -m (private mount namespaces) to hide the source tree" >&2
  exit 77
fi
hoi_tmp="$(mktemp -d "${TMPDIR:-/tmp}/hoikit-install-test.XXXXXX")"
case "$hoi_tmp" in "$SRC"/*) fail "TMPDIR ($hoi_tmp) is inside the source tree $SRC" ;; esac
trap 'rm -rf "$hoi_tmp"' EXIT
hoi_hidden() {
  unshare -m -- bash -c 'set -e; mount --make-rprivate / 2>/dev/null || true; mount -t tmpfs -o size=1m hoikit-hidden "$0"
                         [ -z "$(ls -A "$0")" ] || { echo "source tree still visible" >&2; exit 1; }; exec "$@"' "$SRC" "$@"
}
