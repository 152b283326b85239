#!/usr/bin/env bash
# A hostile user's campaign (issue 38): cases of each class the tests cover, but other ones:
# links, FIFOs and devices, ffmpeg's protocols and formats, numbers out of range, duplicates,
# kills. Each case runs with a time limit; a case fails where the program panics (exit 101),
# aborts (134), hangs (killed at the limit), writes or reads outside the folders it was given (a
# sentinel folder's checksums change, or its secret turns up in an output), or exits 0 with NaN
# or inf in an output. One line per case, then the count.
#   bash benches/hostile.sh target/release/vk-posetrack [WORK]
set -u
bin=$(realpath "${1:?usage: hostile.sh BINARY [WORK]}")
work=${2:-$(mktemp -d)}
mkdir -p "$work" && cd "$work" || exit 1
export VK_POSETRACK_BACKEND=cpu
LIMIT=${LIMIT:-120}
pass=0 fail=0
sentinel=$work/sentinel
mkdir -p "$sentinel" && echo "SECRET-$$-$RANDOM" >"$sentinel/secret.txt"
cp "$sentinel/secret.txt" "$sentinel/cam_01.mp4"
mkfifo "$sentinel/fifo" 2>/dev/null
sums() { (cd "$sentinel" && find . -type f -print0 | sort -z | xargs -0 sha256sum) 2>/dev/null; }
before=$(sums)

# case NAME EXPECT ARGS...: EXPECT is ok (exit 0), fail (a clean non-zero exit) or any.
case_() {
  local name=$1 expect=$2
  shift 2
  local t0=$SECONDS
  timeout -k 5 "$LIMIT" "$@" >"$work/last.out" 2>"$work/last.err"
  local rc=$? why=""
  case $rc in
  101) why="panic: $(grep -m1 panicked "$work/last.err")" ;;
  134) why="abort: $(tail -1 "$work/last.err")" ;;
  124 | 137) why="hang (killed after ${LIMIT} s)" ;;
  126 | 127) why="the case itself is wrong: $(tail -1 "$work/last.err")" ;;
  esac
  grep -qE "unexpected argument|unrecognized subcommand|cannot be used multiple times" "$work/last.err" && why="the case itself is wrong: $(head -1 "$work/last.err")"
  [ -z "$why" ] && [ "$expect" = ok ] && [ $rc -ne 0 ] && why="exit $rc, expected 0: $(tail -1 "$work/last.err")"
  [ -z "$why" ] && [ "$expect" = fail ] && [ $rc -eq 0 ] && why="exit 0, expected a refusal"
  [ -z "$why" ] && [ "$(sums)" != "$before" ] && why="the sentinel folder changed"
  if [ -z "$why" ] && grep -rqs "SECRET-" "$work"/run* "$work"/out* 2>/dev/null; then why="the secret was read into an output"; fi
  if [ -z "$why" ] && [ $rc -eq 0 ]; then
    for f in "$work"/run*/poses.json "$work"/run*/joints.csv "$work"/run*/motion.bvh; do
      [ -f "$f" ] && grep -qiE '\bnan\b|\binf\b|null' "$f" && ! grep -q '"null' "$f" && why="NaN/inf/null in $f" && break
    done
  fi
  if [ -n "$why" ]; then
    fail=$((fail + 1))
    echo "FAIL $name: $why"
  else
    pass=$((pass + 1))
    echo "ok   $name (exit $rc, $((SECONDS - t0)) s): $(tail -1 "$work/last.err" | cut -c1-150)"
  fi
}

fresh() { rm -rf "$work/$1"; cp -r "$work/base_$2" "$work/$1"; }
"$bin" synth --out base_masks --cameras 3 --width 96 --height 80 --frames 0..3 >/dev/null 2>&1
"$bin" synth --out base_images --cameras 3 --width 160 --height 128 --frames 0..3 --images >/dev/null 2>&1
if command -v ffmpeg >/dev/null; then
  cp -r base_images base_videos && rm -rf base_videos/images base_videos/silhouettes && mkdir -p base_videos/videos
  for c in cam_01 cam_02 cam_03; do
    ffmpeg -v error -framerate 25 -i "base_images/images/$c/%06d.jpg" -c:v libx264 -pix_fmt yuv420p "base_videos/videos/$c.mp4" 2>/dev/null ||
      ffmpeg -v error -framerate 25 -pattern_type glob -i "base_images/images/$c/*.jpg" -c:v mjpeg "base_videos/videos/$c.avi"
  done
fi
# track CAP OUT [FLAG...]: one that `timeout` can run.
printf '#!/bin/sh\ncap=$1 out=$2\nshift 2\nexec "%s" track "$cap" --out "$out" --particles 4 --frames 0..2 "$@"\n' "$bin" >"$work/track"
chmod +x "$work/track"
track() { "$work/track" "$@"; }
track base_masks run_ok >/dev/null 2>&1
first() { find "$1" -type f -name "$2" | sort | head -1; }

# --- Links ----------------------------------------------------------------------------------
fresh cap1 masks
f=$(first cap1/silhouettes/cam_03 '*.png') && rm "$f" && ln -s "$sentinel/secret.txt" "$f"
case_ "a mask linked to a file outside" fail ./track cap1 run1
fresh cap2 images
rm -rf cap2/background/cam_02 && ln -s "$sentinel" cap2/background/cam_02
case_ "a plate folder linked outside" fail ./track cap2 run2 --silhouettes images
fresh cap3 masks
ln -sf "$sentinel/secret.txt" cap3/ground_truth.json
case_ "the ground truth linked outside (eval)" fail "$bin" eval run_ok --capture cap3
fresh cap4 masks
rm -rf cap4/silhouettes && ln -s "$work/base_masks/silhouettes" cap4/silhouettes
case_ "the whole silhouettes folder linked to another capture" fail ./track cap4 run4
fresh cap5 masks
track cap5 run5 >/dev/null 2>&1
ln -sf "$sentinel/secret.txt" run5/.vk-posetrack.lock
case_ "the lock planted as a link (track --force)" ok ./track cap5 run5 --force
rm -f run5/poses.json && ln -s "$sentinel/secret.txt" run5/poses.json
case_ "poses.json planted as a link (track --force)" ok ./track cap5 run5 --force
rm -f run5/joints.trc && ln -s "$sentinel/secret.txt" run5/joints.trc
case_ "joints.trc planted as a link (export --force)" ok "$bin" export run5 --force
ln -sfn "$sentinel" lnk_out
case_ "segment --out a link to a folder outside" fail "$bin" segment base_images --out lnk_out --force
ln -sf "$sentinel/secret.txt" lnk_body.toml
case_ "fit-body --force over a body.toml planted as a link" ok "$bin" fit-body base_masks --out lnk_body.toml --force
if [ -d base_videos ]; then
  fresh cap6 videos
  rm cap6/videos/cam_02.* && ln -s "$sentinel/cam_01.mp4" cap6/videos/cam_02.mp4
  case_ "a video linked outside" fail ./track cap6 run6
fi

# --- FIFOs and devices ----------------------------------------------------------------------
fresh cap7 masks
f=$(first cap7/silhouettes/cam_01 '*.png') && rm "$f" && mkfifo "$f"
case_ "a mask that is a FIFO" fail ./track cap7 run7
mkfifo body.fifo
case_ "--body a FIFO" fail ./track base_masks run8 --body body.fifo
mkfifo manifest.toml
case_ "the batch manifest a FIFO" fail "$bin" batch manifest.toml --out runs
case_ "--body /dev/zero" fail ./track base_masks run9 --body /dev/zero
case_ "synth --motion /dev/urandom" fail "$bin" synth --motion /dev/urandom --out cap10
if [ -d base_videos ]; then
  fresh cap11 videos
  rm cap11/videos/cam_03.* && mkfifo cap11/videos/cam_03.mp4
  case_ "a video that is a FIFO" fail ./track cap11 run11
fi

# --- ffmpeg's protocols and formats ---------------------------------------------------------
if [ -d base_videos ]; then
  fresh cap12 videos
  printf '#EXTM3U\n#EXT-X-TARGETDURATION:1\n#EXTINF:1,\nfile://%s/cam_01.mp4\n#EXT-X-ENDLIST\n' "$sentinel" >cap12/videos/cam_02.mp4
  rm -f cap12/videos/cam_02.avi
  case_ "a video that is an HLS playlist" fail ./track cap12 run12
  fresh cap13 videos
  printf "ffconcat version 1.0\nfile '%s/cam_01.mp4'\n" "$sentinel" >cap13/videos/cam_01.mp4
  rm -f cap13/videos/cam_01.avi
  case_ "a video that is an ffconcat list" fail ./track cap13 run13
  fresh 'concat:cap14' videos
  case_ "a capture folder named concat:..." any ./track 'concat:cap14' run14
  fresh cap15 videos
  printf 'subfile,,start,0,end,100,,:%s/cam_01.mp4' "$sentinel" >cap15/videos/cam_03.mp4
  rm -f cap15/videos/cam_03.avi
  case_ "a video naming ffmpeg's subfile protocol" fail ./track cap15 run15
fi

# --- Numbers --------------------------------------------------------------------------------
n=0
for flag in "--particles 0" "--particles 99999999999" "--fps nan" "--fps 1e-9" "--c2=-inf" "--w-stop 2e38" \
  "--x-first 51" "--seg-threshold nan" "--cutoff inf" "--offsets cam_02=99999999999" "--levels 9" "--min-iou 1.5"; do
  # shellcheck disable=SC2086
  n=$((n + 1))
  case_ "track $flag" fail "$bin" track base_masks --out "run_flag$n" --frames 0..2 $flag
done
fresh cap16 masks
python3 -c "import re; p='cap16/calibration.toml'; t=open(p).read(); open(p,'w').write(re.sub(r'matrix = \[\[[^]]*\]', 'matrix = [[1e39, 0.0, 48.0]', t, count=1))"
case_ "a focal length of 1e39 (past f32)" fail ./track cap16 run16
fresh cap17 masks
python3 -c "import re; p='cap17/calibration.toml'; t=open(p).read(); open(p,'w').write(re.sub(r'translation = \[[^]]*\]', 'translation = [0.0, 1e300, 2.0]', t, count=1))"
case_ "a translation of 1e300" fail ./track cap17 run17
printf 'thigh = 1e30\n' >big.toml
case_ "a body of a 1e30 m thigh" fail ./track base_masks run18 --body big.toml
printf 'thigh = -0.4\n' >neg.toml
case_ "a body of a negative thigh" fail ./track base_masks run19 --body neg.toml
fresh cap20 masks
python3 - cap20/ground_truth.json <<'EOF'
import json, sys
p = sys.argv[1]; g = json.load(open(p))
def walk(v):
    if isinstance(v, list):
        for i, x in enumerate(v):
            if isinstance(x, float): v[i] = 1e300; return True
            if walk(x): return True
    if isinstance(v, dict):
        for x in v.values():
            if walk(x): return True
    return False
walk(g); json.dump(g, open(p, "w"))
EOF
case_ "a ground-truth value of 1e300" fail ./track cap20 run20
cp cap20/ground_truth.json gt_big.json && cp base_masks/ground_truth.json cap20/ && ./track cap20 run20 >/dev/null 2>&1 && cp gt_big.json cap20/ground_truth.json
case_ "a ground-truth value of 1e300, at eval" fail "$bin" eval run20 --capture cap20
case_ "--frames 5..3" fail "$bin" track base_masks --out run21 --frames 5..3
case_ "--frames 0..99999999999999" fail "$bin" track base_masks --out run22 --frames 0..99999999999999

# --- Duplicates and silent wrong results ----------------------------------------------------
printf '[[take]]\nname = "a"\ncapture = "%s"\n[[take]]\nname = "a"\ncapture = "%s"\n' "$work/base_masks" "$work/base_masks" >dup.toml
case_ "a manifest naming a take twice" fail "$bin" batch dup.toml --out runs_dup
case_ "--cameras cam_01,cam_02,cam_01" fail ./track base_masks run23 --cameras cam_01,cam_02,cam_01
case_ "--offsets cam_02=1,cam_02=1" fail ./track base_masks run24 --offsets cam_02=1,cam_02=1
fresh cap25 masks
f=$(first cap25/silhouettes/cam_02 '*.png') && python3 -c "
from PIL import Image; Image.new('L', (95, 80), 255).save('$f')" 2>/dev/null &&
  case_ "a mask 1 px narrower than its camera" fail ./track cap25 run25

# --- Kills ----------------------------------------------------------------------------------
"$bin" synth --out base_long --cameras 3 --width 96 --height 80 --frames 0..30 >/dev/null 2>&1 || echo "FAIL: the long capture could not be made"
t0=$(date +%s.%N)
"$bin" track base_long --out run_ref --particles 4 >/dev/null 2>&1
took=$(python3 -c "import sys; print(float(sys.argv[2]) - float(sys.argv[1]))" "$t0" "$(date +%s.%N)")
for k in 1 2 3; do
  rm -rf "run_kill$k"
  at=$(python3 -c "print(round($took * $k / 4, 2))")
  timeout -s KILL "$at" "$bin" track base_long --out "run_kill$k" --particles 4 >/dev/null 2>&1
  case_ "killed after $at s of $took, resumed" ok "$bin" track base_long --out "run_kill$k" --particles 4 --resume
  if ! cmp -s <(python3 -c "import json;print([f['pose'] for f in json.load(open('run_ref/poses.json'))['frames']])") \
    <(python3 -c "import json;print([f['pose'] for f in json.load(open('run_kill$k/poses.json'))['frames']])"); then
    fail=$((fail + 1))
    echo "FAIL killed after $at s: the resumed poses differ from an uninterrupted run's"
  fi
done
timeout -s KILL 1 "$bin" synth --out cap_killed --cameras 8 --width 640 --height 480 --frames 0..30 --images >/dev/null 2>&1
left=$(find . -maxdepth 1 -name '.cap_killed.partial-*' | wc -l)
case_ "synth again after a kill" ok "$bin" synth --out cap_killed --cameras 3 --width 96 --height 80 --frames 0..2
now=$(find . -maxdepth 1 -name '.cap_killed.partial-*' | wc -l)
echo "     (partial folders of the killed synth: $left before, $now after)"
[ "$now" -eq 0 ] || { fail=$((fail + 1)); echo "FAIL the killed synth's partial folder is left"; }

echo "hostile campaign: $pass passed, $fail failed ($((pass + fail)) cases), $("$bin" --version)"
[ "$fail" -eq 0 ]
