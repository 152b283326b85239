"""A C3D file as two independent readers see it, for tests/c3d_readers.rs: ezc3d (the reference
library; OpenSim's C3D reader and most Python pipelines use it) and the `c3d` package (pure
Python). Prints one JSON object: per reader the labels, rate, units, frame count and samples
(frames x markers x 3), and every warning either raised.

    python read.py FILE.c3d

Needs `pip install ezc3d==1.7.2 c3d==0.6.0 numpy` (.ci/run installs them in a virtual environment).
"""
import json
import logging
import sys
import warnings

import c3d
import ezc3d


def with_ezc3d(path):
    f = ezc3d.c3d(path)
    point = f["parameters"]["POINT"]
    xyz = f["data"]["points"][:3]  # 3 x markers x frames
    return {
        "labels": [s.strip() for s in point["LABELS"]["value"]],
        "rate": float(point["RATE"]["value"][0]),
        "units": point["UNITS"]["value"][0].strip(),
        "frames": int(xyz.shape[2]),
        "header_frames": int(f["header"]["points"]["last_frame"] - f["header"]["points"]["first_frame"] + 1),
        "points": xyz.transpose(2, 1, 0).tolist(),
    }


def with_c3d(path):
    with open(path, "rb") as h:
        r = c3d.Reader(h)
        frames = [points[:, :3].tolist() for _, points, _ in r.read_frames()]
        return {
            "labels": [s.strip() for s in r.point_labels],
            "rate": float(r.point_rate),
            "units": r.get("POINT:UNITS").string_value.strip(),
            "frames": len(frames),
            "header_frames": int(r.frame_count),
            "points": frames,
        }


class Collect(logging.Handler):
    def __init__(self):
        super().__init__(logging.WARNING)
        self.seen = []

    def emit(self, record):
        self.seen.append(f"{record.name}: {record.getMessage()}")


def main(path):
    logs = Collect()
    logging.getLogger().addHandler(logs)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        out = {"ezc3d": with_ezc3d(path), "c3d": with_c3d(path)}
    out["warnings"] = [str(w.message) for w in caught] + logs.seen
    print(json.dumps(out))


if __name__ == "__main__":
    main(sys.argv[1])
