#!/usr/bin/env bash
# The GPU figures of BENCHMARKS.md in one device call:
#   bash .dev/vk-run bash benches/gpu.sh .dev/vk-posetrack      (with .gl and .dev carried)
# Makes the paper's capture (10 views, 720x576), benches both backends at 10, 100 and 1,000
# particles (the CPU one on the device machine's cores, for a same-machine ratio), tracks the
# capture for accuracy (from the masks, and from camera images through segmentation), and tracks
# two frames under the validation layers. Output under $OUT.
set -uo pipefail
bin=${1:?usage: gpu.sh BINARY}
out=${OUT:-/tmp/out}
mkdir -p "$out"
cap=/tmp/cap10
"$bin" devices | tee "$out/devices.txt"
[ -d "$cap" ] || "$bin" synth --out "$cap" --cameras 10 --width 720 --height 576 --frames 0..8 >/dev/null
"$bin" bench "$cap" --particles 10 --reps 30 --track-frames 3 2>&1 | tee "$out/bench_p10.txt"
"$bin" bench "$cap" --particles 100 --reps 30 --track-frames 2 --batches 1,8,32 2>&1 | tee "$out/bench_p100.txt"
"$bin" bench "$cap" --backends vulkan --particles 1000 --reps 20 --track-frames 2 --batches 8 2>&1 | tee "$out/bench_p1000.txt"
"$bin" bench "$cap" --backends cpu --particles 1000 --reps 3 --track-frames 0 2>&1 | tee "$out/bench_p1000_cpu.txt"
"$bin" track "$cap" --out /tmp/run_gpu --force 2>&1 | tail -2 | tee "$out/track.txt"
"$bin" eval /tmp/run_gpu --capture "$cap" | tee "$out/eval.txt" | tail -4
# The same walk filmed as images: segmentation time on this machine's cores, tracking from images.
img=/tmp/capimg
[ -d "$img" ] || "$bin" synth --out "$img" --cameras 10 --width 720 --height 576 --frames 0..8 --images >/dev/null
"$bin" segment "$img" --out /tmp/capimg-seg --force 2>&1 | tee "$out/segment.txt"
"$bin" track "$img" --out /tmp/run_img --silhouettes images --force 2>&1 | tail -2 | tee "$out/track_images.txt"
"$bin" eval /tmp/run_img --capture "$img" | tee "$out/eval_images.txt" | grep "mean over"
layer=/usr/share/vulkan/explicit_layer.d/VkLayer_khronos_validation.json
[ -f "$layer" ] || for f in .gl/vulkan-validationlayers_*.deb; do dpkg -x "$f" /; done
"$bin" track "$cap" --out /tmp/run_val --frames 0..2 --validation --force 2>&1 | tail -3 | tee "$out/validation.txt"
