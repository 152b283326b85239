#!/usr/bin/env bash
# The viewer's targets (issue 40): a 100-frame, 4-camera take with camera pictures in one page
# under 25 MB, that opens in under 2 s in headless Chromium on this machine and plays at the
# take's frame rate.
#   bash benches/view.sh BINARY WORKDIR [CAPTURE_WITH_VIDEOS]
# The take: 100 frames of a real motion-capture clip (getup_faceup, at 60 fps) filmed at 4 cameras
# of 1920x1080 with camera images (`synth --images`); its run is tracked from a 320x180 film of
# the same clip and rig (the same world, so its poses are the 1080p take's; a small swarm, as
# only the page is measured). With CAPTURE_WITH_VIDEOS (the Pose2Sim demo), also the page's size
# with that recording's video frames: a stand-in run (the synthetic take's poses, renamed frames),
# so that only its pictures' sizes are figures (the video capture's frames are named 0, 1, ...).
# Last, a long take without a capture: the run's 100 frames repeated to 20,000 (a carried frame
# every 997, a re-searched one every 1,499), for the timeline's and the surface's budgets. Needs node and npm (playwright-core is installed
# into WORKDIR) and Chromium at /usr/bin/chromium (or CHROMIUM).
set -euo pipefail
bin=$(realpath "${1:?usage: view.sh BINARY WORKDIR [CAPTURE_WITH_VIDEOS]}")
work=${2:?work folder}
videos=${3:-}
here=$(cd "$(dirname "$0")" && pwd)
chrome=${CHROMIUM:-/usr/bin/chromium}
mkdir -p "$work"
cd "$work"
clip="$here/../../shared/data/motions/deepmimic_getup_faceup.bvh"
[ -f "$clip" ] || clip=$(realpath "$here/../tests/data/video/deepmimic_run.bvh")
"$bin" --version
for c in "hd 1920 1080 --images" "lo 320 180"; do
  set -- $c
  [ -d "$1" ] || "$bin" synth --motion "$clip" --fps 60 --out "$1" --cameras 4 --width "$2" --height "$3" --frames 0..100 ${4:-} >/dev/null 2>&1
done
[ -f run/poses.json ] || "$bin" track lo --out run --backend cpu --particles 4 --passes 1 --first-passes 1 >/dev/null 2>&1
[ -d node_modules/playwright-core ] || npm install --silent --prefix . playwright-core@1.64.1 >/dev/null
cp "$here/view_browser.mjs" .

page() { # NAME RUN [CAPTURE]: the page written (timed, its peak memory), its size, the browser's figures
  local start wall
  start=$(date +%s.%N)
  /usr/bin/time -f "peak memory %M kB" "$bin" view "$2" ${3:+--capture "$3"} --out "$1.html" --force 2>"$1.log" >/dev/null
  wall=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN {printf "%.1f", b - a}')
  echo "$1: written in $wall s, $(grep 'peak memory' "$1.log"); $(grep -h 'pictures\|surface' "$1.log" | tr '\n' ' '); $(stat -c %s "$1.html") bytes"
  node view_browser.mjs "$PWD/$1.html" 5 "$chrome"
}
page synthetic run hd
if [ -n "$videos" ]; then
  mkdir -p standin
  python3 - "$videos" <<'EOF'
import json, sys
r = json.load(open("run/poses.json"))
for k in ["view_fit", "verdict", "offsets", "filtered"]:
    r.pop(k, None)
r["capture"] = sys.argv[1] + " (stand-in run: another take's poses, for the pictures' sizes only)"
r["fps"] = 30.0
for i, f in enumerate(r["frames"]):
    f["frame"] = str(i)  # a capture of videos names its frames by their index
json.dump(r, open("standin/poses.json", "w"))
EOF
  page videos standin "$videos"
fi
mkdir -p long
python3 - <<'EOF'
import copy, json
r = json.load(open("run/poses.json"))
frames = []
for i in range(20000):
    f = copy.deepcopy(r["frames"][i % len(r["frames"])])
    f["frame"] = f"{i:06d}"
    f["carried"] = f["carried"] or i % 997 == 0
    f["recovered"] = f["recovered"] or i % 1499 == 0
    frames.append(f)
r["frames"] = frames
for k in ["view_fit", "filtered"]:
    r.pop(k, None)
json.dump(r, open("long/poses.json", "w"))
EOF
page long long
