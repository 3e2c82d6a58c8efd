#!/usr/bin/env bash
# cmake --install into a temporary prefix, then the installed tools with the source tree hidden:
# --version (version and the resource folder they found: <prefix>/share/hoikit), hoi-store
# init/status, every tool's --help, HOI_RESOURCE_DIR errors; the installed files' layout.
# Usage: install_test.sh BUILD_DIR SOURCE_DIR PROJECT_VERSION
BUILD=$1 SRC=$2 VERSION=$3
source "$(dirname "$0")/common.sh"
P="$hoi_tmp/prefix"
cmake --install "$BUILD" --prefix "$P" > "$hoi_tmp/install.log" || { cat "$hoi_tmp/install.log"; fail "cmake --install"; }

tools=(hoi-store hoi-synth hoi-coarse hoi-optimize hoi-eval hoi-body hoi-filter hoi-align)
for f in "${tools[@]/#/bin/}" share/hoikit/body_parts.json share/hoikit/optimizer/default.json \
         share/hoikit/optimizer/presets/full.json share/hoikit/schemas/0001_init.sql \
         share/hoikit/schemas/manifest.schema.json share/hoikit/schemas/store_show.schema.json \
         share/applications/hoi-filter.desktop share/applications/hoi-align.desktop \
         share/icons/hicolor/scalable/apps/hoi-filter.svg share/mime/packages/hoikit.xml \
         share/man/man1/hoi-store.1.gz share/man/man1/hoi-align.1.gz share/doc/hoikit/metrics.md \
         include/hoi/core/version.h include/hoi/metrics/contact.h lib/libhoi_core.a lib/libhoi_metrics.a \
         lib/cmake/hoikit/hoikitConfig.cmake lib/cmake/hoikit/hoikitConfigVersion.cmake; do
  [ -e "$P/$f" ] || fail "not installed: $f"
done
# Every migration the store embeds is installed (same file set as schemas/).
diff <(cd "$SRC/schemas" && ls ./*.sql ./*.json) <(cd "$P/share/hoikit/schemas" && ls ./*.sql ./*.json) ||
  fail "share/hoikit/schemas differs from schemas/"
zcat "$P/share/man/man1/hoi-eval.1.gz" | grep -q '^\.SH OPTIONS\|^\.SH DESCRIPTION' || fail "hoi-eval.1 has no sections"
zcat "$P/share/man/man1/hoi-eval.1.gz" | grep -qF -- '\fB\-\-methods\fR' || fail "hoi-eval.1 lacks --methods from --help"
# Nothing installed refers to the build or source tree (the man pages, desktop entries, CMake files).
if grep -rl --exclude='*.a' --exclude-dir=bin -e "$SRC" "$P" > "$hoi_tmp/refs.txt"; then
  cat "$hoi_tmp/refs.txt"; fail "installed files name the source tree $SRC"
fi

cat > "$hoi_tmp/run.sh" <<RUN
set -euo pipefail
fail() { echo "FAIL: \$*" >&2; exit 1; }
cd "$hoi_tmp"
for t in ${tools[*]}; do
  out="\$("$P/bin/\$t" --version)" || fail "\$t --version failed"
  grep -qx "\$t $VERSION\( (git .*)\)\?" <<< "\$(head -n1 <<< "\$out")" || fail "\$t --version: \$out"
  grep -qx "resources: $P/share/hoikit" <<< "\$out" || fail "\$t did not find $P/share/hoikit: \$out"
  "$P/bin/\$t" --help > help.txt || fail "\$t --help failed"
  grep -q -- --version help.txt || fail "\$t --help lacks --version"
done
"$P/bin/hoi-store" init s.hoidb > init.json || fail "hoi-store init"
grep -q '"created": true' init.json || fail "hoi-store init did not create: \$(cat init.json)"
"$P/bin/hoi-store" status s.hoidb > status.txt || fail "hoi-store status"
grep -q '^hoi-store    $VERSION' status.txt || fail "status lacks the version: \$(cat status.txt)"
"$P/bin/hoi-optimize" s.hoidb --out opt --print-config --preset gs-only > config.json || fail "hoi-optimize --print-config"
grep -q '"iterations"' config.json || fail "hoi-optimize --print-config: \$(cat config.json)"
# HOI_RESOURCE_DIR overrides the search, and a wrong one is reported by name.
out="\$(HOI_RESOURCE_DIR=$hoi_tmp/nowhere "$P/bin/hoi-store" --version)"
grep -qx "resources: not found (searched $hoi_tmp/nowhere)" <<< "\$(tail -n1 <<< "\$out")" || fail "HOI_RESOURCE_DIR: \$out"
# A copy of bin/ without share/ next to it finds nothing (no fallback to a compiled-in path).
mkdir -p lone/bin && cp "$P/bin/hoi-store" lone/bin/
grep -q '^resources: not found' <<< "\$(lone/bin/hoi-store --version)" || fail "lone/bin/hoi-store found resources"
echo "installed tools OK"
RUN
hoi_hidden bash "$hoi_tmp/run.sh"
echo "install test OK ($P)"
