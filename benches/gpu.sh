#!/usr/bin/env bash
# The GPU figures of BENCHMARKS.md in one device call (see DEVELOPERS.md / README "Benchmarks"):
#   bash .dev/vk-run bash benches/gpu.sh .dev/vk-posetrack
# Makes the paper's capture (10 views, 720x576), then benches the Vulkan backend at 10, 100 and
# 1,000 particles and tracks the capture for accuracy. Writes everything under $OUT (or /tmp/out).
set -uo pipefail
bin=${1:?usage: gpu.sh BINARY}
out=${OUT:-/tmp/out}
mkdir -p "$out"
cap=/tmp/cap10
"$bin" devices | tee "$out/devices.txt"
[ -d "$cap" ] || "$bin" synth --out "$cap" --cameras 10 --width 720 --height 576 --frames 0..8 >/dev/null
for p in 10 100 1000; do
  frames=3
  [ "$p" = 1000 ] && frames=2
  "$bin" bench "$cap" --backends vulkan --particles "$p" --reps 30 --track-frames "$frames" 2>&1 | tee "$out/bench_p$p.txt"
done
"$bin" track "$cap" --out /tmp/run_gpu --force 2>&1 | tail -2 | tee "$out/track.txt"
"$bin" eval /tmp/run_gpu --capture "$cap" | tee "$out/eval.txt" | tail -25
