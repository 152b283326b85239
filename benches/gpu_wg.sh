#!/usr/bin/env bash
# Raster workgroup size on the GPU, all sizes in one call (BENCHMARKS.md, "Raster workgroup size"):
#   bash .dev/vk-run bash benches/gpu_wg.sh .dev/vk-posetrack
set -uo pipefail
bin=${1:?usage: gpu_wg.sh BINARY}
out=${OUT:-/tmp/out}
mkdir -p "$out"
cap=/tmp/cap10
[ -d "$cap" ] || "$bin" synth --out "$cap" --cameras 10 --width 720 --height 576 --frames 0..4 >/dev/null
for p in 10 100 1000; do
  for wg in 256 512 1024; do
    frames=2
    [ "$p" = 1000 ] && frames=1
    "$bin" bench "$cap" --backends vulkan --particles "$p" --raster-wg "$wg" --reps 30 --track-frames "$frames" --batches 8,32 2>&1 | tee "$out/wg_p${p}_$wg.txt" | grep -E 'raster|iteration|frame'
  done
done
