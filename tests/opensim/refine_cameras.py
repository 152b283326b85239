"""A first try at refining a recording's camera poses from 2-D keypoints, kept as the reference
for BENCHMARKS.md ("Cameras refined from the keypoints"); the tracker's own is `keypoints::refine`.
Every body keypoint (MediaPipe-33 or any layout; hands left out) of confidence >= 0.5 seen by 3 or
more views is triangulated (the worst view left out while it misses by more than 25 px), then
each camera's pose is fitted to its keypoints of those points with OpenCV's solvePnP, and the
cameras are moved back by the similarity that takes their centres to the calibrated ones; ROUNDS
rounds. Prints each camera's mean residual (the bias) and median error per round, writes the
refined calibration.

    python refine_cameras.py CALIBRATION.toml KEYPOINTS_DIR OUT.toml [ROUNDS]

Needs numpy and OpenCV (the MediaPipe venv has both).
"""
import json, sys, tomllib
from pathlib import Path
import cv2, numpy as np
sys.path.insert(0, str(Path(__file__).parent))
from triangulate import frames_of, person

cal_path, kp_dir, out_path = sys.argv[1], Path(sys.argv[2]), sys.argv[3]
cal = tomllib.loads(Path(cal_path).read_text())
names = [k for k, c in cal.items() if isinstance(c, dict) and 'matrix' in c]
K = {n: np.array(cal[n]['matrix'], float) for n in names}
D = {n: np.array(cal[n]['distortions'], float) for n in names}
R = {n: np.array(cal[n]['rotation'], float) for n in names}
T = {n: np.array(cal[n]['translation'], float) for n in names}
CONF = 0.5
files = [frames_of(next(d for d in (kp_dir / n, kp_dir / f"{n}_json") if d.is_dir())) for n in names]
nf = min(len(f) for f in files)
obs = {}  # (f, j) -> list of (cam index, xy distorted)
for f in range(nf):
    for ci, fl in enumerate(files):
        kp = person(fl[f]) if f in fl else None
        if kp is None: continue
        for j, (x, y, c) in enumerate(kp):
            if c >= CONF and j not in (17,18,19,20,21,22):  # skip hand points
                obs.setdefault((f, j), []).append((ci, np.array([x, y])))

def proj(ci, X):
    n = names[ci]
    p, _ = cv2.projectPoints(X.reshape(-1, 1, 3), R[n], T[n], K[n], D[n])
    return p.reshape(-1, 2)

def tri(lst, thresh=25.0):
    lst = list(lst)
    while len(lst) >= 2:
        rows = []
        for ci, xy in lst:
            n = names[ci]
            u = cv2.undistortPoints(xy.reshape(1, 1, 2), K[n], D[n]).reshape(2)
            rm, _ = cv2.Rodrigues(R[n]); rt = np.hstack([rm, T[n].reshape(3, 1)])
            rows += [u[0] * rt[2] - rt[0], u[1] * rt[2] - rt[1]]
        _, _, vt = np.linalg.svd(np.array(rows)); X = vt[-1][:3] / vt[-1][3]
        err = [np.linalg.norm(proj(ci, X)[0] - xy) for ci, xy in lst]
        w = int(np.argmax(err))
        if err[w] <= thresh: return X, lst
        if len(lst) == 2: return None, []
        lst.pop(w)
    return None, []

def residuals():
    pts = {}
    res = {ci: [] for ci in range(len(names))}
    for key, lst in obs.items():
        if len(lst) < 3: continue
        X, used = tri(lst)
        if X is None: continue
        pts[key] = (X, used)
        for ci, xy in used:
            res[ci].append(proj(ci, X)[0] - xy)
    return pts, res

def report(tag, res):
    s = []
    for ci, r in res.items():
        r = np.array(r)
        s.append(f"{names[ci]} n={len(r)} bias=({r[:,0].mean():+.1f},{r[:,1].mean():+.1f}) rms={np.sqrt((r**2).sum(1).mean()):.1f} med={np.median(np.linalg.norm(r,axis=1)):.1f}")
    print(tag, ' | '.join(s))

def centres():
    return np.array([-cv2.Rodrigues(R[n])[0].T @ T[n] for n in names])

c0 = centres()
for it in range(int(sys.argv[4]) if len(sys.argv) > 4 else 6):
    pts, res = residuals()
    report(f"it{it}", res)
    for ci, n in enumerate(names):
        P = np.array([X for (X, used) in pts.values() for c, _ in used if c == ci])
        Q = np.array([xy for (X, used) in pts.values() for c, xy in used if c == ci])
        ok, r, t = cv2.solvePnP(P, Q, K[n], D[n], R[n].copy().reshape(3,1), T[n].copy().reshape(3,1), True, cv2.SOLVEPNP_ITERATIVE)
        R[n], T[n] = r.reshape(3), t.reshape(3)
    # gauge: similarity aligning new centres to the original ones
    c1 = centres()
    m0, m1 = c0.mean(0), c1.mean(0)
    a, b = c0 - m0, c1 - m1
    s = np.sqrt((a**2).sum() / (b**2).sum())
    u, _, vt = np.linalg.svd(a.T @ b); Rg = u @ vt
    if np.linalg.det(Rg) < 0: u[:, -1] *= -1; Rg = u @ vt
    # world' = s Rg (x - m1) + m0 ; camera: x_cam = Rc x + t  ->  x = Rg^T (x' - m0)/s + m1
    for n in names:
        Rc = cv2.Rodrigues(R[n])[0]
        Rn = Rc @ Rg.T
        tn = s * (Rc @ (m1 - Rg.T @ m0)) + s * T[n]  # scaled camera coords
        # camera coords scaled by s: projection unchanged
        R[n] = cv2.Rodrigues(Rn)[0].reshape(3); T[n] = tn
    print("  gauge scale", round(s, 5), "centre moves (cm)", np.round(np.linalg.norm(centres() - c0, axis=1) * 100, 1))
pts, res = residuals(); report("final", res)
text = Path(cal_path).read_text()
import re
out = []
for n in names:
    c = dict(cal[n]); c['rotation'] = list(map(float, R[n])); c['translation'] = list(map(float, T[n]))
    out.append((n, c))
with open(out_path, 'w') as fo:
    for n, c in out:
        fo.write(f"[{n}]\n")
        for k, v in c.items():
            fo.write(f"{k} = {json.dumps(v) if not isinstance(v, str) else json.dumps(v)}\n")
        fo.write("\n")
