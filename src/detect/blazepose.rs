//! What MediaPipe Pose does around its two networks, as its graphs (`pose_detection_cpu`,
//! `pose_landmark_by_roi_cpu`, `pose_detection_to_roi`, `pose_landmarks_to_roi`) configure it:
//! the detector's SSD anchors and their decoding, weighted non-maximum suppression, the rotated
//! square that each detection (or the last frame's landmarks) gives the landmark network, the crop
//! of that square, and the landmarks and mask mapped back into the picture.
//!
//! Everything is in the picture's pixels, with pixel `i` covering `[i, i + 1)`.

use image::RgbImage;

/// The detector's input side (pixels).
pub const DETECTOR_SIDE: usize = 224;
/// The landmark network's input side (pixels).
pub const LANDMARK_SIDE: usize = 256;
/// Landmarks the network gives: BlazePose's 33, then 2 that place the next frame's square and 4
/// more that nothing here uses.
pub const LANDMARKS: usize = 39;
/// The landmarks that are the person's keypoints (MediaPipe-33 order).
pub const KEYPOINTS: usize = 33;
/// A detection whose score is under this is none (`min_score_thresh`).
pub const MIN_DETECTION_SCORE: f32 = 0.5;
/// Detections overlapping more than this (IoU) are one (`min_suppression_threshold`).
pub const SUPPRESSION_IOU: f32 = 0.3;
/// The landmark network's "a person is there" below which the person is lost and the detector
/// runs again (MediaPipe's pose presence threshold).
pub const MIN_PRESENCE: f32 = 0.5;
/// The square given to the landmark network is this many times the detection's
/// (`RectTransformationCalculator` scale).
pub const ROI_SCALE: f32 = 1.25;

/// A rotated square of the picture: its centre, side and the angle (radians) that turns the
/// picture's axes into the square's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Square {
    pub cx: f32,
    pub cy: f32,
    pub side: f32,
    pub angle: f32,
}

impl Square {
    /// The whole picture, letterboxed into a square (the detector's input).
    pub fn letterbox(width: u32, height: u32) -> Square {
        Square { cx: width as f32 / 2.0, cy: height as f32 / 2.0, side: width.max(height) as f32, angle: 0.0 }
    }

    /// The square that a person's centre (`c`, the hips) and the point on the circle around his
    /// whole body (`s`) give: MediaPipe's `AlignmentPointsRectsCalculator` (the body upright at
    /// angle 0) and then [`ROI_SCALE`].
    pub fn aligned(c: [f32; 2], s: [f32; 2]) -> Square {
        let (dx, dy) = (s[0] - c[0], s[1] - c[1]);
        let side = 2.0 * (dx * dx + dy * dy).sqrt() * ROI_SCALE;
        let angle = normalise(std::f32::consts::FRAC_PI_2 - (-dy).atan2(dx));
        Square { cx: c[0], cy: c[1], side, angle }
    }

    /// The picture point of the square's point `(u, v)`, both in `0..1`.
    pub fn to_picture(&self, u: f32, v: f32) -> [f32; 2] {
        let (x, y) = (u - 0.5, v - 0.5);
        let (s, c) = self.angle.sin_cos();
        [self.cx + self.side * (c * x - s * y), self.cy + self.side * (s * x + c * y)]
    }

    /// The square's point `(u, v)` of the picture point `p` (the inverse of [`Square::to_picture`]).
    pub fn from_picture(&self, p: [f32; 2]) -> [f32; 2] {
        let (dx, dy) = ((p[0] - self.cx) / self.side, (p[1] - self.cy) / self.side);
        let (s, c) = self.angle.sin_cos();
        [c * dx + s * dy + 0.5, -s * dx + c * dy + 0.5]
    }

    /// The square cut out of `img` at `n` x `n`, bilinear, black outside the picture; RGB values
    /// `v` become `v * scale + offset` (NHWC, as the networks take them).
    pub fn crop(&self, img: &RgbImage, n: usize, scale: f32, offset: f32) -> Vec<f32> {
        let mut out = vec![0f32; n * n * 3];
        for row in 0..n {
            for col in 0..n {
                let p = self.to_picture((col as f32 + 0.5) / n as f32, (row as f32 + 0.5) / n as f32);
                let rgb = bilinear(img, p[0] - 0.5, p[1] - 0.5);
                let o = (row * n + col) * 3;
                for k in 0..3 {
                    out[o + k] = rgb[k] * scale + offset;
                }
            }
        }
        out
    }
}

/// An angle in `[-pi, pi)`.
fn normalise(a: f32) -> f32 {
    use std::f32::consts::PI;
    a - 2.0 * PI * ((a + PI) / (2.0 * PI)).floor()
}

/// `img` at the continuous pixel position `(x, y)` (pixel centres at integers), black outside.
fn bilinear(img: &RgbImage, x: f32, y: f32) -> [f32; 3] {
    let (w, h) = (img.width() as i64, img.height() as i64);
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let mut acc = [0f32; 3];
    for (dy, wy) in [(0, 1.0 - fy), (1, fy)] {
        for (dx, wx) in [(0, 1.0 - fx), (1, fx)] {
            let (px, py) = (x0 as i64 + dx, y0 as i64 + dy);
            if px < 0 || py < 0 || px >= w || py >= h || wx * wy == 0.0 {
                continue;
            }
            let v = img.get_pixel(px as u32, py as u32).0;
            for k in 0..3 {
                acc[k] += wx * wy * v[k] as f32;
            }
        }
    }
    acc
}

/// The landmark network's person mask (`LANDMARK_SIDE` squared logits over `square`) in the
/// picture of `width` x `height`: each pixel's probability (0..255) that it is the person, the
/// logits interpolated bilinearly at its centre (MediaPipe's mask is projected the same way);
/// 0 outside the square.
pub fn mask_in_picture(logits: &[f32], square: &Square, width: u32, height: u32) -> image::GrayImage {
    let n = LANDMARK_SIDE;
    let mut out = image::GrayImage::new(width, height);
    // The rotated square's bounding box: only those pixels can be inside it.
    let (s, c) = square.angle.sin_cos();
    let half = square.side / 2.0 * (s.abs() + c.abs());
    let span = |centre: f32, size: u32| ((centre - half).floor().max(0.0) as u32, ((centre + half).ceil().max(0.0) as u32).min(size));
    let ((x0, x1), (y0, y1)) = (span(square.cx, width), span(square.cy, height));
    let at = |i: i64, j: i64| logits[j.clamp(0, n as i64 - 1) as usize * n + i.clamp(0, n as i64 - 1) as usize];
    for y in y0..y1 {
        for x in x0..x1 {
            let [u, v] = square.from_picture([x as f32 + 0.5, y as f32 + 0.5]);
            if !((0.0..1.0).contains(&u) && (0.0..1.0).contains(&v)) {
                continue;
            }
            let (mx, my) = (u * n as f32 - 0.5, v * n as f32 - 0.5);
            let (i, j) = (mx.floor() as i64, my.floor() as i64);
            let (fx, fy) = (mx - i as f32, my - j as f32);
            let top = at(i, j) * (1.0 - fx) + at(i + 1, j) * fx;
            let bottom = at(i, j + 1) * (1.0 - fx) + at(i + 1, j + 1) * fx;
            let l = top * (1.0 - fy) + bottom * fy;
            out.put_pixel(x, y, image::Luma([(sigmoid(l.clamp(-100.0, 100.0)) * 255.0).round() as u8]));
        }
    }
    out
}

/// The logistic function.
pub fn sigmoid(x: f32) -> f32 {
    1.0 / (1.0 + (-x).exp())
}

/// One person the detector found: its box and its 4 keypoints (the hips' centre, a point on the
/// circle around the whole body, the shoulders' centre, a point on the circle around the upper
/// body), in the picture's pixels, and its score.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Detection {
    /// Centre x, centre y, width, height.
    pub bbox: [f32; 4],
    pub keypoints: [[f32; 2]; 4],
    pub score: f32,
}

impl Detection {
    /// The square the landmark network is given for this person.
    pub fn square(&self) -> Square {
        Square::aligned(self.keypoints[0], self.keypoints[1])
    }

    fn iou(&self, o: &Detection) -> f32 {
        let lo = |d: &Detection, k: usize| d.bbox[k] - d.bbox[k + 2] / 2.0;
        let hi = |d: &Detection, k: usize| d.bbox[k] + d.bbox[k + 2] / 2.0;
        let w = (hi(self, 0).min(hi(o, 0)) - lo(self, 0).max(lo(o, 0))).max(0.0);
        let h = (hi(self, 1).min(hi(o, 1)) - lo(self, 1).max(lo(o, 1))).max(0.0);
        let inter = w * h;
        let union = self.bbox[2] * self.bbox[3] + o.bbox[2] * o.bbox[3] - inter;
        if union > 0.0 {
            inter / union
        } else {
            0.0
        }
    }
}

/// [`anchors`], made once.
pub fn anchors_cached() -> &'static [[f32; 2]] {
    static ANCHORS: std::sync::OnceLock<Vec<[f32; 2]>> = std::sync::OnceLock::new();
    ANCHORS.get_or_init(anchors)
}

/// The detector's anchors (`SsdAnchorsCalculator`: 5 layers of strides 8, 16, 32, 32, 32, one
/// aspect ratio plus the interpolated scale, fixed size): the centre of each, in `0..1`.
pub fn anchors() -> Vec<[f32; 2]> {
    const STRIDES: [usize; 5] = [8, 16, 32, 32, 32];
    let mut out = Vec::new();
    let mut layer = 0;
    while layer < STRIDES.len() {
        // Layers of one stride share a grid: two anchors per layer at each of its cells.
        let same = STRIDES[layer..].iter().take_while(|&&s| s == STRIDES[layer]).count();
        let cells = DETECTOR_SIDE.div_ceil(STRIDES[layer]);
        for y in 0..cells {
            for x in 0..cells {
                for _ in 0..2 * same {
                    out.push([(x as f32 + 0.5) / cells as f32, (y as f32 + 0.5) / cells as f32]);
                }
            }
        }
        layer += same;
    }
    out
}

/// The detections in the detector's output (`boxes`: 12 values per anchor, `scores`: one logit
/// per anchor) for the picture letterboxed into `square`, suppressed (weighted, as MediaPipe
/// does) and best first.
pub fn decode_detections(boxes: &[f32], scores: &[f32], anchors: &[[f32; 2]], square: &Square) -> Vec<Detection> {
    let side = DETECTOR_SIDE as f32;
    let mut found: Vec<Detection> = Vec::new();
    for (i, a) in anchors.iter().enumerate() {
        let score = sigmoid(scores[i].clamp(-100.0, 100.0));
        if score < MIN_DETECTION_SCORE {
            continue;
        }
        let r = &boxes[12 * i..12 * i + 12];
        let at = |k: usize| square.to_picture(r[k] / side + a[0], r[k + 1] / side + a[1]);
        let c = at(0);
        let bbox = [c[0], c[1], r[2] / side * square.side, r[3] / side * square.side];
        let keypoints = [at(4), at(6), at(8), at(10)];
        found.push(Detection { bbox, keypoints, score });
    }
    found.sort_by(|a, b| b.score.total_cmp(&a.score));
    let mut kept = Vec::new();
    while let Some(top) = found.first().copied() {
        let (same, rest): (Vec<_>, Vec<_>) = found.into_iter().partition(|d| d.iou(&top) > SUPPRESSION_IOU);
        found = rest;
        let total: f32 = same.iter().map(|d| d.score).sum();
        let mut merged = Detection { bbox: [0.0; 4], keypoints: [[0.0; 2]; 4], score: top.score };
        for d in &same {
            let w = d.score / total;
            for k in 0..4 {
                merged.bbox[k] += w * d.bbox[k];
                merged.keypoints[k][0] += w * d.keypoints[k][0];
                merged.keypoints[k][1] += w * d.keypoints[k][1];
            }
        }
        kept.push(merged);
    }
    kept
}

/// The landmark network's findings for one square, in the picture's pixels.
#[derive(Debug, Clone, PartialEq)]
pub struct Landmarks {
    /// x, y and visibility (0..1) of each of the [`KEYPOINTS`].
    pub points: Vec<[f32; 3]>,
    /// The square the next frame's landmarks are looked for in.
    pub next: Square,
    /// How sure the network is that a person is in the square (0..1).
    pub presence: f32,
}

/// Decodes the landmark network's outputs (`raw`: 5 values per landmark in the square's input
/// pixels; `presence`: its probability) for `square`.
pub fn decode_landmarks(raw: &[f32], presence: f32, square: &Square) -> Landmarks {
    let side = LANDMARK_SIDE as f32;
    let at = |i: usize| square.to_picture(raw[5 * i] / side, raw[5 * i + 1] / side);
    let points = (0..KEYPOINTS).map(|i| {
        let p = at(i);
        [p[0], p[1], sigmoid(raw[5 * i + 3])]
    });
    Landmarks { points: points.collect(), next: Square::aligned(at(33), at(34)), presence }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_anchors_are_the_detectors_2254() {
        let a = anchors();
        assert_eq!(a.len(), 2254);
        assert_eq!(a[0], [0.5 / 28.0, 0.5 / 28.0]);
        assert_eq!(a[1], a[0], "two anchors per cell");
        assert_eq!(a[2254 - 1], [6.5 / 7.0, 6.5 / 7.0]);
    }

    #[test]
    fn an_upright_person_gives_an_unrotated_square_and_back() {
        let s = Square::aligned([100.0, 300.0], [100.0, 200.0]);
        assert!(s.angle.abs() < 1e-6);
        assert!((s.side - 250.0).abs() < 1e-4);
        // Lying with his head to the right: a quarter turn.
        let r = Square::aligned([100.0, 300.0], [200.0, 300.0]);
        assert!((r.angle - std::f32::consts::FRAC_PI_2).abs() < 1e-6);
        // The square's top (u = 0.5, v = 0) is towards his head.
        let top = r.to_picture(0.5, 0.0);
        assert!((top[0] - 225.0).abs() < 1e-3 && (top[1] - 300.0).abs() < 1e-3, "{top:?}");
        let uv = r.from_picture([150.0, 280.0]);
        let back = r.to_picture(uv[0], uv[1]);
        assert!((back[0] - 150.0).abs() < 1e-3 && (back[1] - 280.0).abs() < 1e-3);
    }

    #[test]
    fn the_mask_lands_in_its_square_turned_as_the_square_is() {
        // A mask whose left half (u < 0.5) is the person, over a square turned a quarter: the
        // square's left is the picture's top (to_picture(0, 0.5) is above the centre).
        let n = LANDMARK_SIDE;
        let logits: Vec<f32> = (0..n * n).map(|k| if k % n < n / 2 { 10.0 } else { -10.0 }).collect();
        let sq = Square { cx: 50.0, cy: 40.0, side: 40.0, angle: std::f32::consts::FRAC_PI_2 };
        let m = mask_in_picture(&logits, &sq, 100, 80);
        assert_eq!(m.get_pixel(50, 25).0[0], 255, "the square's left half, above its centre");
        assert_eq!(m.get_pixel(50, 55).0[0], 0, "its right half, below");
        assert_eq!(m.get_pixel(10, 25).0[0], 0, "outside the square");
        let lit = m.pixels().filter(|p| p.0[0] > 127).count();
        assert!((lit as i64 - 800).abs() <= 40, "half of the 40x40 square: {lit}");
        // A square reaching past the picture's corner sets the part inside it, and no more.
        let edge = Square { cx: 0.0, cy: 0.0, side: 40.0, angle: 0.0 };
        let m = mask_in_picture(&vec![10.0; n * n], &edge, 100, 80);
        assert_eq!((m.get_pixel(0, 0).0[0], m.get_pixel(19, 19).0[0], m.get_pixel(21, 5).0[0]), (255, 255, 0));
        assert_eq!(m.pixels().filter(|p| p.0[0] > 0).count(), 400);
    }

    #[test]
    fn overlapping_detections_merge_weighted_and_apart_stay() {
        let anchors = vec![[0.5, 0.5], [0.5, 0.5], [0.1, 0.1]];
        let mut boxes = vec![0f32; 36];
        // Two near the centre, 22.4 px apart in the detector's input; one in a corner.
        boxes[2] = 50.0;
        boxes[3] = 50.0;
        boxes[12] = 22.4;
        boxes[14] = 50.0;
        boxes[15] = 50.0;
        boxes[26] = 20.0;
        boxes[27] = 20.0;
        let scores = [3.0, 1.0, 2.0];
        let sq = Square::letterbox(224, 224);
        let d = decode_detections(&boxes, &scores, &anchors, &sq);
        assert_eq!(d.len(), 2);
        let (w0, w1) = (sigmoid(3.0), sigmoid(1.0));
        let x = 112.0 + w1 / (w0 + w1) * 22.4;
        assert!((d[0].bbox[0] - x).abs() < 1e-3, "{:?}", d[0]);
        assert_eq!(d[0].score, sigmoid(3.0));
        assert!((d[1].bbox[0] - 22.4).abs() < 1e-3);
        assert!(decode_detections(&boxes, &[-1.0; 3], &anchors, &sq).is_empty(), "under the score");
    }
}
