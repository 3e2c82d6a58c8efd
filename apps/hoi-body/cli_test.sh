#!/bin/sh
# End-to-end run of hoi-body: mannequin -> partmap -> forward (both frames) -> backfacing,
# plus the error path. Usage: cli_test.sh <hoi-body binary> <scratch folder> <testdata folder>
set -eu
BIN=$1
DIR=$2
DATA=$3
rm -rf "$DIR" && mkdir -p "$DIR"
"$BIN" --log-level warn mannequin --out "$DIR/m.npz"
"$BIN" --log-level warn partmap --model "$DIR/m.npz" --out "$DIR/parts.json"
grep -q '"format":"hoikit-partmap/1"' "$DIR/parts.json"
cat > "$DIR/p.json" <<'JSON'
{"root_pose": [[0.1, 0.2, 0.3]], "body_pose": [[0.5, 0, 0, 0, 0, 0, 0, 0, 0, 0.5, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]],
 "shape": [[1, 0, 0, 0, 0, 0, 0, 0, 0, 0]], "exp": [[0.5, 0, 0, 0, 0, 0, 0, 0, 0, 0]], "cam_trans": [0, 0.3, 25]}
JSON
HOI_SMPLX_MODEL="$DIR/m.npz" "$BIN" --log-level warn forward --params "$DIR/p.json" --out "$DIR/body.obj" --joints "$DIR/joints.json"
"$BIN" --log-level warn forward --model "$DIR/m.npz" --params "$DIR/p.json" --camera-frame --out "$DIR/cam.ply"
grep -q '"left_wrist"' "$DIR/joints.json"
test -s "$DIR/cam.ply"
"$BIN" --log-level warn backfacing --mesh "$DIR/body.obj" --params "$DIR/p.json" --out "$DIR/flags.npy"
head -c 6 "$DIR/flags.npy" | od -c | grep -q 'N   U   M   P   Y'
# Errors: a missing model file must fail and name the file.
if "$BIN" forward --model "$DIR/missing.npz" --params "$DIR/p.json" --out "$DIR/x.obj" 2> "$DIR/err.txt"; then
  echo "expected a failure" >&2
  exit 1
fi
grep -q "missing.npz" "$DIR/err.txt"
echo "hoi-body CLI OK"
