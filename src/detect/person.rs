//! Whom the detector follows: the n-th most seen person of the first frame, or the one inside a
//! box drawn on one camera's first picture (`--person-box`), for a take where the subject is not
//! the person most cameras see (a coach beside him in every view).

use serde::{Deserialize, Serialize};

/// A box on one camera's first picture, in its pixels: the person whose detection overlaps it
/// most is followed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SeedBox {
    pub camera: String,
    /// Left, top, right, bottom.
    pub rect: [f32; 4],
}

/// The person to follow.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Person {
    /// 0: the one most cameras see in the first frame, 1 the next, ... (where `seed` is not given).
    pub rank: usize,
    pub seed: Option<SeedBox>,
}

impl Person {
    pub fn ranked(rank: usize) -> Person {
        Person { rank, seed: None }
    }
}

impl std::fmt::Display for Person {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.seed {
            None => write!(f, "person {}", self.rank),
            Some(SeedBox { camera, rect: [l, t, r, b] }) => write!(f, "the person in {camera}'s box {l},{t},{r},{b}"),
        }
    }
}

/// The most pixels a side of a picture has (the camera's size caps it again at detection).
const MAX_PIXELS: f32 = 65_536.0;

impl std::str::FromStr for SeedBox {
    type Err = String;
    /// `CAMERA:LEFT,TOP,RIGHT,BOTTOM` in pixels of that camera's first picture.
    fn from_str(s: &str) -> Result<SeedBox, String> {
        let bad = |why: &str| format!("`{s}`: {why}; write CAMERA:LEFT,TOP,RIGHT,BOTTOM in pixels (for example cam01:300,200,800,1700)");
        let (camera, rest) = s.rsplit_once(':').ok_or_else(|| bad("no camera"))?;
        if camera.is_empty() {
            return Err(bad("no camera"));
        }
        let v: Vec<f32> = rest.split(',').map(|x| x.trim().parse::<f32>()).collect::<Result<_, _>>().map_err(|_| bad("not numbers"))?;
        let [l, t, r, b] = v[..] else { return Err(bad("four numbers are needed")) };
        if !v.iter().all(|x| x.is_finite() && (0.0..=MAX_PIXELS).contains(x)) {
            return Err(bad("a corner outside the picture"));
        }
        if r <= l || b <= t {
            return Err(bad("right must exceed left and bottom top"));
        }
        Ok(SeedBox { camera: camera.to_string(), rect: [l, t, r, b] })
    }
}

impl SeedBox {
    /// The share of `bbox` (centre x, centre y, width, height) inside the box, 0 to 1.
    pub fn covers(&self, bbox: &[f32; 4]) -> f32 {
        let [l, t, r, b] = self.rect;
        let (x0, x1) = (bbox[0] - bbox[2] / 2.0, bbox[0] + bbox[2] / 2.0);
        let (y0, y1) = (bbox[1] - bbox[3] / 2.0, bbox[1] + bbox[3] / 2.0);
        let w = (x1.min(r) - x0.max(l)).max(0.0);
        let h = (y1.min(b) - y0.max(t)).max(0.0);
        let area = bbox[2] * bbox[3];
        if area > 0.0 {
            w * h / area
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_box_is_parsed_and_checked() {
        let b: SeedBox = "cam01:10,20,110,220".parse().unwrap();
        assert_eq!(b, SeedBox { camera: "cam01".into(), rect: [10.0, 20.0, 110.0, 220.0] });
        for bad in ["cam01", ":1,2,3,4", "c:1,2,3", "c:1,2,3,x", "c:5,2,3,4", "c:1,2,3,NaN", "c:-1,2,3,4", "c:1,2,3,1e9"] {
            assert!(bad.parse::<SeedBox>().is_err(), "{bad} was taken");
        }
        // Half of a 100x200 detection centred on the box's left edge lies inside.
        assert!((b.covers(&[10.0, 120.0, 100.0, 200.0]) - 0.5).abs() < 1e-6);
        assert_eq!(b.covers(&[500.0, 120.0, 100.0, 200.0]), 0.0);
    }
}
