#!/usr/bin/env bash
# Takes per hour of `vk-posetrack batch`: four synthetic takes (the built-in walk, 8 frames each,
# 6 views of 240x192, four stretches of it), tracked with the defaults by each setting in turn in
# one call, so that the settings' figures are same-machine ratios:
#   bash benches/batch.sh BINARY WORKDIR [NAME:FLAGS ...]   (default: 1 and 2 CPU workers)
# Prints per setting the wall time, takes per hour and the summary's load / track / write seconds.
set -euo pipefail
bin=$(realpath "${1:?usage: batch.sh BINARY WORKDIR [NAME:FLAGS...]}")
work=${2:?work folder}
shift 2
settings=("${@:-cpu1:--backend cpu --workers 1}" )
[ $# -gt 0 ] || settings+=("cpu2:--backend cpu --workers 2")
mkdir -p "$work"
cd "$work"
rm -f takes.toml
for i in 0 1 2 3; do
  [ -d "cap$i" ] || "$bin" synth --out "cap$i" --cameras 6 --width 240 --height 192 --frames "$((8 * i))..$((8 * i + 8))" >/dev/null
  printf '[[take]]\nname = "t%s"\ncapture = "cap%s"\n\n' "$i" "$i" >>takes.toml
done
"$bin" --version
for s in "${settings[@]}"; do
  name=${s%%:*}
  rm -rf "runs_$name"
  start=$(date +%s.%N)
  # shellcheck disable=SC2086
  "$bin" batch takes.toml --out "runs_$name" ${s#*:} >/dev/null 2>"$name.log" || { echo "$name failed:"; tail -3 "$name.log"; continue; }
  wall=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN {printf "%.1f", b - a}')
  sums=$(grep -o '"\(load\|track\|write\)_s": [0-9.e-]*' "runs_$name/batch.json" | awk -F': ' '{t[$1]+=$2} END {printf "load %.1f s, track %.1f s, write %.1f s", t["\"load_s\""], t["\"track_s\""], t["\"write_s\""]}')
  echo "$name (${s#*:}): 4 takes of 8 frames in $wall s wall: $(awk -v w="$wall" 'BEGIN {printf "%.0f", 4 * 3600 / w}') takes per hour; summed over takes: $sums"
done
