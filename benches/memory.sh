#!/usr/bin/env bash
# Peak memory against the take's length (BENCHMARKS.md, "Memory against the take's length"): a
# capture at 200 and 2,000 frames (10 synthetic frames repeated as links), loaded and one frame
# benchmarked, for each binary given:
#   bash benches/memory.sh WORKDIR BINARY...
# KIND=masks (default): silhouettes/, 10 views of 720x576. KIND=images: images/ with background
# plates, segmented on loading, 4 views of 720x576 (a load segments every frame, 8,000 images at
# 2,000 frames).
set -euo pipefail
work=${1:?usage: memory.sh WORKDIR BINARY...}
shift
[ $# -gt 0 ] || { echo "name at least one binary" >&2; exit 2; }
kind=${KIND:-masks}
case $kind in
masks) folder=silhouettes ext=png synth=(--cameras 10) ;;
images) folder=images ext=jpg synth=(--cameras 4 --images) ;;
*) echo "KIND: masks or images" >&2; exit 2 ;;
esac
work=$work/$kind
mkdir -p "$work"
base=$work/base
[ -d "$base" ] || "$1" synth --out "$base" "${synth[@]}" --width 720 --height 576 --frames 0..10 >/dev/null
for n in 200 2000; do
  cap=$work/cap$n
  [ -d "$cap" ] && continue
  mkdir -p "$cap/$folder"
  cp "$base/calibration.toml" "$base/body.toml" "$cap/"
  [ "$kind" = images ] && cp -r "$base/background" "$cap/"
  for c in "$base/$folder"/*; do
    mkdir -p "$cap/$folder/${c##*/}"
    for ((i = 0; i < n; i++)); do
      ln -s "$(realpath "$c/$(printf %06d $((i % 10))).$ext")" "$cap/$folder/${c##*/}/$(printf %06d "$i").$ext"
    done
  done
done
for bin in "$@"; do
  for n in 200 2000; do
    /usr/bin/time -f "$bin, $kind, $n frames: max RSS %M KB, %e s" "$bin" bench "$work/cap$n" --backends cpu --reps 1 --track-frames 1 \
      >/dev/null 2>"$work/time.txt" || { tail -3 "$work/time.txt"; exit 1; }
    tail -1 "$work/time.txt"
  done
done
