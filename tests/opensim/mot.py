"""Pose2Sim's OpenSim model driven by our opensim.mot, in OpenSim itself: every column must be a
coordinate of the model, and each bone of the posed model must point where joints.csv has ours.

    python mot.py MODEL.osim opensim.mot joints.csv

Prints JSON: the columns the model does not know, and per bone the mean and worst angle (degrees)
between the model's bone and ours over the frames, and the mean distance (m) of the hip centres.
"""
import json
import sys

import numpy as np
import opensim


def read_mot(path):
    lines = open(path).read().splitlines()
    end = next(i for i, l in enumerate(lines) if l.strip() == "endheader")
    head = {l.split("=")[0]: l.split("=")[1] for l in lines[:end] if "=" in l}
    names = lines[end + 1].split("\t")
    rows = np.array([[float(x) for x in l.split("\t")] for l in lines[end + 2:] if l.strip()])
    return head, names, rows


def read_csv(path):
    lines = open(path).read().splitlines()
    names = [c[:-2] for c in lines[0].split(",")[2::3]]
    rows = np.array([[float(x) for x in l.split(",")[2:]] for l in lines[1:]]).reshape(len(lines) - 1, -1, 3)
    # joints.csv is Z up (x forward, y left); joints.trc and opensim.mot: (y, z, x).
    return names, rows[:, :, [1, 2, 0]]


def main():
    opensim.Logger.setLevelString("error")
    model = opensim.Model(sys.argv[1])
    # OpenSim's own reader of the file: it must take it as it is.
    storage = opensim.Storage(sys.argv[2])
    head, names, rows = read_mot(sys.argv[2])
    joint_names, ours = read_csv(sys.argv[3])
    state = model.initSystem()
    coords = {c.getName(): c for c in model.getCoordinateSet()}
    unknown = [n for n in names[1:] if n not in coords]
    assert head.get("inDegrees") == "yes", head
    # The model's joint centres, as the frames of its joints' children.
    centre = {
        "hip_r": "femur_r", "knee_r": "tibia_r", "ankle_r": "talus_r",
        "hip_l": "femur_l", "knee_l": "tibia_l", "ankle_l": "talus_l",
        "shoulder_r": "humerus_r", "elbow_r": "ulna_r", "wrist_r": "hand_r",
        "shoulder_l": "humerus_l", "elbow_l": "ulna_l", "wrist_l": "hand_l",
        "neck": "head",
    }
    bones = {
        "thigh_r": ("hip_r", "knee_r", "r_hip", "r_knee"), "shank_r": ("knee_r", "ankle_r", "r_knee", "r_ankle"),
        "thigh_l": ("hip_l", "knee_l", "l_hip", "l_knee"), "shank_l": ("knee_l", "ankle_l", "l_knee", "l_ankle"),
        "upper_arm_r": ("shoulder_r", "elbow_r", "r_shoulder", "r_elbow"), "forearm_r": ("elbow_r", "wrist_r", "r_elbow", "r_wrist"),
        "upper_arm_l": ("shoulder_l", "elbow_l", "l_shoulder", "l_elbow"), "forearm_l": ("elbow_l", "wrist_l", "l_elbow", "l_wrist"),
        "trunk": ("hips", "shoulders", "hips", "shoulders"),
    }
    angles = {b: [] for b in bones}
    hip_gap = []
    for f, row in enumerate(rows):
        for n, v in zip(names[1:], row[1:]):
            if n in coords:
                c = coords[n]
                c.setValue(state, np.radians(v) if c.getMotionType() == 1 else v, False)
        model.realizePosition(state)
        at = {k: np.array(model.getBodySet().get(b).getPositionInGround(state).to_numpy()) for k, b in centre.items()}
        at["hips"] = (at["hip_r"] + at["hip_l"]) / 2
        at["shoulders"] = (at["shoulder_r"] + at["shoulder_l"]) / 2
        j = {n: ours[f, i] for i, n in enumerate(joint_names)}
        j["hips"] = (j["r_hip"] + j["l_hip"]) / 2
        j["shoulders"] = (j["r_shoulder"] + j["l_shoulder"]) / 2
        hip_gap.append(float(np.linalg.norm(at["hips"] - j["hips"])))
        for b, (ma, mb, oa, ob) in bones.items():
            u, w = at[mb] - at[ma], j[ob] - j[oa]
            cos = u.dot(w) / np.linalg.norm(u) / np.linalg.norm(w)
            angles[b].append(float(np.degrees(np.arccos(np.clip(cos, -1, 1)))))
    print(json.dumps({
        "frames": len(rows), "storage_rows": storage.getSize(), "unknown": unknown,
        "bones": {b: {"mean": round(float(np.mean(a)), 2), "worst": round(float(np.max(a)), 2)} for b, a in angles.items()},
        "hip_gap_m": {"mean": round(float(np.mean(hip_gap)), 4), "worst": round(float(np.max(hip_gap)), 4)},
    }))


if __name__ == "__main__":
    main()
