//! One camera's person followed from frame to frame, as MediaPipe's tracking mode does: the
//! landmarks of one frame give the square the next frame's are looked for in, and the detector
//! runs only when the landmark network says the person is no longer there.

use super::blazepose::{decode_detections, decode_landmarks, Detection, Landmarks, Square, DETECTOR_SIDE, LANDMARK_SIDE, MIN_PRESENCE};
use super::model::Networks;
use crate::error::Result;
use image::RgbImage;

/// A detection farther than this many of its squares' sides from where the person was expected
/// is someone else.
pub const MAX_JUMP: f32 = 0.5;

/// Where the landmarks place the person's square this far (in sides: the centre's shift, or the
/// side's change) from the square they were found in, the network runs again on theirs: a
/// square from a frame long ago, or from a fast move, crops him off-centre.
pub const RESQUARE: f32 = 0.1;

/// What one frame gave.
pub struct Found {
    pub landmarks: Landmarks,
    /// The square the mask is of, and its logits (`LANDMARK_SIDE` squared).
    pub square: Square,
    pub mask: Vec<f32>,
}

/// The state of one camera's person between frames.
#[derive(Debug, Clone, Default)]
pub struct Follower {
    /// Where the landmarks of the next frame are looked for (`None`: the person is lost).
    square: Option<Square>,
    /// Where the person's hips were last seen, or are expected (the person chosen across views).
    pub expected: Option<[f32; 2]>,
    /// Frames on which the detector ran.
    pub detector_runs: usize,
    /// The detections of the next frame where they are known already (the first frame's, which
    /// chose the person), so that the detector does not run on it again.
    known: Option<Vec<Detection>>,
}

/// Every person the detector finds in `img`, best first.
pub fn detect_all(nets: &Networks, img: &RgbImage) -> Result<Vec<Detection>> {
    let sq = Square::letterbox(img.width(), img.height());
    let out = nets.detect(sq.crop(img, DETECTOR_SIDE, 1.0 / 127.5, -1.0))?;
    Ok(decode_detections(&out.boxes, &out.scores, super::blazepose::anchors_cached(), &sq))
}

/// The landmark network on `square` of `img`.
pub fn landmarks_in(nets: &Networks, img: &RgbImage, square: Square) -> Result<Found> {
    let out = nets.landmarks(square.crop(img, LANDMARK_SIDE, 1.0 / 255.0, 0.0))?;
    Ok(Found { landmarks: decode_landmarks(&out.raw, out.presence, &square), square, mask: out.mask })
}

/// `f`, or the landmarks found again in the square `f` places him in where that is more than
/// [`RESQUARE`] from the one `f` was found in. (Once: on the shipped frames of
/// `tests/detector.rs` a second and third run changed no keypoint.)
fn settled(nets: &Networks, img: &RgbImage, f: Found) -> Result<Found> {
    let (a, b) = (f.square, f.landmarks.next);
    let moved = (a.cx - b.cx).hypot(a.cy - b.cy).max((a.side - b.side).abs()) / a.side;
    if f.landmarks.presence < MIN_PRESENCE || moved <= RESQUARE {
        return Ok(f);
    }
    let again = landmarks_in(nets, img, b)?;
    Ok(if again.landmarks.presence >= MIN_PRESENCE { again } else { f })
}

impl Follower {
    /// A follower that looks first for the person whose hips are at `expected` among the
    /// detections `first` of the first frame.
    pub fn expecting(expected: Option<[f32; 2]>, first: Vec<Detection>) -> Follower {
        Follower { expected, known: Some(first), ..Default::default() }
    }

    /// The person in the next frame `img`, or `None` where he is not found.
    pub fn step(&mut self, nets: &Networks, img: &RgbImage) -> Result<Option<Found>> {
        if let Some(sq) = self.square {
            let f = settled(nets, img, landmarks_in(nets, img, sq)?)?;
            if f.landmarks.presence >= MIN_PRESENCE {
                return Ok(Some(self.keep(f)));
            }
        }
        self.square = None;
        self.detector_runs += 1;
        let found = match self.known.take() {
            Some(found) => found,
            None => detect_all(nets, img)?,
        };
        let Some(d) = pick(&found, self.expected) else { return Ok(None) };
        let f = settled(nets, img, landmarks_in(nets, img, d.square())?)?;
        Ok((f.landmarks.presence >= MIN_PRESENCE).then(|| self.keep(f)))
    }

    fn keep(&mut self, f: Found) -> Found {
        self.square = Some(f.landmarks.next);
        self.expected = Some([f.landmarks.next.cx, f.landmarks.next.cy]);
        f
    }
}

/// Of `found`, the one nearest `expected` (within [`MAX_JUMP`] of its square); the best scored
/// where nothing is expected.
pub fn pick(found: &[Detection], expected: Option<[f32; 2]>) -> Option<Detection> {
    let Some(e) = expected else { return found.first().copied() };
    let dist = |d: &Detection| {
        let c = d.keypoints[0];
        ((c[0] - e[0]).powi(2) + (c[1] - e[1]).powi(2)).sqrt() / d.square().side
    };
    found.iter().filter(|d| dist(d) <= MAX_JUMP).min_by(|a, b| dist(a).total_cmp(&dist(b))).copied()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(x: f32, score: f32) -> Detection {
        Detection { bbox: [x, 100.0, 50.0, 100.0], keypoints: [[x, 100.0], [x, 60.0], [x, 80.0], [x, 70.0]], score }
    }

    #[test]
    fn the_nearest_to_where_he_was_is_kept_not_the_most_confident() {
        let found = [at(10.0, 0.9), at(200.0, 0.6)];
        assert_eq!(pick(&found, None).unwrap().bbox[0], 10.0);
        assert_eq!(pick(&found, Some([190.0, 100.0])).unwrap().bbox[0], 200.0);
        // Squares of side 100: 80 px from anyone is half a side too far.
        assert!(pick(&found, Some([105.0, 100.0])).is_none());
    }
}
