#!/usr/bin/env bash
# Our exports in the biomechanics toolchain: installs OpenSim 4.6 and Pose2Sim 0.10.49 from PyPI
# into a virtual environment (about 2 GB, which is why CI does not run this; BENCHMARKS.md has its
# last result), films each clip at a small synthetic rig, tracks it, exports the run and the
# ground truth under each marker set, and runs Pose2Sim's kinematics step (OpenSim scaling and IK,
# ik.py) on both TRC files with nothing renamed. Prints one table row per clip and marker set:
# OpenSim's RMS marker error on the tracked and on the true markers, and the tracked IK angles
# against the truth's IK angles, and our own opensim.mot (export::opensim, no IK) against OpenSim's
# IK on the same TRC, for the truth's (RMS per coordinate, and with each one's mean offset out).
#   bash tests/opensim/run.sh [BINARY] [CLIP.bvh...]
# Environment: VENV (default /tmp/vk-opensim, reused when it has opensim), FRAMES (0..30), SETS
# ("halpe26 coco17"), OUT (default a temporary folder; the work stays there).
set -euo pipefail
bin=$(realpath "${1:-target/release/vk-posetrack}")
shift || true
here=$(cd "$(dirname "$0")" && pwd)
clips=("$@")
[ ${#clips[@]} -gt 0 ] || clips=("$here"/../data/motions/*.bvh)
venv=${VENV:-/tmp/vk-opensim}
frames=${FRAMES:-0..30}
read -r -a sets <<<"${SETS:-halpe26 coco17}"
out=${OUT:-$(mktemp -d)}
mkdir -p "$out"
if ! "$venv/bin/python" -c 'import opensim, Pose2Sim' 2>/dev/null; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install --quiet opensim==4.6 pose2sim==0.10.49
fi
declare -A model=([halpe26]=HALPE_26 [coco17]=COCO_17 [body25]=BODY_25)
echo "| clip | marker set | tracked, mean cm (eval) | OpenSim marker RMS, tracked (cm) | OpenSim marker RMS, truth (cm) | IK angles vs the truth's IK, RMS deg (mean over moving coordinates) | worst coordinates | opensim.mot vs IK, truth, RMS deg (offset out) |"
echo "|---|---|---|---|---|---|---|---|"
for clip in "${clips[@]}"; do
  name=$(basename "$clip" .bvh)
  cap=$out/$name/capture run=$out/$name/run
  [ -d "$cap" ] || "$bin" synth --motion "$clip" --out "$cap" --cameras 8 --width 360 --height 288 --frames "$frames" >/dev/null
  [ -f "$run/poses.json" ] || "$bin" track "$cap" --out "$run" >"$out/$name/track.log" 2>&1
  cm=$("$bin" eval "$run" --capture "$cap" --json | "$venv/bin/python" -c 'import json,sys; print(round(json.load(sys.stdin)["mean_cm"], 2))')
  for set in "${sets[@]}"; do
    "$bin" export "$run" --markers "$set" --out "$out/$name/$set/tracked" --force >/dev/null
    "$bin" export "$cap" --truth --markers "$set" --out "$out/$name/$set/truth" --force >/dev/null
    # From the work folder: OpenSim writes its opensim.log into the current one.
    (cd "$out/$name/$set" && "$venv/bin/python" "$here/ik.py" tracked/joints.trc truth/joints.trc ik "${model[$set]}" >ik.log 2>&1) ||
      { tail -20 "$out/$name/$set/ik.log" >&2; exit 1; }
    "$venv/bin/python" "$here/compare_mot.py" "$out/$name/$set/truth/opensim.mot" "$out/$name/$set/ik/truth/joints.mot" >"$out/$name/$set/mapping.json"
    "$venv/bin/python" - "$out/$name/$set/ik/result.json" "$name" "$set" "$cm" "$out/$name/$set/mapping.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
m = json.load(open(sys.argv[5]))
worst = ", ".join(f"{k} {v}" for k, v in list(r["worst_coordinates_deg"].items())[:3])
print(f"| {sys.argv[2]} | {sys.argv[3]} | {sys.argv[4]} | {r['tracked']['marker_rms_cm_mean']:.2f} | {r['truth']['marker_rms_cm_mean']:.2f} | {r['angle_rms_deg_mean']:.1f} ({r['coordinates']}) | {worst} | {m['mean_rms_deg']:.1f} ({m['mean_centred_rms_deg']:.1f}) |")
PY
  done
done
echo "work: $out"
