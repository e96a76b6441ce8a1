#!/bin/sh
# The README's main command runs `voicepuppet demo`: check it writes a sane trajectory.
set -eu
cli="$1"
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
export GST_REGISTRY="$dir/registry.bin"

"$cli" demo -o "$dir/t.csv" --seconds 4 --print-pipeline > "$dir/log"
cat "$dir/log"
grep -q 'vpviterbi' "$dir/log"
rows=$(($(wc -l < "$dir/t.csv") - 1))
# 4 s at 30000/1001 fps = 120 frames
[ "$rows" -eq 120 ] || { echo "expected 120 rows, got $rows"; exit 1; }
cols=$(head -1 "$dir/t.csv" | tr ',' '\n' | wc -l)
[ "$cols" -eq $((3 + 136)) ] || { echo "expected 139 columns, got $cols"; exit 1; }
# the generating states are recovered well (the built-in voice states are well separated)
pct=$(sed -n 's/.*recovered \([0-9.]*\)%.*/\1/p' "$dir/log")
awk -v p="$pct" 'BEGIN { exit !(p >= 90) }' || { echo "state recovery only $pct%"; exit 1; }
# a different output rate
"$cli" demo -o "$dir/t60.csv" --seconds 2 --framerate 60/1 > /dev/null
rows=$(($(wc -l < "$dir/t60.csv") - 1))
[ "$rows" -eq 121 ] || { echo "expected 121 rows at 60 fps (60 frames of 1/29.97 s), got $rows"; exit 1; }
# bad input: a clear error and a non-zero status
if "$cli" demo -o "$dir/x.csv" --puppet /nonexistent.puppet 2> "$dir/err"; then
  echo "demo accepted a missing puppet"; exit 1
fi
grep -q 'nonexistent.puppet' "$dir/err"
# out-of-range options: a usage error (2) at once, no pipeline that never starts
for opt in "--framerate abc" "--framerate 0/1" "--framerate 1/2" "--framerate 1000001/1" \
    "--latency -5" "--latency 100000000" "--exaggeration -3" "--exaggeration nan"; do
  set +e
  # shellcheck disable=SC2086
  timeout 20 "$cli" demo -o "$dir/x.csv" --seconds 1 $opt 2> "$dir/err"
  st=$?
  set -e
  [ "$st" -eq 2 ] || { echo "demo $opt exited $st, expected 2"; cat "$dir/err"; exit 1; }
done
# a puppet path with a space reaches the elements whole
"$cli" make-puppet -o "$dir/my puppet.puppet" > /dev/null
"$cli" demo -p "$dir/my puppet.puppet" -o "$dir/sp.csv" --seconds 1 > /dev/null
[ "$(($(wc -l < "$dir/sp.csv") - 1))" -eq 30 ] || { echo "demo with a spaced puppet path"; exit 1; }
echo ok
