"""2-D keypoints of a recording's videos by MediaPipe Pose, written as OpenPose/Pose2Sim JSON.

    python mediapipe_pose.py VIDEOS_DIR OUT_DIR

For each VIDEOS_DIR/<cam>.<ext> it writes OUT_DIR/<cam>_json/<cam>_<frame:06d>.json, one file per
frame: {"people": [{"pose_keypoints_2d": [x, y, c] * 33}]} in pixels (MediaPipe-33 order, c =
the landmark's visibility), no person when MediaPipe finds none: the layout `track --keypoints`
reads. MediaPipe's pose model ships inside its wheel (mediapipe==0.10.14 on PyPI), so this runs
offline. Not part of CI: it exists to give the real recording keypoints (BENCHMARKS.md).
"""
import json
import os
import sys

import cv2
import mediapipe as mp


def main(videos, out):
    for name in sorted(os.listdir(videos)):
        stem, ext = os.path.splitext(name)
        if ext.lower() not in (".mp4", ".mov", ".avi", ".mkv"):
            continue
        cap = cv2.VideoCapture(os.path.join(videos, name))
        folder = os.path.join(out, f"{stem}_json")
        os.makedirs(folder, exist_ok=True)
        found = 0
        with mp.solutions.pose.Pose(static_image_mode=False, model_complexity=1) as pose:
            f = 0
            while True:
                ok, frame = cap.read()
                if not ok:
                    break
                h, w = frame.shape[:2]
                res = pose.process(cv2.cvtColor(frame, cv2.COLOR_BGR2RGB))
                people = []
                if res.pose_landmarks:
                    kp = []
                    for lm in res.pose_landmarks.landmark:
                        kp += [lm.x * w, lm.y * h, max(0.0, min(1.0, lm.visibility))]
                    people.append({"person_id": [-1], "pose_keypoints_2d": kp})
                    found += 1
                with open(os.path.join(folder, f"{stem}_{f:06d}.json"), "w") as fh:
                    json.dump({"version": 1.3, "people": people}, fh)
                f += 1
        print(f"{stem}: {f} frames, a person in {found}")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
