//! A Biovision BVH reader: hierarchy, channels, motion, and forward kinematics to world positions.
//! Hand-written because the format is small and the crates for it are unmaintained; errors name the
//! line.

use crate::error::{Error, Result};
use glam::{DMat3, DVec3};
use std::path::Path;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Channel {
    Xposition,
    Yposition,
    Zposition,
    Xrotation,
    Yrotation,
    Zrotation,
}

#[derive(Debug, Clone)]
pub struct BvhJoint {
    pub name: String,
    pub parent: Option<usize>,
    pub offset: DVec3,
    pub channels: Vec<Channel>,
    /// Offset of the End Site, if the joint has one.
    pub end_site: Option<DVec3>,
}

#[derive(Debug, Clone)]
pub struct Bvh {
    pub joints: Vec<BvhJoint>,
    pub frame_time: f64,
    /// Channel values per frame, in joint order then channel order.
    pub frames: Vec<Vec<f64>>,
}

struct Tokens<'a> {
    items: Vec<(usize, &'a str)>,
    at: usize,
    path: &'a Path,
}

impl<'a> Tokens<'a> {
    fn new(text: &'a str, path: &'a Path) -> Self {
        let items = text.lines().enumerate().flat_map(|(i, l)| l.split_whitespace().map(move |t| (i + 1, t))).collect();
        Tokens { items, at: 0, path }
    }
    fn line(&self) -> usize {
        self.items.get(self.at).or(self.items.last()).map_or(1, |t| t.0)
    }
    fn err(&self, what: impl std::fmt::Display) -> Error {
        Error::invalid(self.path, format!("line {}: {what}", self.line()))
    }
    fn next(&mut self) -> Result<&'a str> {
        let t = self.items.get(self.at).ok_or_else(|| self.err("unexpected end of file"))?.1;
        self.at += 1;
        Ok(t)
    }
    fn peek(&self) -> Option<&'a str> {
        self.items.get(self.at).map(|t| t.1)
    }
    fn expect(&mut self, want: &str) -> Result<()> {
        let t = self.next()?;
        if t.eq_ignore_ascii_case(want) {
            Ok(())
        } else {
            self.at -= 1;
            Err(self.err(format!("expected `{want}`, found `{t}`")))
        }
    }
    fn number(&mut self) -> Result<f64> {
        let t = self.next()?;
        match t.parse::<f64>() {
            Ok(x) if x.is_finite() => Ok(x),
            _ => {
                self.at -= 1;
                Err(self.err(format!("expected a number, found `{t}`")))
            }
        }
    }
    fn vec3(&mut self) -> Result<DVec3> {
        Ok(DVec3::new(self.number()?, self.number()?, self.number()?))
    }
}

/// The deepest joint nesting and the most joints a BVH file may have (a human skeleton has about
/// 20 to 70 joints, 10 deep).
pub const MAX_DEPTH: usize = 64;
pub const MAX_JOINTS: usize = 1000;

fn parse_joint(t: &mut Tokens, joints: &mut Vec<BvhJoint>, parent: Option<usize>, depth: usize) -> Result<()> {
    if depth > MAX_DEPTH || joints.len() >= MAX_JOINTS {
        return Err(t.err(format!("joints nested deeper than {MAX_DEPTH} or more than {MAX_JOINTS} of them")));
    }
    let name = t.next()?.to_string();
    t.expect("{")?;
    t.expect("OFFSET")?;
    let offset = t.vec3()?;
    let mut channels = Vec::new();
    if t.peek().is_some_and(|s| s.eq_ignore_ascii_case("CHANNELS")) {
        t.next()?;
        let n = t.number()?;
        if !(0.0..=6.0).contains(&n) || n.fract() != 0.0 {
            return Err(t.err(format!("bad channel count {n}")));
        }
        for _ in 0..n as usize {
            let c = t.next()?;
            channels.push(match c.to_ascii_lowercase().as_str() {
                "xposition" => Channel::Xposition,
                "yposition" => Channel::Yposition,
                "zposition" => Channel::Zposition,
                "xrotation" => Channel::Xrotation,
                "yrotation" => Channel::Yrotation,
                "zrotation" => Channel::Zrotation,
                _ => {
                    t.at -= 1;
                    return Err(t.err(format!("unknown channel `{c}`")));
                }
            });
        }
    }
    let me = joints.len();
    joints.push(BvhJoint { name, parent, offset, channels, end_site: None });
    loop {
        match t.next()? {
            "}" => return Ok(()),
            s if s.eq_ignore_ascii_case("JOINT") => parse_joint(t, joints, Some(me), depth + 1)?,
            s if s.eq_ignore_ascii_case("End") => {
                t.expect("Site")?;
                t.expect("{")?;
                t.expect("OFFSET")?;
                joints[me].end_site = Some(t.vec3()?);
                t.expect("}")?;
            }
            s => {
                t.at -= 1;
                return Err(t.err(format!("expected JOINT, End Site or `}}`, found `{s}`")));
            }
        }
    }
}

impl Bvh {
    pub fn parse(text: &str, path: &Path) -> Result<Bvh> {
        let mut t = Tokens::new(text, path);
        t.expect("HIERARCHY")?;
        t.expect("ROOT")?;
        let mut joints = Vec::new();
        parse_joint(&mut t, &mut joints, None, 0)?;
        t.expect("MOTION")?;
        t.expect("Frames:")?;
        let n = t.number()?;
        if n < 1.0 || n.fract() != 0.0 {
            return Err(t.err(format!("bad frame count {n}")));
        }
        t.expect("Frame")?;
        t.expect("Time:")?;
        let frame_time = t.number()?;
        if !(frame_time > 0.0 && frame_time <= 10.0) {
            return Err(t.err("frame time must be more than 0 and at most 10 s"));
        }
        let per_frame: usize = joints.iter().map(|j| j.channels.len()).sum();
        if per_frame == 0 {
            return Err(t.err("no joint has CHANNELS: there is no motion to read"));
        }
        // The count is only believed as far as the file holds values for it.
        let held = (t.items.len() - t.at) / per_frame;
        if n > held as f64 {
            return Err(t.err(format!("Frames: {n}, but the file holds values for {held} frames of {per_frame} channels")));
        }
        let mut frames = Vec::with_capacity(n as usize);
        for _ in 0..n as usize {
            let mut f = Vec::with_capacity(per_frame);
            for _ in 0..per_frame {
                f.push(t.number()?);
            }
            frames.push(f);
        }
        if let Some(extra) = t.peek() {
            return Err(t.err(format!("more values than {} frames of {per_frame} channels (found `{extra}`)", n)));
        }
        Ok(Bvh { joints, frame_time, frames })
    }

    pub fn load(path: &Path) -> Result<Bvh> {
        Bvh::parse(&crate::error::read_text(path)?, path)
    }

    pub fn find(&self, names: &[&str]) -> Option<usize> {
        names.iter().find_map(|n| self.joints.iter().position(|j| j.name.eq_ignore_ascii_case(n)))
    }

    /// World positions (the file's units and axes) of every joint, and of every End Site, in frame
    /// `f`. End Sites come back as `(joint index, position)`.
    pub fn positions(&self, f: usize) -> (Vec<DVec3>, Vec<(usize, DVec3)>) {
        let values = &self.frames[f];
        let mut at = 0;
        let mut world: Vec<(DMat3, DVec3)> = Vec::with_capacity(self.joints.len());
        let mut ends = Vec::new();
        for (i, j) in self.joints.iter().enumerate() {
            let mut trans = j.offset;
            let mut rot = DMat3::IDENTITY;
            for c in &j.channels {
                let v = values[at];
                at += 1;
                let r = v.to_radians();
                match c {
                    Channel::Xposition => trans.x += v,
                    Channel::Yposition => trans.y += v,
                    Channel::Zposition => trans.z += v,
                    Channel::Xrotation => rot *= DMat3::from_rotation_x(r),
                    Channel::Yrotation => rot *= DMat3::from_rotation_y(r),
                    Channel::Zrotation => rot *= DMat3::from_rotation_z(r),
                }
            }
            let (prot, ppos) = j.parent.map_or((DMat3::IDENTITY, DVec3::ZERO), |p| world[p]);
            let g = (prot * rot, ppos + prot * trans);
            if let Some(e) = j.end_site {
                ends.push((i, g.1 + g.0 * e));
            }
            world.push(g);
        }
        (world.into_iter().map(|w| w.1).collect(), ends)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TINY: &str = "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n JOINT Knee\n {\n  OFFSET 0 -10 0\n  CHANNELS 3 Zrotation Xrotation Yrotation\n  End Site\n  {\n   OFFSET 0 -5 0\n  }\n }\n}\nMOTION\nFrames: 2\nFrame Time: 0.04\n0 100 0 0 0 0 0 0 0\n1 100 0 0 0 0 90 0 0\n";

    #[test]
    fn parses_and_runs_fk() {
        let b = Bvh::parse(TINY, Path::new("t.bvh")).unwrap();
        assert_eq!(b.joints.len(), 2);
        assert_eq!(b.frames.len(), 2);
        let (p, e) = b.positions(1);
        assert!((p[1] - DVec3::new(1.0, 90.0, 0.0)).length() < 1e-9);
        // Knee turned 90 degrees about Z: the shank points along +X.
        assert!((e[0].1 - DVec3::new(6.0, 90.0, 0.0)).length() < 1e-9, "{:?}", e[0]);
    }

    #[test]
    fn errors_name_the_line() {
        for (text, want) in [
            (TINY.replace("OFFSET 0 -10 0", "OFFSET 0 x 0"), "line 8: expected a number, found `x`"),
            (TINY.replace("Frames: 2", "Frames: 3"), "holds values for 2 frames"),
            // Counts are believed only as far as the file holds values for them.
            (TINY.replace("Frames: 2", "Frames: 1000000000000000000"), "holds values for 2 frames of 9 channels"),
            (TINY.replace("Frame Time: 0.04", "Frame Time: 1e6"), "at most 10 s"),
            (
                TINY.replace(" CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n", "")
                    .replace("  CHANNELS 3 Zrotation Xrotation Yrotation\n", ""),
                "no joint has CHANNELS",
            ),
            (TINY.replace("Zrotation Xrotation Yrotation\n  End", "Zrotation Xrotation Wrotation\n  End"), "unknown channel `Wrotation`"),
            ("not a bvh".to_string(), "line 1: expected `HIERARCHY`"),
        ] {
            let e = Bvh::parse(&text, Path::new("m.bvh")).unwrap_err().to_string();
            assert!(e.starts_with("m.bvh: ") && e.contains(want), "{e}");
        }
    }

    #[test]
    fn nesting_is_bounded_not_a_stack_overflow() {
        let mut text = String::from("HIERARCHY\nROOT a\n{\n OFFSET 0 0 0\n CHANNELS 3 Zrotation Xrotation Yrotation\n");
        for _ in 0..20_000 {
            text += "JOINT j\n{\nOFFSET 0 1 0\n";
        }
        let e = Bvh::parse(&text, Path::new("deep.bvh")).unwrap_err().to_string();
        assert!(e.contains("deep.bvh") && e.contains("nested deeper than 64"), "{e}");
    }

    #[test]
    fn reads_the_builtin_walk() {
        let b = Bvh::parse(super::super::BUILTIN_WALK, Path::new("walk")).unwrap();
        assert_eq!(b.frames.len(), 39);
        assert!((1.0 / b.frame_time - 30.0).abs() < 0.01);
    }
}
