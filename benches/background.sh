#!/usr/bin/env bash
# The background from the recording (BENCHMARKS.md, "A background from the recording"): the
# synthetic run of tests/videos.rs (the DeepMimic run filmed by `synth --images`, 3 views of
# 240x192, encoded lossless with ffmpeg, no plates), segmented with the mode at each radius and with
# the median; `segment` prints the masks' IoU with the rendered ones (silhouettes/).
#   bash benches/background.sh BINARY [RADIUS...]      (default radii: 5 6 8 10 12 18 25 35)
# MOTION=clip.bvh films another clip instead of the run. KEYPOINTS=1 also writes the ground truth's
# keypoints as a detector gives them (`synth --keypoints`) and segments with them as well
# (`segment --keypoints`: the detected person left out of the background). SEG_ARGS adds segment
# flags to every run (e.g. SEG_ARGS="--seg-person-radius 0.2" or "--seg-close 4").
# With DEMO=../shared/data/pose2sim_demo, also the real recording's masks at each radius, into
# $WORK/demo-R/ to look at (it has no masks to score them against).
set -euo pipefail
read -r -a seg_args <<<"${SEG_ARGS:-}"
bin=$(realpath "${1:?usage: background.sh BINARY [RADIUS...]}")
shift
radii=("${@:-5 6 8 10 12 18 25 35}")
read -r -a radii <<<"${radii[*]}"
here=$(cd "$(dirname "$0")" && pwd)
work=${WORK:-$(mktemp -d)}
img=$work/img vid=$work/vid
kp=()
[ -n "${KEYPOINTS:-}" ] && kp=(--keypoints)
[ -d "$img" ] || "$bin" synth --motion "${MOTION:-$here/../tests/data/video/deepmimic_run.bvh}" --out "$img" --cameras 3 --width 240 --height 192 --images "${kp[@]}" >/dev/null
if [ ! -d "$vid" ]; then
  mkdir -p "$vid/videos"
  cp "$img/calibration.toml" "$vid/"
  cp -r "$img/silhouettes" "$vid/"
  for c in "$img"/images/*; do
    ffmpeg -v error -y -framerate 25 -i "$c/%06d.jpg" -c:v ffv1 "$vid/videos/${c##*/}.mkv"
  done
fi
for r in "${radii[@]}"; do
  echo "mode, radius $r: $("$bin" segment "$vid" --out "$work/m$r" --force --seg-mode-radius "$r" "${seg_args[@]}" | grep -o 'IoU with .*: mean [0-9.]*, worst [0-9.]*')"
  if [ -n "${KEYPOINTS:-}" ]; then
    echo "mode, radius $r, the person left out: $("$bin" segment "$vid" --out "$work/k$r" --force --seg-mode-radius "$r" --keypoints "$img/keypoints" "${seg_args[@]}" | grep -o 'IoU with .*: mean [0-9.]*, worst [0-9.]*')"
  fi
done
echo "median: $("$bin" segment "$vid" --out "$work/median" --force --background median | grep -o 'IoU with .*: mean [0-9.]*, worst [0-9.]*')"
if [ -n "${DEMO:-}" ]; then
  for r in "${radii[@]}"; do
    "$bin" segment "$DEMO" --out "$work/demo-$r" --force --seg-mode-radius "$r" | tail -1
  done
fi
echo "work: $work"
