#!/bin/sh
# docs/elements.md must match gst-inspect-1.0 of the build.
set -eu
src="$1"; build="$2"
tmp=$(mktemp)
trap 'rm -f "$tmp"' EXIT
"$src/tools/gen-element-docs.sh" "$build" "$tmp"
if ! diff -u "$src/docs/elements.md" "$tmp"; then
  echo "docs/elements.md is stale: run tools/gen-element-docs.sh $build"
  exit 1
fi
