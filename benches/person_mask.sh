#!/usr/bin/env bash
# The built-in detector's person mask in the segmentation (BENCHMARKS.md, "The person mask"):
# each synthetic clip filmed by `synth --images` (3 views of 240x192, the JPEGs encoded lossless
# with ffmpeg, no plates: the background is learnt from the recording, the hard case), segmented
# without the detector and with it for each --seg-person-mask; `segment` prints the masks' IoU
# with the rendered ones (silhouettes/).
#   bash benches/person_mask.sh BINARY [SEED...]      (default seeds: 1 2)
# CLIPS overrides the clips (default: run walk jump spin roll of ../shared/data/motions).
set -euo pipefail
bin=$(realpath "${1:?usage: person_mask.sh BINARY [SEED...]}")
shift
seeds=("${@:-1 2}")
read -r -a seeds <<<"${seeds[*]}"
here=$(cd "$(dirname "$0")" && pwd)
motions=${MOTIONS:-$here/../../shared/data/motions}
work=${WORK:-$(mktemp -d)}
iou() { grep -o 'IoU with .*: mean [0-9.]*, worst [0-9.]*' | sed 's/IoU with [^:]*: //'; }
for clip in ${CLIPS:-run walk jump spin roll}; do
  for seed in "${seeds[@]}"; do
    img=$work/$clip-$seed/img vid=$work/$clip-$seed/vid
    [ -d "$img" ] || "$bin" synth --motion "$motions/deepmimic_$clip.bvh" --out "$img" --cameras 3 --width 240 --height 192 --images --seed "$seed" >/dev/null
    if [ ! -d "$vid" ]; then
      mkdir -p "$vid/videos"
      cp "$img/calibration.toml" "$vid/"
      cp -r "$img/silhouettes" "$vid/"
      for c in "$img"/images/*; do
        ffmpeg -v error -y -framerate 25 -i "$c/%06d.jpg" -c:v ffv1 "$vid/videos/${c##*/}.mkv"
      done
    fi
    echo "$clip seed $seed, no detector: $("$bin" segment "$vid" --out "$work/$clip-$seed/none" --force --detector none | iou)"
    for use in none area within union only; do
      # The detector's folder (pose/ beside --out) is made once and reused by the later modes.
      echo "$clip seed $seed, detector, mask $use: $("$bin" segment "$vid" --out "$work/$clip-$seed/$use" --force --seg-person-mask "$use" 2>/dev/null | iou)"
    done
  done
done
echo "work: $work"
