"""Two OpenSim motion files of one take compared, coordinate by coordinate: our opensim.mot (a
mapping of the tracker's skeleton) against the .mot of OpenSim's inverse kinematics on our TRC.

    python compare_mot.py OURS.mot IK.mot

Prints JSON: per rotational coordinate both have, the RMS difference over the frames (degrees,
angles wrapped), their mean, and the offset-free RMS (each coordinate's mean difference taken
out: what a different zero of the model's anatomy explains).
"""
import json
import sys

import numpy as np


def read(path):
    lines = open(path).read().splitlines()
    end = next(i for i, l in enumerate(lines) if l.strip() == "endheader")
    names = [n.strip() for n in lines[end + 1].split("\t")]
    rows = np.array([[float(x) for x in l.split("\t")] for l in lines[end + 2:] if l.strip()])
    return names, rows


(na, a), (nb, b) = read(sys.argv[1]), read(sys.argv[2])
if len(a) != len(b):
    sys.exit(f"{sys.argv[1]} has {len(a)} frames, {sys.argv[2]} {len(b)}")
rms, centred = {}, {}
for n in na:
    if n == "time" or n.endswith(("_tx", "_ty", "_tz")) or n not in nb:
        continue
    d = (a[:, na.index(n)] - b[:, nb.index(n)] + 180.0) % 360.0 - 180.0
    rms[n] = round(float(np.sqrt((d**2).mean())), 2)
    centred[n] = round(float(np.sqrt(((d - d.mean()) ** 2).mean())), 2)
print(json.dumps({"rms_deg": rms, "mean_rms_deg": round(float(np.mean(list(rms.values()))), 2),
                  "centred_rms_deg": centred, "mean_centred_rms_deg": round(float(np.mean(list(centred.values()))), 2)}))
