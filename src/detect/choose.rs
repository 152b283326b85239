//! Of the people the detector finds in the first frame of each camera, the one the rig sees in
//! most views: every pair of detections in two cameras is a candidate point in the world (their
//! hips' rays, nearest point), and a candidate's support is the cameras with a detection whose
//! hips lie within [`super::follow::MAX_JUMP`] of its projection. The most supported (then the
//! nearest fitting) is person 0, the next distinct one person 1, and so on; a single camera
//! ranks its detections by score. Picking the most confident per camera would follow whoever
//! stands nearest to each lens. A seed box on one camera picks the person of the detection inside
//! it instead.

use super::blazepose::Detection;
use super::follow::MAX_JUMP;
use super::person::{Person, SeedBox};
use crate::camera::Camera;
use crate::keypoints::triangulate::{poses, ray, undistort};
use glam::{DVec3, Vec2};

/// Two candidates nearer than this (metres) are one person.
pub const SAME_PERSON_M: f64 = 0.5;

/// One person seen across views: his hips in the world (where two views saw him) and per camera
/// where his hips are expected in its picture.
#[derive(Debug, Clone, PartialEq)]
pub struct Chosen {
    pub world: Option<DVec3>,
    pub expected: Vec<Option<[f32; 2]>>,
    /// The cameras whose detections agree with him.
    pub views: usize,
}

/// One person the rig sees: his hips in the world, the cameras that see him and his detection in
/// each, (camera, index in its `found`).
struct Seen {
    world: DVec3,
    used: Vec<(usize, usize)>,
}

/// The people seen by two views or more in `found` (per camera, the detections of one frame),
/// the most seen first.
fn people(cams: &[Camera], found: &[Vec<Detection>]) -> Vec<Seen> {
    let pose = poses(cams);
    let mut cands: Vec<(usize, f64, DVec3, Vec<(usize, usize)>)> = Vec::new();
    for a in 0..cams.len() {
        for b in a + 1..cams.len() {
            for da in &found[a] {
                for db in &found[b] {
                    let rays: Option<Vec<_>> =
                        [(a, da), (b, db)].iter().map(|(c, d)| hips_xy(&cams[*c], d).map(|xy| ray(pose[*c], xy))).collect();
                    let Some(x) = rays.and_then(|r| crate::geometry::nearest_point(&r)) else { continue };
                    let (miss, used) = support(cams, found, x);
                    if used.len() >= 2 {
                        cands.push((used.len(), miss, x, used));
                    }
                }
            }
        }
    }
    cands.sort_by(|p, q| q.0.cmp(&p.0).then(p.1.total_cmp(&q.1)));
    // Best first, each detection one person's: a pair of two people's detections meets
    // somewhere (a ghost), but by then its detections are taken.
    let mut distinct: Vec<Seen> = Vec::new();
    let mut taken: Vec<(usize, usize)> = Vec::new();
    for (_, _, x, used) in cands {
        let free: Vec<_> = used.into_iter().filter(|u| !taken.contains(u)).collect();
        if free.len() >= 2 && distinct.iter().all(|p| (x - p.world).length() > SAME_PERSON_M) {
            taken.extend(&free);
            distinct.push(Seen { world: x, used: free });
        }
    }
    distinct
}

impl Seen {
    fn chosen(&self, cams: &[Camera]) -> Chosen {
        let expected = cams.iter().map(|c| c.projector().project(self.world.as_vec3()).map(|p| [p.x, p.y])).collect();
        Chosen { world: Some(self.world), expected, views: self.used.len() }
    }
}

/// The person `who` names in `found` (per camera, the detections of one frame); `None` where
/// there is no such person, an error where the box names no camera of the rig.
pub fn choose_person(cams: &[Camera], found: &[Vec<Detection>], who: &Person) -> Result<Option<Chosen>, String> {
    let Some(seed) = &who.seed else { return Ok(choose(cams, found, who.rank)) };
    let Some(c) = cams.iter().position(|cam| cam.name == seed.camera) else {
        let names: Vec<&str> = cams.iter().map(|c| c.name.as_str()).collect();
        return Err(format!("--person-box names camera {}, which the capture has not ({})", seed.camera, names.join(", ")));
    };
    Ok(choose_boxed(cams, found, c, seed))
}

/// Person `n` (0: the most seen) of `found`; `None` where there are not that many.
pub fn choose(cams: &[Camera], found: &[Vec<Detection>], n: usize) -> Option<Chosen> {
    let distinct = people(cams, found);
    if let Some(p) = distinct.get(n) {
        return Some(p.chosen(cams));
    }
    // No two views agree on anyone: each camera's n-th most confident.
    if !distinct.is_empty() {
        return None;
    }
    let expected: Vec<_> = found.iter().map(|f| f.get(n).map(|d| d.keypoints[0])).collect();
    let views = expected.iter().filter(|e| e.is_some()).count();
    (views > 0).then_some(Chosen { world: None, expected, views })
}

/// The person whose detection in camera `c` lies most inside `seed` (at least
/// [`MIN_IN_BOX`] of it), followed into the other views where two or more see him; seen by `c`
/// alone, the others follow their most confident detection.
pub fn choose_boxed(cams: &[Camera], found: &[Vec<Detection>], c: usize, seed: &SeedBox) -> Option<Chosen> {
    let (i, share) = found[c].iter().enumerate().map(|(i, d)| (i, seed.covers(&d.bbox))).max_by(|a, b| a.1.total_cmp(&b.1))?;
    if share < MIN_IN_BOX {
        return None;
    }
    if let Some(p) = people(cams, found).iter().find(|p| p.used.contains(&(c, i))) {
        return Some(p.chosen(cams));
    }
    let expected = (0..cams.len()).map(|k| (k == c).then(|| found[c][i].keypoints[0])).collect();
    Some(Chosen { world: None, expected, views: 1 })
}

/// The least share of a detection inside a seed box for it to be the one meant.
pub const MIN_IN_BOX: f32 = 0.5;

/// The undistorted normalised coordinates of a detection's hips.
fn hips_xy(cam: &Camera, d: &Detection) -> Option<glam::DVec2> {
    undistort(cam, Vec2::from(d.keypoints[0]))
}

/// The sum of the misses (in squares' sides) and the detections (camera, index) whose hips are
/// within [`MAX_JUMP`] of `x`'s projection, the nearest in each camera.
fn support(cams: &[Camera], found: &[Vec<Detection>], x: DVec3) -> (f64, Vec<(usize, usize)>) {
    let (mut miss, mut used) = (0.0, Vec::new());
    for (c, (cam, dets)) in cams.iter().zip(found).enumerate() {
        let Some(p) = cam.projector().project(x.as_vec3()) else { continue };
        let best = dets
            .iter()
            .enumerate()
            .map(|(i, d)| (i, ((Vec2::from(d.keypoints[0]) - p).length() / d.square().side) as f64))
            .min_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((i, m)) = best.filter(|b| b.1 <= MAX_JUMP as f64) {
            miss += m;
            used.push((c, i));
        }
    }
    (miss, used)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn detection_of(cam: &Camera, hips: DVec3, score: f32) -> Detection {
        let p = |x: DVec3| cam.projector().project(x.as_vec3()).unwrap();
        let (c, top) = (p(hips), p(hips + DVec3::new(0.0, 0.0, 1.0)));
        Detection { bbox: [c.x, c.y, 100.0, 200.0], keypoints: [[c.x, c.y], [top.x, top.y], [c.x, c.y], [c.x, c.y]], score }
    }

    #[test]
    fn the_person_every_camera_sees_wins_over_the_one_nearest_two_lenses() {
        let target = DVec3::new(0.0, 0.0, 1.0);
        let cams: Vec<Camera> = (0..4)
            .map(|i| {
                let a = i as f64 * std::f64::consts::FRAC_PI_2;
                Camera::look_at(&format!("c{i}"), 640, 480, 500.0, DVec3::new(4.0 * a.cos(), 4.0 * a.sin(), 1.2), target)
            })
            .collect();
        let subject = DVec3::new(0.2, -0.1, 0.95);
        // A bystander seen by cameras 0 and 1 only, more confidently than the subject.
        let bystander = DVec3::new(2.0, 1.5, 0.95);
        let found: Vec<Vec<Detection>> = cams
            .iter()
            .enumerate()
            .map(|(i, c)| {
                let mut v = vec![detection_of(c, subject, 0.6)];
                if i < 2 {
                    v.insert(0, detection_of(c, bystander, 0.95));
                }
                v
            })
            .collect();
        let p0 = choose(&cams, &found, 0).unwrap();
        assert_eq!(p0.views, 4);
        assert!((p0.world.unwrap() - subject).length() < 1e-3);
        let p1 = choose(&cams, &found, 1).unwrap();
        assert!((p1.world.unwrap() - bystander).length() < 1e-3, "person 1 is the bystander");
        assert!(choose(&cams, &found, 2).is_none());
        // A box around the bystander in camera 0 picks him, and another camera's name is refused.
        let at = cams[0].projector().project(bystander.as_vec3()).unwrap();
        let around = |x: f32, y: f32| SeedBox { camera: "c0".into(), rect: [x - 80.0, y - 150.0, x + 80.0, y + 150.0] };
        let boxed = choose_person(&cams, &found, &Person { rank: 0, seed: Some(around(at.x, at.y)) }).unwrap().unwrap();
        assert!((boxed.world.unwrap() - bystander).length() < 1e-3, "the box picks the bystander");
        let corner = SeedBox { camera: "c0".into(), rect: [0.0, 0.0, 30.0, 30.0] };
        assert!(choose_boxed(&cams, &found, 0, &corner).is_none(), "a box on nobody picks nobody");
        let elsewhere = SeedBox { camera: "c9".into(), rect: [0.0, 0.0, 10.0, 10.0] };
        assert!(choose_person(&cams, &found, &Person { rank: 0, seed: Some(elsewhere) }).is_err());
    }
}
