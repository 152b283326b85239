//! Body dimensions: segment lengths and girths in metres, read from a small TOML body file.
//!
//! Every field is optional in the file. If `height` is given, the adult default is first scaled
//! uniformly to that height; fields named explicitly then override the scaled values.

use crate::error::{read_text, Error, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Segment lengths and girths of the body model (metres).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodyDims {
    /// Pelvis centre (root) down to the line through both hip joints.
    pub hip_drop: f32,
    /// Hip line centre to each hip joint.
    pub hip_half_width: f32,
    pub thigh: f32,
    pub shank: f32,
    /// Ankle joint above the sole.
    pub ankle_height: f32,
    /// Pelvis centre up to the neck base.
    pub torso_length: f32,
    /// Neck base up to the head joint (skull base).
    pub neck_length: f32,
    /// Head joint up to the top of the head.
    pub head_top: f32,
    /// Neck base to each clavicle root (sideways), and clavicle root to shoulder.
    pub clavicle: f32,
    pub upper_arm: f32,
    pub forearm: f32,
    /// Wrist to finger tips (skin only; the skeleton ends at the wrist).
    pub hand: f32,
    /// Ankle to toe tip (skin only).
    pub foot: f32,
    /// Torso width at the chest and hips, and its depth (front to back).
    pub chest_width: f32,
    pub hip_width: f32,
    pub torso_depth: f32,
    /// Radii of the limb segments and the head.
    pub upper_arm_radius: f32,
    pub forearm_radius: f32,
    pub thigh_radius: f32,
    pub shank_radius: f32,
    pub neck_radius: f32,
    pub head_radius: f32,
}

impl Default for BodyDims {
    /// An adult of 1.75 m.
    fn default() -> Self {
        BodyDims {
            hip_drop: 0.06,
            hip_half_width: 0.09,
            thigh: 0.44,
            shank: 0.43,
            ankle_height: 0.08,
            torso_length: 0.48,
            neck_length: 0.11,
            head_top: 0.15,
            clavicle: 0.17,
            upper_arm: 0.29,
            forearm: 0.26,
            hand: 0.10,
            foot: 0.20,
            chest_width: 0.34,
            hip_width: 0.33,
            torso_depth: 0.21,
            upper_arm_radius: 0.05,
            forearm_radius: 0.04,
            thigh_radius: 0.075,
            shank_radius: 0.055,
            neck_radius: 0.055,
            head_radius: 0.095,
        }
    }
}

/// The file's shape: every field optional, `height` as a shorthand for uniform scaling.
#[derive(Debug, Default, Deserialize)]
struct BodyFile {
    height: Option<f32>,
    #[serde(flatten)]
    fields: toml::Table,
}

impl BodyDims {
    /// Standing height, sole to head top.
    pub fn height(&self) -> f32 {
        self.ankle_height + self.shank + self.thigh + self.hip_drop + self.torso_length + self.neck_length + self.head_top
    }

    /// Height of the pelvis centre (the root joint) above the soles when standing straight.
    pub fn root_height(&self) -> f32 {
        self.ankle_height + self.shank + self.thigh + self.hip_drop
    }

    /// These dimensions scaled uniformly so that `height()` becomes `height`.
    pub fn scaled_to(&self, height: f32) -> BodyDims {
        let s = height / self.height();
        let mut v = toml::Value::try_from(self).expect("BodyDims serialises");
        if let toml::Value::Table(t) = &mut v {
            for (_, x) in t.iter_mut() {
                if let toml::Value::Float(f) = x {
                    *f *= s as f64;
                }
            }
        }
        v.try_into().expect("BodyDims deserialises")
    }

    /// These dimensions with the named fields multiplied by `s` (unknown names are ignored).
    pub fn with_scaled(&self, fields: &[&str], s: f32) -> BodyDims {
        let mut v = toml::Value::try_from(self).expect("BodyDims serialises");
        if let toml::Value::Table(t) = &mut v {
            for (k, x) in t.iter_mut() {
                if let (true, toml::Value::Float(f)) = (fields.contains(&k.as_str()), x) {
                    *f *= s as f64;
                }
            }
        }
        v.try_into().expect("BodyDims deserialises")
    }

    /// Parses a body file (see the module docs). `path` is only used in error messages.
    pub fn from_toml_str(text: &str, path: &Path) -> Result<BodyDims> {
        let file: BodyFile =
            toml::from_str(text).map_err(|e| Error::invalid(path, format!("not a body file: {}", crate::error::toml_error(text, &e))))?;
        let base = match file.height {
            Some(h) if !(1.0..=2.5).contains(&h) => return Err(Error::invalid(path, format!("height = {h} m is outside 1.0..2.5 m"))),
            Some(h) => BodyDims::default().scaled_to(h),
            None => BodyDims::default(),
        };
        let mut merged = match toml::Value::try_from(base).expect("BodyDims serialises") {
            toml::Value::Table(t) => t,
            _ => unreachable!("a struct serialises to a table"),
        };
        for (k, v) in file.fields {
            if !merged.contains_key(&k) {
                return Err(Error::invalid(path, format!("unknown field `{k}`")));
            }
            let x = v.as_float().or_else(|| v.as_integer().map(|i| i as f64));
            match x {
                Some(x) if x > 0.0 && x < 2.0 => {
                    merged.insert(k, toml::Value::Float(x));
                }
                _ => return Err(Error::invalid(path, format!("`{k}` must be a length in metres between 0 and 2, got {v}"))),
            }
        }
        toml::Value::Table(merged).try_into().map_err(|e: toml::de::Error| Error::invalid(path, e.message().to_string()))
    }

    /// Every length in [`crate::limits::BODY_M`]: a body read from elsewhere than a body file
    /// (a poses.json) before it is used.
    pub fn check(&self) -> std::result::Result<(), String> {
        let toml::Value::Table(t) = toml::Value::try_from(*self).expect("BodyDims serialises") else {
            unreachable!("a struct serialises to a table")
        };
        for (k, v) in t {
            let x = v.as_float().unwrap_or(f64::NAN);
            crate::limits::check(x, crate::limits::BODY_M).map_err(|e| format!("`{k}` {e} m"))?;
        }
        Ok(())
    }

    /// Reads a body file from disk.
    pub fn load(path: &Path) -> Result<BodyDims> {
        BodyDims::from_toml_str(&read_text(path)?, path)
    }

    /// The body file text for these dimensions (all fields written).
    pub fn to_toml_string(&self) -> String {
        format!("# vk-posetrack body file: lengths and radii in metres\n{}", toml::to_string(self).expect("BodyDims serialises"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_is_an_adult() {
        let d = BodyDims::default();
        assert!((d.height() - 1.75).abs() < 1e-5, "{}", d.height());
    }

    #[test]
    fn height_scales_and_fields_override() {
        let d = BodyDims::from_toml_str("height = 1.60\nthigh = 0.5\n", Path::new("b.toml")).unwrap();
        assert!((d.thigh - 0.5).abs() < 1e-6);
        let s = BodyDims::default().scaled_to(1.6);
        assert!((d.shank - s.shank).abs() < 1e-6 && (s.height() - 1.6).abs() < 1e-5);
    }

    #[test]
    fn round_trip_and_errors() {
        let d = BodyDims::default().scaled_to(1.8);
        let back = BodyDims::from_toml_str(&d.to_toml_string(), Path::new("b.toml")).unwrap();
        assert!((back.height() - d.height()).abs() < 1e-5);
        let e = BodyDims::from_toml_str("thigh = -1\n", Path::new("b.toml")).unwrap_err().to_string();
        assert!(e.contains("b.toml") && e.contains("thigh"), "{e}");
        let e = BodyDims::from_toml_str("tail = 0.3\n", Path::new("b.toml")).unwrap_err().to_string();
        assert!(e.contains("unknown field"), "{e}");
        let e = BodyDims::from_toml_str("height = 100\n", Path::new("b.toml")).unwrap_err().to_string();
        assert!(e.contains("height"), "{e}");
    }
}
