#!/usr/bin/env bash
# The jawad split study (docs/validation.md, "What makes the column split"):
# each config here is `dem config ucs-jawad` with one change; this runs them
# one after another on one thread and copies each run's failed sample and
# crack-map row into docs/figures/.
#
#   bench/split_study/run.sh [NAME ...]    (default: every config here)
#
# Environment: DEM (the binary; default target/release/dem, or
# $CARGO_TARGET_DIR/release/dem), OUT (default out/split-study).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
dem="${DEM:-${CARGO_TARGET_DIR:-$repo/target}/release/dem}"
out="${OUT:-out/split-study}"
mkdir -p "$out"
names=("$@")
if [ ${#names[@]} -eq 0 ]; then
  for f in "$here"/*.toml; do names+=("$(basename "$f" .toml)"); done
fi
for name in "${names[@]}"; do
  echo "== $name ($(date -u +%H:%M:%S))"
  if ! "$dem" ucs --config "$here/$name.toml" --out "$out/$name" --threads 1 --quiet --overwrite; then
    # detection_1_2_to_20pct blows up in its collapse (docs/validation.md): no figures.
    echo "$name: the run failed; its outputs so far are in $out/$name" >&2
    continue
  fi
  cp "$out/$name/failed_sample.png" "$repo/docs/figures/ucs_split_${name}_failed_sample.png"
  cp "$out/$name/crack_maps_by_strain.png" "$repo/docs/figures/ucs_split_${name}_crack_maps.png"
done
