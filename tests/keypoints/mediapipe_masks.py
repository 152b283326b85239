"""Person masks of a recording's videos by MediaPipe Pose's segmentation, as a reference to score
`segment`'s masks against where a recording has no masks of its own.

    python mediapipe_masks.py VIDEOS_DIR OUT_DIR [STEP]

For each VIDEOS_DIR/<cam>.<ext> it writes OUT_DIR/<cam>/<frame>.png for every STEP-th frame
(default 1): MediaPipe's segmentation mask (a learnt person segmenter, independent of the colour
model of `segment`) thresholded at 0.5, white on black, the layout of a capture's `silhouettes/`.
Copy or link OUT_DIR as a capture's `silhouettes/` and `segment CAPTURE --out X` reports its IoU
per camera against it; `vk-posetrack eval RUN --capture CAPTURE --masks OUT_DIR` scores a run's
model against it. mediapipe==0.10.14 from PyPI (the model ships in the wheel; offline). Not
part of CI: it measures the real recording (BENCHMARKS.md, "A background from the recording").
"""
import os
import sys

import cv2
import mediapipe as mp
import numpy as np


def main(videos, out, step):
    for name in sorted(os.listdir(videos)):
        stem, ext = os.path.splitext(name)
        if ext.lower() not in (".mp4", ".mov", ".avi", ".mkv"):
            continue
        cap = cv2.VideoCapture(os.path.join(videos, name))
        folder = os.path.join(out, stem)
        os.makedirs(folder, exist_ok=True)
        written = 0
        # Tracking mode (not static images): the segmentation is smoothed over frames, as for video.
        with mp.solutions.pose.Pose(static_image_mode=False, model_complexity=1, enable_segmentation=True) as pose:
            f = 0
            while True:
                ok, frame = cap.read()
                if not ok:
                    break
                res = pose.process(cv2.cvtColor(frame, cv2.COLOR_BGR2RGB))
                if f % step == 0:
                    mask = np.zeros(frame.shape[:2], np.uint8)
                    if res.segmentation_mask is not None:
                        mask[res.segmentation_mask > 0.5] = 255
                    cv2.imwrite(os.path.join(folder, f"{f}.png"), mask)
                    written += 1
                f += 1
        print(f"{stem}: {f} frames, {written} masks")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2], int(sys.argv[3]) if len(sys.argv) > 3 else 1)
