#!/usr/bin/env bash
# The exports' smoothing (BENCHMARKS.md, "The exports' filter"): each clip filmed at 6 views of
# 240x192 (its first FRAMES frames, masks), tracked on the CPU backend at each seed with the
# default filter, then scored as tracked and as exported (`eval --exported`: the filtered poses):
# the mean error of Table 3's 16 joints and their jitter (mean frame-to-frame acceleration).
# One line per clip and seed: clip seed raw_cm filtered_cm raw_jitter filtered_jitter.
#   bash benches/filter.sh BINARY [SEED...]      (default seeds: 1 2)
# CLIPS overrides the clips (default: every clip of ../shared/data/motions), FRAMES the frames
# (default 0..24), FILTER_FLAGS the filter (default: none given, the default filter).
set -euo pipefail
bin=$(realpath "${1:?usage: filter.sh BINARY [SEED...]}")
shift
seeds=("${@:-1 2}")
read -r -a seeds <<<"${seeds[*]}"
here=$(cd "$(dirname "$0")" && pwd)
motions=${MOTIONS:-$here/../../shared/data/motions}
work=${WORK:-$(mktemp -d)}
clips=${CLIPS:-$(cd "$motions" && ls deepmimic_*.bvh | sed 's/deepmimic_//; s/\.bvh//')}
score() { "$bin" eval "$1" --capture "$2" --json "${@:3}" | python3 -c 'import json,sys; e=json.load(sys.stdin); print("%.3f %.3f" % (e["mean_cm"], e["jitter_cm"]))'; }
for clip in $clips; do
  cap=$work/$clip
  [ -d "$cap" ] || "$bin" synth --motion "$motions/deepmimic_$clip.bvh" --out "$cap" --cameras 6 --width 240 --height 192 --frames "${FRAMES:-0..24}" >/dev/null
  for seed in "${seeds[@]}"; do
    run=$work/$clip-s$seed
    # A finished run in WORK is scored again, not tracked again.
    # shellcheck disable=SC2086
    [ -f "$run/poses.json" ] || "$bin" track "$cap" --out "$run" --backend cpu --seed "$seed" --force ${FILTER_FLAGS:-} >/dev/null 2>&1
    read -r raw rawj <<<"$(score "$run" "$cap")"
    read -r flt fltj <<<"$(score "$run" "$cap" --exported)"
    echo "$clip $seed $raw $flt $rawj $fltj"
  done
done
echo "work: $work"
