#!/usr/bin/env bash
# The accuracy suite over every clip, for several settings, in one call (on a GPU, or the CPU backend
# with --backend cpu in FLAGS):
#   bash benches/accuracy.sh BINARY MOTIONS FORM [VARIANTS...]
#   bash .dev/vk-run bash benches/accuracy.sh .dev/vk-posetrack .dev/motions full default paper
# FORM: full | quick | small. Each VARIANT is a name from the table below, or NAME:FLAGS (the flags
# of eval-suite, for example "dice8:--fitness dice --first-starts 8"). Every table goes into
# $OUT/accuracy.md, every suite.json and every clip's poses into $OUT/suites.tar.gz. LIMIT_S, if
# set, cuts each variant off after that many seconds (its table is then missing, and says so).
set -uo pipefail
bin=${1:?usage: accuracy.sh BINARY MOTIONS FORM [VARIANTS...]}
motions=${2:?motions folder}
form=${3:?full, quick or small}
shift 3
out=${OUT:-/tmp/out}
mkdir -p "$out"
declare -A flags=(
  [default]=""
  [paper]="--limb-steps in-turn --carry off --first-steps paper --first-keep 1 --torso-root false --rebase false --fitness overlap --passes 1 --first-passes 1 --first-starts 1 --predict false --motion-spread 0 --recover-drop 0"
  [old-default]="--limb-steps in-turn --carry off --passes 2 --first-steps paper --first-keep 1 --torso-root false --rebase false --fitness overlap --first-starts 1 --predict false --motion-spread 0 --recover-drop 0"
  [overlap]="--fitness overlap"
  [dice]="--fitness dice"
  [iou]="--fitness iou"
  [no-predict]="--predict false"
  [no-motion-spread]="--motion-spread 0"
  [no-recover]="--recover-drop 0"
  [one-start]="--first-starts 1"
  [p30]="--particles 30"
  [p100]="--particles 100"
  [p300]="--particles 300"
  [realtime]="--preset realtime"
  [accurate]="--preset accurate"
  [seed2]="--seed 2"
  [paper-root]="--torso-root false --limb-steps in-turn --carry off --passes 2"
  [first-paper]="--first-steps paper --first-keep 1"
  [first-root]="--first-steps root"
  [first-both]="--first-steps both"
  [s4]="--first-starts 4"
  [s12]="--first-starts 12"
  [s12-both]="--first-starts 12 --first-steps both"
  [both-k2]="--first-steps both --first-keep 2"
  [s12-both-k3]="--first-starts 12 --first-steps both --first-keep 3"
  [fp4]="--first-passes 4"
  [fp4-both]="--first-passes 4 --first-steps both"
  [side-by-side]="--limb-steps side-by-side"
  [side-by-side-seed2]="--limb-steps side-by-side --seed 2"
  # The searches of BENCHMARKS.md, "Out of the trap", each spelled out in full (the 11-step table
  # is in-turn; two passes were the default before), so that a name means the same search
  # whatever today's default is.
  [old-search]="--limb-steps in-turn --carry off --passes 2"
  [carry-later]="--limb-steps in-turn --passes 2 --carry later"
  [carry-all]="--limb-steps in-turn --passes 2 --carry all"
  [whole]="--limb-steps whole --carry off --passes 2"
  [whole-later]="--limb-steps whole --carry later --passes 2"
  [whole-all]="--limb-steps whole --carry all --passes 2"
  [whole-p20-all]="--limb-steps whole --carry all --passes 2 --particles 20"
  [whole-both]="--limb-steps whole --carry both --passes 2"
  [whole-p3-later]="--limb-steps whole --carry later --passes 3"
  [whole-p3-all]="--limb-steps whole --carry all --passes 3"
  [whole-p3-both]="--limb-steps whole --carry both --passes 3"
  [whole-p4-later]="--limb-steps whole --carry later --passes 4"
  [whole-p4-all]="--limb-steps whole --carry all --passes 4"
  [whole-p4-both]="--limb-steps whole --carry both --passes 4"
  [rt-old-search]="--preset realtime --limb-steps in-turn --carry off"
  [rt-whole]="--preset realtime --limb-steps whole --carry off"
  [rt-whole-all]="--preset realtime --limb-steps whole --carry all"
  [rt-whole-both]="--preset realtime --limb-steps whole --carry both"
)
variants=()
for v in "${@:-default}"; do
  if [[ $v == *:* ]]; then
    flags[${v%%:*}]=${v#*:}
    v=${v%%:*}
  fi
  [ -n "${flags[$v]+x}" ] || { echo "unknown variant $v" >&2; exit 2; }
  variants+=("$v")
done
work=$(mktemp -d)
for v in "${variants[@]}"; do
  echo "== $v: ${flags[$v]}" | tee -a "$out/accuracy.md"
  start=$(date +%s)
  # shellcheck disable=SC2086
  ${LIMIT_S:+timeout "$LIMIT_S"} "$bin" eval-suite "$motions" --form "$form" --out "$work/$v" ${flags[$v]} 2>"$work/$v.log" | tee -a "$out/accuracy.md"
  rc=${PIPESTATUS[0]}
  [ "$rc" = 124 ] && echo "($v: cut off after ${LIMIT_S} s, no table)" | tee -a "$out/accuracy.md"
  echo "($v: $(( $(date +%s) - start )) s wall)" | tee -a "$out/accuracy.md"
  tail -3 "$work/$v.log" | grep -i "error\|warning" >>"$out/accuracy.md"
done
tar czf "$out/suites.tar.gz" -C "$work" .
