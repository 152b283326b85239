#!/usr/bin/env bash
# Peak memory against the take's length (BENCHMARKS.md, "Memory against the take's length"): a
# capture of masks, 10 views of 720x576, at 200 and 2,000 frames (10 synthetic frames repeated as
# links), loaded and one frame benchmarked, for each binary given:
#   bash benches/memory.sh WORKDIR BINARY...
set -euo pipefail
work=${1:?usage: memory.sh WORKDIR BINARY...}
shift
[ $# -gt 0 ] || { echo "name at least one binary" >&2; exit 2; }
mkdir -p "$work"
base=$work/base
[ -d "$base" ] || "$1" synth --out "$base" --cameras 10 --width 720 --height 576 --frames 0..10 >/dev/null
for n in 200 2000; do
  cap=$work/cap$n
  [ -d "$cap" ] && continue
  mkdir -p "$cap/silhouettes"
  cp "$base/calibration.toml" "$base/body.toml" "$cap/"
  for c in "$base"/silhouettes/*; do
    mkdir -p "$cap/silhouettes/${c##*/}"
    for ((i = 0; i < n; i++)); do
      ln -s "$(realpath "$c/$(printf %06d $((i % 10))).png")" "$cap/silhouettes/${c##*/}/$(printf %06d "$i").png"
    done
  done
done
for bin in "$@"; do
  for n in 200 2000; do
    /usr/bin/time -f "$bin, $n frames: max RSS %M KB, %e s" "$bin" bench "$work/cap$n" --backends cpu --reps 1 --track-frames 1 \
      >/dev/null 2>"$work/time.txt" || { tail -3 "$work/time.txt"; exit 1; }
    tail -1 "$work/time.txt"
  done
done
