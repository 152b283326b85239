"""Pose2Sim's kinematics step (OpenSim scaling, then inverse kinematics) on a tracked joints.trc and
on the ground truth's (exported the same way), as a user would run it, with nothing renamed.

    python ik.py TRACKED.trc TRUTH.trc WORK_DIR POSE_MODEL [HEIGHT_M]
    python ik.py TRACKED.trc - WORK_DIR POSE_MODEL [HEIGHT_M]     (a real recording: no truth)

Writes WORK_DIR/result.json (OpenSim prints its models to stdout): per TRC the mean of OpenSim's per-frame RMS marker error and its worst
frame, and the joint-angle error of the tracked run's IK against the truth's IK (RMS over frames per
rotational coordinate, degrees).
"""
import json
import logging
import shutil
import sys
from pathlib import Path

import numpy as np
import opensim
from Pose2Sim import kinematics


def read_sto(path):
    """An OpenSim Storage file (.mot, .sto): column names and a float array."""
    lines = Path(path).read_text().splitlines()
    end = next(i for i, l in enumerate(lines) if l.strip() == "endheader")
    names = lines[end + 1].split("\t")
    data = np.array([[float(x) for x in l.split("\t")] for l in lines[end + 2:] if l.strip()])
    return [n.strip() for n in names], data


def kinematics_of(trc, work, pose_model, height):
    """Scales Pose2Sim's model to the TRC and runs its IK; returns the .mot and the marker errors."""
    work.mkdir(parents=True, exist_ok=True)
    local = work / trc.name
    shutil.copy(trc, local)
    setup = kinematics.get_opensim_setup_dir()
    kinematics.perform_scaling(local, pose_model, work, setup, use_simple_model=True, subject_height=height)
    kinematics.perform_IK(local, work, setup, pose_model)
    errors = sorted(work.glob("*_ik_marker_errors.sto"))
    if not errors:
        sys.exit(f"{work}: OpenSim wrote no marker errors")
    names, e = read_sto(errors[0])
    rms = e[:, names.index("marker_error_RMS")]
    return work / (local.stem + ".mot"), {"marker_rms_cm_mean": 100 * rms.mean(), "marker_rms_cm_worst_frame": 100 * rms.max(), "frames": len(rms)}


def main():
    tracked, truth, work, pose_model = Path(sys.argv[1]), Path(sys.argv[2]), Path(sys.argv[3]), sys.argv[4]
    height = float(sys.argv[5]) if len(sys.argv) > 5 else 1.75
    logging.basicConfig(level=logging.WARNING)
    opensim.Logger.setLevelString("error")
    mot_t, err_t = kinematics_of(tracked, work / "tracked", pose_model, height)
    if str(truth) == "-":
        result = json.dumps({"pose_model": pose_model, "tracked": {k: round(v, 3) if isinstance(v, float) else v for k, v in err_t.items()}}, indent=1)
        (work / "result.json").write_text(result + "\n")
        print(result)
        return
    mot_g, err_g = kinematics_of(truth, work / "truth", pose_model, height)
    names_t, a = read_sto(mot_t)
    names_g, b = read_sto(mot_g)
    if names_t != names_g or a.shape != b.shape:
        sys.exit(f"{mot_t} and {mot_g}: different coordinates or frames")
    # Rotational coordinates only (degrees in the .mot); the pelvis translations are metres.
    rot = [i for i, n in enumerate(names_t) if n != "time" and not n.endswith(("_tx", "_ty", "_tz"))]
    diff = a[:, rot] - b[:, rot]
    diff = (diff + 180.0) % 360.0 - 180.0
    per = np.sqrt((diff**2).mean(axis=0))
    moving = [i for k, i in enumerate(rot) if np.ptp(b[:, i]) > 1e-6]
    per_moving = {names_t[i]: round(float(per[rot.index(i)]), 2) for i in moving}
    worst = sorted(per_moving.items(), key=lambda kv: -kv[1])[:5]
    result = json.dumps({
        "pose_model": pose_model,
        "tracked": {k: round(v, 3) if isinstance(v, float) else v for k, v in err_t.items()},
        "truth": {k: round(v, 3) if isinstance(v, float) else v for k, v in err_g.items()},
        "angle_rms_deg_mean": round(float(np.mean(list(per_moving.values()))), 2),
        "coordinates": len(per_moving),
        "worst_coordinates_deg": dict(worst),
    }, indent=1)
    (work / "result.json").write_text(result + "\n")
    print(result)


if __name__ == "__main__":
    main()
