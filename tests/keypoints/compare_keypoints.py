"""How far two keypoint folders (OpenPose JSON, MediaPipe-33) lie apart, per camera.

    python compare_keypoints.py OURS THEIRS

For each <cam>_json/ of OURS with a counterpart in THEIRS: per frame, the median distance (px)
of our 12 joints (shoulders, elbows, wrists, hips, knees, ankles), the sides of the arms and of
the legs each taken either way (a detector swaps a limb pair, and the fitness scores a pair both
ways); then the median, 90th percentile and largest of those per camera. Standard library only.
Used for BENCHMARKS.md, "The built-in person detector": OURS the built-in detector's pose/,
THEIRS what mediapipe_pose.py wrote for the same videos.
"""
import json
import os
import statistics
import sys

JOINTS = [11, 12, 13, 14, 15, 16, 23, 24, 25, 26, 27, 28]


def load(path):
    with open(path) as f:
        people = json.load(f)["people"]
    if not people:
        return None
    k = people[0]["pose_keypoints_2d"]
    return [k[3 * i:3 * i + 2] for i in range(len(k) // 3)]


def miss(a, b):
    best = float("inf")
    for arms in (False, True):
        for legs in (False, True):
            d = []
            for j in JOINTS:
                swap = arms if j < 23 else legs
                k = j if not swap else (j + 1 if j % 2 == 1 else j - 1)
                d.append(((a[j][0] - b[k][0]) ** 2 + (a[j][1] - b[k][1]) ** 2) ** 0.5)
            best = min(best, statistics.median(d))
    return best


def main(ours, theirs):
    for folder in sorted(os.listdir(ours)):
        if not folder.endswith("_json") or not os.path.isdir(os.path.join(theirs, folder)):
            continue
        per_frame = []
        for name in sorted(os.listdir(os.path.join(ours, folder))):
            other = os.path.join(theirs, folder, name)
            if not os.path.isfile(other):
                continue
            a, b = load(os.path.join(ours, folder, name)), load(other)
            if a and b:
                per_frame.append(miss(a, b))
        if per_frame:
            per_frame.sort()
            p90 = per_frame[min(len(per_frame) - 1, int(0.9 * len(per_frame)))]
            print(f"{folder[:-5]}: {len(per_frame)} frames, median {statistics.median(per_frame):.1f} px, "
                  f"p90 {p90:.1f}, max {per_frame[-1]:.1f}")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
