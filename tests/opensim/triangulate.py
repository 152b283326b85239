"""A keypoint triangulation of a real recording, as a reference for the tracker where there is no
ground truth: per frame, each joint's 2-D keypoints (OpenPose JSON per camera, as
tests/keypoints/mediapipe_pose.py writes them) are undistorted and triangulated by the linear
method (DLT) from every view that saw it with confidence >= 0.3; while its worst reprojection
error is above 20 px and more than two views remain, that view is left out (as Pose2Sim's
triangulation excludes cameras: a detector that found someone else in one view must not drag the
point). Written as a TRC with the markers and axes of our `--markers halpe26` export (metres, Y up).

    python triangulate.py CALIBRATION.toml KEYPOINTS_DIR OUT.trc [TRACKED.trc]

With TRACKED.trc (a `--markers halpe26` export of the same frames) it also prints each marker's
mean distance between the two, in cm. Needs numpy and OpenCV (the MediaPipe venv has both).
"""
import json
import sys
import tomllib
from pathlib import Path

import cv2
import numpy as np

# MediaPipe-33 and HALPE_26 / COCO indices of the markers both can give (HALPE's own names).
LAYOUTS = {
    33: {"RHip": 24, "RKnee": 26, "RAnkle": 28, "LHip": 23, "LKnee": 25, "LAnkle": 27,
         "RShoulder": 12, "RElbow": 14, "RWrist": 16, "LShoulder": 11, "LElbow": 13, "LWrist": 15},
    26: {"RHip": 12, "RKnee": 14, "RAnkle": 16, "LHip": 11, "LKnee": 13, "LAnkle": 15,
         "RShoulder": 6, "RElbow": 8, "RWrist": 10, "LShoulder": 5, "LElbow": 7, "LWrist": 9},
}
REPROJECTION_PX = 20.0
ORDER = ["Hip", "RHip", "RKnee", "RAnkle", "LHip", "LKnee", "LAnkle", "RShoulder", "RElbow", "RWrist",
         "LShoulder", "LElbow", "LWrist"]


def cameras(path):
    cal = tomllib.loads(Path(path).read_text())
    out = []
    for name, c in cal.items():
        if "matrix" not in c:
            continue
        k = np.array(c["matrix"], float)
        r, _ = cv2.Rodrigues(np.array(c["rotation"], float))
        t = np.array(c["translation"], float).reshape(3, 1)
        out.append((c.get("name", name), k, np.array(c["distortions"], float), np.hstack([r, t])))
    return out


def frames_of(folder):
    files = {}
    for f in Path(folder).glob("*.json"):
        digits = "".join(ch if ch.isdigit() else " " for ch in f.stem).split()
        files[int(digits[-1])] = f
    return files


def person(path):
    people = json.loads(path.read_text())["people"]
    if not people:
        return None
    best = max(people, key=lambda p: sum(p["pose_keypoints_2d"][2::3]))
    return np.array(best["pose_keypoints_2d"], float).reshape(-1, 3)


def main():
    cams = cameras(sys.argv[1])
    kp_dir, out = Path(sys.argv[2]), Path(sys.argv[3])
    folders = [next(d for d in (kp_dir / n, kp_dir / f"{n}_json") if d.is_dir()) for n, *_ in cams]
    files = [frames_of(f) for f in folders]
    n_frames = min(len(f) for f in files)
    points = np.full((n_frames, len(ORDER), 3), np.nan)
    for f in range(n_frames):
        seen = [person(fl[f]) if f in fl else None for fl in files]
        for m, name in enumerate(ORDER[1:], start=1):
            obs = []
            for (cname, k, d, rt), kp in zip(cams, seen):
                if kp is None:
                    continue
                x, y, c = kp[LAYOUTS[len(kp)][name]]
                if c < 0.3:
                    continue
                u = cv2.undistortPoints(np.array([[[x, y]]], float), k, d).reshape(2)
                obs.append((u, k, rt))
            while len(obs) >= 2:
                rows = [r for u, k, rt in obs for r in (u[0] * rt[2] - rt[0], u[1] * rt[2] - rt[1])]
                _, _, vt = np.linalg.svd(np.array(rows))
                p = vt[-1][:3] / vt[-1][3]
                # Reprojection error in pixels (undistorted), per view.
                err = []
                for u, k, rt in obs:
                    q = rt @ np.append(p, 1.0)
                    err.append(np.hypot(*(q[:2] / q[2] - u)) * k[0, 0])
                worst = int(np.argmax(err))
                if err[worst] <= REPROJECTION_PX or len(obs) == 2:
                    points[f, m] = p
                    break
                obs.pop(worst)
        points[f, 0] = (points[f, ORDER.index("RHip")] + points[f, ORDER.index("LHip")]) / 2
    fps = 60.0
    lines = [f"PathFileType\t4\t(X/Y/Z)\t{out.name}",
             "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames",
             f"{fps:.2f}\t{fps:.2f}\t{n_frames}\t{len(ORDER)}\tm\t{fps:.2f}\t1\t{n_frames}",
             "Frame#\tTime\t" + "\t\t\t".join(ORDER) + "\t\t",
             "\t\t" + "\t".join(f"X{k}\tY{k}\tZ{k}" for k in range(1, len(ORDER) + 1)), ""]
    for f in range(n_frames):
        # Our TRC's Y-up axes: (x, y, z) Z-up -> (y, z, x).
        row = [f"{f + 1}", f"{f / fps:.6f}"] + [f"{v:.6f}" for p in points[f] for v in (p[1], p[2], p[0])]
        lines.append("\t".join(row))
    out.write_text("\n".join(lines) + "\n")
    print(f"{out}: {n_frames} frames, {len(ORDER)} markers, {np.isnan(points[..., 0]).sum()} marker-frames missing")
    if len(sys.argv) > 4:
        tracked = read_trc(Path(sys.argv[4]))
        dist = {}
        for m, name in enumerate(ORDER):
            if name not in tracked:
                continue
            # Back from Y up: (y, z, x) -> (x, y, z).
            t = tracked[name][:n_frames][:, [2, 0, 1]]
            d = np.linalg.norm(t - points[: len(t), m], axis=1)
            dist[name] = round(float(np.nanmean(d)) * 100, 2)
        print(json.dumps({"mean_cm": round(float(np.mean(list(dist.values()))), 2), "per_marker_cm": dist}, indent=1))


def read_trc(path):
    lines = path.read_text().splitlines()
    names = [n for n in lines[3].split("\t")[2:] if n]
    data = np.array([[float(x) for x in l.split("\t")[2:]] for l in lines[6:] if l.strip()])
    return {n: data[:, 3 * i:3 * i + 3] for i, n in enumerate(names)}


if __name__ == "__main__":
    main()
