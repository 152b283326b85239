#!/usr/bin/env bash
# The GPU figures of BENCHMARKS.md in one device call:
#   bash .dev/vk-run bash benches/gpu.sh .dev/vk-posetrack [PART...]   (with .gl and .dev carried)
# PARTs (default: all, in this order):
#   bench       both backends at 10, 100 and 1,000 particles on the paper's capture (10 views,
#               720x576; the CPU one on the device machine's cores, for a same-machine ratio)
#   track       the capture tracked with the defaults, and its accuracy
#   images      the same walk filmed as images: segmentation, then tracking from the images
#   validation  two frames under the Khronos validation layers, and a take from images segmented on
#               the device under them too (carry the package in .gl:
#               `cd .gl && apt-get download vulkan-validationlayers`; ../shared/device/prepare
#               fetches only the loader)
#   fusion      raster projecting its own vertices against raster_project before it
#               (`bench --separate-project`), at 10 and 1,000 particles
#   realtime    the realtime preset's frame time at 10 particles, after the first frames' window
#   raster      the raster workgroup size: 256, 512 and 1,024 at 10 and 1,000 particles (device
#               times per stage)
#   queue       raster filling every face, not only those queued as able to draw (`bench --no-front-queue`),
#               at 10 and 1,000 particles, against the bench part's default
#   band        the raster band's size (`bench --band-words`): 2,048, 4,096 and the default (what
#               shared memory holds) at 10 and 1,000 particles
#   compare     the Vulkan bench of an earlier binary (BASE, default .dev/vk-posetrack-base) at
#               10 and 1,000 particles, for a same-machine ratio against the bench part
#   quick       the accuracy suite's quick form (MOTIONS, default .dev/motions) at 10, 100 and
#               300 particles, and with the paper's torso step
#   full        the accuracy suite's full form: the defaults, the paper's torso step, the old
#               defaults, both presets
#   first       the first frame's search (full form, where every clip starts from nothing):
#               FIRST_VARIANTS of accuracy.sh, default: the paper's step from one start, the
#               default (both steps, two fits followed), and 24 candidates (12 starts, both
#               steps) with and without three of them followed
#   sigma       repeatability: the quick form of SIGMA_CLIPS (default the walk and the spin)
#               at seeds 1 to 10, every run's poses under $OUT/sigma for `eval` to compare
#   demo        the Pose2Sim demo (DEMO, default .dev/demo: calibration and videos, no keypoints; the
#               ffmpeg of benches/static_ffmpeg.sh in .dev/ffmpeg.gz where the machine has none)
#               tracked from its videos with the defaults, the built-in detector included: the
#               wall time of each step and the model's IoU per camera; then the detector alone
#               (`segment --frames 0..25`, the detector's folder made afresh) for its cost per image
#   segment     segmentation on the device against the CPU twins: a frame of 2 cameras at
#               1920x1080 (`bench`'s segmentation lines: per image on the device, per part, and the
#               CPU twin on one thread and on every thread), then the Pose2Sim demo (DEMO) from its
#               videos with its keypoints reused (run the demo part first) segmented on the device
#               (the default on a GPU) and with `--segment-on cpu`, with the detector's masks as the
#               silhouettes (the default) and without (`--seg-person-mask none`), wall times
#   batch       takes per hour: benches/batch.sh on every GPU (--devices all)
#   search      the searches of issue 35 ("Out of the trap"): the quick suite on the Vulkan
#               backend for SEARCH_VARIANTS of accuracy.sh at each of SEEDS (default 1 2), each
#               run cut off after QUICK_S, one summary line per run; then each variant's frame
#               time at 10 particles after the first frames' window
# Each part is cut off after its share of a 10-minute call (QUICK_S and FULL_S per suite variant),
# so that what finished comes back; name fewer parts to give each more.
# Output under $OUT.
set -uo pipefail
bin=${1:?usage: gpu.sh BINARY [PART...]}
shift
parts=("${@:-bench track images validation raster quick full}")
read -r -a parts <<<"${parts[*]}"
out=${OUT:-/tmp/out}
motions=${MOTIONS:-.dev/motions}
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$out"
cap=/tmp/cap10
# The GPU machine's image has no ffmpeg: a static one (benches/static_ffmpeg.sh) travels in .dev.
if ! command -v ffmpeg >/dev/null && [ -f .dev/ffmpeg.gz ]; then
  mkdir -p /tmp/ffbin && gzip -dc .dev/ffmpeg.gz >/tmp/ffbin/ffmpeg && chmod +x /tmp/ffbin/ffmpeg
  export PATH=/tmp/ffbin:$PATH
fi
"$bin" devices | tee "$out/devices.txt"
capture() { [ -d "$cap" ] || "$bin" synth --out "$cap" --cameras 10 --width 720 --height 576 --frames 0..8 >/dev/null; }
# The Vulkan bench at 10 and 1,000 particles with one more flag ($1), into $out/$2.txt.
vulkan_with() {
  for p in 10 1000; do
    reps=30 batch=32
    [ "$p" = 1000 ] && reps=20 batch=8
    timeout 60 "$bin" bench "$cap" --backends vulkan --particles "$p" --reps "$reps" --track-frames 0 --batches "$batch" \
      "$1" 2>&1 | tee -a "$out/$2.txt"
  done
}
for part in "${parts[@]}"; do
  echo "=== $part ($(date -u +%H:%M:%S))"
  case $part in
  bench)
    capture
    # Frame 7 lies after the first frames' window (where two fits are followed, each frame two
    # searches): the frame time the real-time target is about.
    timeout 200 "$bin" bench "$cap" --particles 10 --reps 30 --track-frames 8 2>&1 | tee "$out/bench_p10.txt"
    timeout 120 "$bin" bench "$cap" --particles 100 --reps 30 --track-frames 2 --batches 1,8,32 2>&1 | tee "$out/bench_p100.txt"
    timeout 90 "$bin" bench "$cap" --backends vulkan --particles 1000 --reps 20 --track-frames 2 --batches 8 2>&1 | tee "$out/bench_p1000.txt"
    timeout 60 "$bin" bench "$cap" --backends cpu --particles 1000 --reps 3 --track-frames 0 2>&1 | tee "$out/bench_p1000_cpu.txt"
    ;;
  track)
    capture
    timeout 120 "$bin" track "$cap" --out /tmp/run_gpu --force 2>&1 | tail -2 | tee "$out/track.txt"
    "$bin" eval /tmp/run_gpu --capture "$cap" | tee "$out/eval.txt" | tail -4
    ;;
  images)
    img=/tmp/capimg
    [ -d "$img" ] || "$bin" synth --out "$img" --cameras 10 --width 720 --height 576 --frames 0..8 --images >/dev/null
    timeout 60 "$bin" segment "$img" --out /tmp/capimg-seg --force 2>&1 | tee "$out/segment.txt"
    timeout 120 "$bin" track "$img" --out /tmp/run_img --silhouettes images --force 2>&1 | tail -2 | tee "$out/track_images.txt"
    "$bin" eval /tmp/run_img --capture "$img" | tee "$out/eval_images.txt" | grep "mean over"
    ;;
  validation)
    capture
    layer=/usr/share/vulkan/explicit_layer.d/VkLayer_khronos_validation.json
    [ -f "$layer" ] || { for f in .gl/vulkan-validationlayers_*.deb; do dpkg -x "$f" /; done; ldconfig; }
    timeout 60 "$bin" track "$cap" --out /tmp/run_val --frames 0..2 --validation --force 2>&1 | tail -3 | tee "$out/validation.txt"
    # The segmentation's stages too: a take from images, its frames after the first window
    # segmented on the device.
    [ -d /tmp/cap_img ] || "$bin" synth --out /tmp/cap_img --cameras 4 --width 480 --height 360 --frames 0..8 --images >/dev/null
    timeout 90 "$bin" track /tmp/cap_img --out /tmp/run_val_img --silhouettes images --backend vulkan --segment-on device --validation --force 2>&1 |
      tail -3 | tee -a "$out/validation.txt"
    ;;
  fusion)
    capture
    vulkan_with --separate-project fusion
    ;;
  realtime)
    capture
    timeout 90 "$bin" bench "$cap" --backends vulkan --particles 10 --reps 30 --track-frames 8 --batches 32 --preset realtime \
      2>&1 | tee "$out/bench_p10_realtime.txt"
    ;;
  raster)
    capture
    for p in 10 1000; do
      for wg in 256 512 1024; do
        frames=1
        [ "$p" = 1000 ] && frames=0
        timeout 60 "$bin" bench "$cap" --backends vulkan --particles "$p" --raster-wg "$wg" --reps 20 \
          --track-frames "$frames" --batches 32 2>&1 | tee -a "$out/raster.txt" | grep -E 'backend|^raster |iteration \(device|frame'
      done
    done
    ;;
  queue)
    capture
    vulkan_with --no-front-queue queue
    ;;
  band)
    capture
    for p in 10 1000; do
      for words in 2048 4096 default; do
        frames=1 flag=()
        [ "$p" = 1000 ] && frames=0
        [ "$words" = default ] || flag=(--band-words "$words")
        timeout 60 "$bin" bench "$cap" --backends vulkan --particles "$p" "${flag[@]}" --reps 20 \
          --track-frames "$frames" --batches 32 2>&1 | tee -a "$out/band.txt" | grep -E 'backend|^raster |iteration \(device|frame'
      done
    done
    ;;
  compare)
    capture
    base=${BASE:-.dev/vk-posetrack-base}
    timeout 120 "$base" bench "$cap" --backends vulkan --particles 10 --reps 30 --track-frames 3 2>&1 | tee "$out/base_p10.txt"
    timeout 90 "$base" bench "$cap" --backends vulkan --particles 1000 --reps 20 --track-frames 2 --batches 8 2>&1 | tee "$out/base_p1000.txt"
    ;;
  quick)
    OUT=$out/quick LIMIT_S=${QUICK_S:-70} bash "$here/accuracy.sh" "$bin" "$motions" quick default paper-root p100 p300
    ;;
  full)
    OUT=$out/full LIMIT_S=${FULL_S:-90} bash "$here/accuracy.sh" "$bin" "$motions" full default paper-root old-default realtime accurate
    ;;
  first)
    # shellcheck disable=SC2086
    OUT=$out/first LIMIT_S=${FULL_S:-120} bash "$here/accuracy.sh" "$bin" "$motions" full ${FIRST_VARIANTS:-first-paper default s12-both-k3 s12-both}
    ;;
  sigma)
    for clip in ${SIGMA_CLIPS:-deepmimic_walk deepmimic_spin}; do
      only=/tmp/only_$clip
      mkdir -p "$only" "$out/sigma/$clip"
      cp "$motions/$clip.bvh" "$only/"
      for s in 1 2 3 4 5 6 7 8 9 10; do
        timeout 60 "$bin" eval-suite "$only" --form quick --seed "$s" --out "$out/sigma/$clip/s$s" \
          >"$out/sigma/$clip/s$s.txt" 2>&1
        tail -1 "$out/sigma/$clip/s$s.txt"
      done
    done
    ;;
  demo)
    demo=${DEMO:-.dev/demo}
    rm -rf /tmp/demo_run /tmp/demo_seg /tmp/pose
    /usr/bin/time -v timeout 300 "$bin" track "$demo" --out /tmp/demo_run --markers halpe26 --json 2>&1 | tee "$out/demo.txt" |
      grep -E 'detector|IoU|tracked|Elapsed|Maximum resident|"(load|track|write)_s"'
    cp /tmp/demo_run/poses.json "$out/demo_poses.json" 2>/dev/null
    # Again over the same folder: the detector's keypoints are reused, so this is the take without
    # the detector (decoding, segmentation, tracking, checks, exports).
    /usr/bin/time -v timeout 200 "$bin" track "$demo" --out /tmp/demo_run --markers halpe26 --json --force 2>&1 | tee -a "$out/demo.txt" |
      grep -E 'tracked|Elapsed|Maximum resident|"(load|track|write)_s"'
    /usr/bin/time -v timeout 120 "$bin" segment "$demo" --out /tmp/demo_seg --frames 0..25 2>&1 | tee "$out/demo_segment.txt" |
      grep -E 'detector|segmented|Elapsed'
    ;;
  segment)
    seg=/tmp/seg1080
    [ -d "$seg" ] || "$bin" synth --out "$seg" --cameras 2 --width 1920 --height 1080 --frames 0..1 --images >/dev/null
    timeout 120 "$bin" bench "$seg" --backends vulkan --batches 0 --track-frames 0 --reps 20 2>&1 | tee "$out/segment_bench.txt" |
      grep -E 'segmentation'
    demo=${DEMO:-.dev/demo}
    if [ -d /tmp/demo_run ]; then
      # With the detector's masks taken as the silhouettes (the default), and without them
      # (`--seg-person-mask none`: every picture segmented against the background).
      for mask in only none; do
        for on in device cpu; do
          echo "--segment-on $on --seg-person-mask $mask" | tee -a "$out/segment_demo.txt"
          /usr/bin/time -v timeout 200 "$bin" track "$demo" --out /tmp/demo_run --markers halpe26 --json --force --segment-on "$on" \
            --seg-person-mask "$mask" 2>&1 | tee -a "$out/segment_demo.txt" |
            grep -E 'backend|tracked|Elapsed|Maximum resident|"(load|track|write)_s"|seconds_per_frame'
        done
      done
    else
      echo "no /tmp/demo_run: run the demo part first" | tee -a "$out/segment_demo.txt"
    fi
    ;;
  batch)
    timeout 120 bash "$here/batch.sh" "$bin" /tmp/batch "devices:--devices all" 2>&1 | tee "$out/batch.txt"
    ;;
  search)
    capture
    variants=(${SEARCH_VARIANTS:-old-search carry-later carry-all whole whole-both whole-p3-both default})
    runs=()
    for v in "${variants[@]}"; do
      f=$(grep -o "\[$v\]=\"[^\"]*" "$here/accuracy.sh" | cut -d'"' -f2)
      for s in ${SEEDS:-1 2}; do runs+=("$v-s$s:$f --seed $s"); done
    done
    OUT=$out/search LIMIT_S=${QUICK_S:-70} bash "$here/accuracy.sh" "$bin" "$motions" quick "${runs[@]}" >/dev/null
    # One line per run: the suite's mean, lost clips, fitness gap, evaluations, then each clip's mean.
    awk -F'|' '/^== /{name=$0} /^\| deepmimic_/{m=m sprintf(" %.2f", $4); if ($8 ~ /lost/) l++}
      /suite mean/{print name " :: mean" $4 "gap" $13 "evals" $14 "lost " l+0 " ::" m; m=""; l=0}' \
      "$out/search/accuracy.md" | sed 's/\*\*//g' | tee "$out/search_summary.txt"
    for v in "${variants[@]}"; do
      f=$(grep -o "\[$v\]=\"[^\"]*" "$here/accuracy.sh" | cut -d'"' -f2)
      # shellcheck disable=SC2086
      timeout 60 "$bin" bench "$cap" --backends vulkan --particles 10 --reps 10 --track-frames 8 --batches 32 $f \
        2>&1 | tee "$out/search_bench_$v.txt" | grep -E 'frame \(wall' | sed "s/^/$v: /"
    done
    ;;
  *) echo "unknown part $part" >&2 ;;
  esac
done
