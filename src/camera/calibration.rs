//! `calibration.toml` in the Pose2Sim/anipose layout: one table per camera with `name`,
//! `size = [W, H]`, `matrix` (3x3), `distortions` (4 or 5 values), `rotation` (Rodrigues, world to
//! camera), `translation` (world to camera, metres) and optional `fisheye`. Tables without a
//! `matrix` (`metadata` and the like) are skipped. Cameras keep the file's order.

use super::Camera;
use crate::error::{read_text, write_atomic, Error, Result};
use std::path::Path;
use toml::Value;

/// A value the tracker can use: finite in f64 and in the f32 the shaders and the PSO compute in
/// (1e39 is a number in TOML and infinity in f32).
pub(super) fn number(v: &Value) -> Option<f64> {
    v.as_float().or_else(|| v.as_integer().map(|i| i as f64)).filter(|x| x.is_finite() && (*x as f32).is_finite())
}

fn numbers(v: &Value) -> Option<Vec<f64>> {
    v.as_array()?.iter().map(number).collect()
}

/// Parses the text of a calibration file; `path` names it in errors.
pub fn parse(text: &str, path: &Path) -> Result<Vec<Camera>> {
    let doc: toml::Table =
        toml::from_str(text).map_err(|e| Error::invalid(path, format!("not valid TOML: {}", crate::error::toml_error(text, &e))))?;
    let mut cams: Vec<Camera> = Vec::new();
    for (key, value) in &doc {
        // `[[cam_01]]` (an array of tables) is a camera written wrongly, not a table to skip.
        if value.as_array().is_some_and(|a| a.iter().any(|v| v.as_table().is_some_and(|t| t.contains_key("matrix")))) {
            return Err(Error::invalid(path, format!("[[{key}]] is an array of tables: a camera is one table, [{key}]")));
        }
        let Some(t) = value.as_table() else { continue };
        if !t.contains_key("matrix") {
            // Pose2Sim's `[metadata]` and the like are skipped; a table with a camera's fields
            // but no matrix is a camera that would silently go missing.
            if let Some(f) = ["size", "distortions", "rotation", "translation"].iter().find(|f| t.contains_key(**f)) {
                return Err(Error::invalid(path, format!("camera [{key}]: has `{f}` but no `matrix`")));
            }
            continue;
        }
        let cam = camera(key, t, path)?;
        if cams.iter().any(|c| c.name == cam.name) {
            return Err(Error::invalid(path, format!("camera [{key}]: camera name `{}` appears twice", cam.name)));
        }
        cams.push(cam);
    }
    if cams.is_empty() {
        return Err(Error::invalid(path, "no camera tables (a camera table has name, size, matrix, distortions, rotation, translation)"));
    }
    Ok(cams)
}

/// One camera table of the Pose2Sim/anipose layout (see the module docs), `key` its table name
/// (its name where it has no `name`); shared with the formats that hold the same fields
/// (`super::caliscope`).
pub(super) fn camera(key: &str, t: &toml::Table, path: &Path) -> Result<Camera> {
    let bad = |what: String| Error::invalid(path, format!("camera [{key}]: {what}"));
    let field = |f: &str| t.get(f).ok_or_else(|| bad(format!("missing `{f}`")));
    let name = match t.get("name") {
        Some(v) => v.as_str().ok_or_else(|| bad("`name` must be a string".into()))?.to_string(),
        None => key.to_string(),
    };
    super::check_name(&name).map_err(&bad)?;
    let size = numbers(field("size")?).filter(|s| s.len() == 2 && s.iter().all(|&x| x >= 1.0 && x.fract() == 0.0 && x < 1e5));
    let size = size.ok_or_else(|| bad("`size` must be [width, height] in whole pixels".into()))?;
    let rows = field("matrix")?.as_array().filter(|r| r.len() == 3).ok_or_else(|| bad("`matrix` must be 3x3".into()))?;
    let mut matrix = [[0.0; 3]; 3];
    for (r, row) in rows.iter().enumerate() {
        let row =
            numbers(row).filter(|x| x.len() == 3).ok_or_else(|| bad("`matrix` must be 3x3 numbers (finite, within f32's range)".into()))?;
        matrix[r].copy_from_slice(&row);
    }
    if !(matrix[0][0] > 0.0 && matrix[1][1] > 0.0) || matrix[1][0] != 0.0 || matrix[2] != [0.0, 0.0, 1.0] {
        return Err(bad("`matrix` must be [[fx, s, cx], [0, fy, cy], [0, 0, 1]] with fx, fy > 0".into()));
    }
    // A focal length of 1e-300 is positive and 0 in f32; one of 1e30 sees nothing.
    for (what, v) in [("fx", matrix[0][0]), ("fy", matrix[1][1]), ("cx", matrix[0][2].abs()), ("cy", matrix[1][2].abs())] {
        if what.starts_with('f') || v != 0.0 {
            crate::limits::check(v, crate::limits::PIXELS).map_err(|e| bad(format!("`matrix` {what} {e} pixels")))?;
        }
    }
    let fisheye = match t.get("fisheye") {
        None => false,
        Some(v) => v.as_bool().ok_or_else(|| bad("`fisheye` must be true or false".into()))?,
    };
    let distortions = numbers(field("distortions")?).ok_or_else(|| bad("`distortions` must be numbers".into()))?;
    let ok_len = if fisheye { distortions.len() == 4 } else { matches!(distortions.len(), 4 | 5) };
    if !ok_len {
        return Err(bad(format!(
            "`distortions` has {} values; expected {}",
            distortions.len(),
            if fisheye { "4 (fisheye k1..k4)" } else { "4 or 5 (k1 k2 p1 p2 [k3])" }
        )));
    }
    for (i, &k) in distortions.iter().enumerate() {
        crate::limits::check(k, crate::limits::DISTORTION)
            .map_err(|e| bad(format!("`distortions` value {} is {e}: no real lens", i + 1)))?;
    }
    let vec3 = |f: &str| -> Result<[f64; 3]> {
        let v = numbers(field(f)?)
            .filter(|v| v.len() == 3)
            .ok_or_else(|| bad(format!("`{f}` must be 3 numbers (finite, within f32's range)")))?;
        Ok([v[0], v[1], v[2]])
    };
    let (rotation, translation) = (vec3("rotation")?, vec3("translation")?);
    Ok(Camera { name, width: size[0] as u32, height: size[1] as u32, matrix, distortions, rotation, translation, fisheye })
}

/// Reads a calibration file.
pub fn load(path: &Path) -> Result<Vec<Camera>> {
    parse(&read_text(path)?, path)
}

/// The text of a calibration file for `cams`, in their order, with a `metadata` table at the end.
pub fn to_toml_string(cams: &[Camera]) -> String {
    let mut doc = toml::Table::new();
    let arr = |x: &[f64]| Value::Array(x.iter().map(|&v| Value::Float(v)).collect());
    for c in cams {
        let mut t = toml::Table::new();
        t.insert("name".into(), Value::String(c.name.clone()));
        t.insert("size".into(), arr(&[c.width as f64, c.height as f64]));
        t.insert("matrix".into(), Value::Array(c.matrix.iter().map(|r| arr(r)).collect()));
        t.insert("distortions".into(), arr(&c.distortions));
        t.insert("rotation".into(), arr(&c.rotation));
        t.insert("translation".into(), arr(&c.translation));
        t.insert("fisheye".into(), Value::Boolean(c.fisheye));
        doc.insert(c.name.clone(), Value::Table(t));
    }
    let mut meta = toml::Table::new();
    meta.insert("adjusted".into(), Value::Boolean(false));
    meta.insert("error".into(), Value::Float(0.0));
    doc.insert("metadata".into(), Value::Table(meta));
    toml::to_string(&doc).expect("a table of plain values serialises")
}

/// Writes a calibration file.
pub fn save(path: &Path, cams: &[Camera]) -> Result<()> {
    write_atomic(path, to_toml_string(cams).as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    const POSE2SIM: &str = r#"
[cam_2]
name = "cam_2"
size = [ 1920.0, 1080.0]
matrix = [ [ 1203.2, 0.0, 959.5], [ 0.0, 1203.2, 539.5], [ 0.0, 0.0, 1.0]]
distortions = [ -0.04, 0.02, 0.0, 0.0]
rotation = [ 1.57, -0.07, 0.08]
translation = [ 0.12, 0.9, 3.6]
fisheye = false

[cam_10]
name = "cam_10"
size = [ 1920, 1080]
matrix = [ [ 1200, 0, 960], [ 0, 1200, 540], [ 0, 0, 1]]
distortions = [ -0.04, 0.02, 0.0, 0.0, 0.001]
rotation = [ 1.5, 0.1, 0.0]
translation = [ 0.0, 1.0, 3.0]

[metadata]
adjusted = false
error = 0.0
"#;

    #[test]
    fn reads_pose2sim_in_file_order() {
        let cams = parse(POSE2SIM, Path::new("calibration.toml")).unwrap();
        let names: Vec<_> = cams.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names, ["cam_2", "cam_10"]);
        assert_eq!((cams[1].width, cams[1].height), (1920, 1080));
        assert_eq!(cams[1].distortions.len(), 5);
        assert!(!cams[1].fisheye);
    }

    #[test]
    fn round_trip() {
        let cams: Vec<Camera> = (0..12)
            .map(|i| {
                let a = i as f64 * 0.5;
                let mut c = Camera::look_at(
                    &format!("cam_{}", i + 1),
                    720,
                    576,
                    800.0 + i as f64,
                    DVec3::new(4.0 * a.cos(), 4.0 * a.sin(), 2.0),
                    DVec3::new(0.0, 0.0, 1.0),
                );
                c.distortions = vec![0.01 * i as f64, -0.002, 0.0005, 0.0, 0.0001];
                c
            })
            .collect();
        let back = parse(&to_toml_string(&cams), Path::new("x.toml")).unwrap();
        assert_eq!(back, cams);
    }

    #[test]
    fn errors_name_the_file_and_field() {
        let cases = [
            ("[cam]\nmatrix = 3\n", "`size`"),
            ("not toml = = 1", "not valid TOML"),
            ("[metadata]\nerror = 0.0\n", "no camera tables"),
            ("[cam_09]\nname = \"cam_09\"\nsize = [96, 80]\nrotation = [0, 0, 0]\n", "camera [cam_09]: has `size` but no `matrix`"),
            (&POSE2SIM.replace("[ -0.04, 0.02, 0.0, 0.0]", "[1.0, 2.0]"), "`distortions` has 2 values"),
            (&POSE2SIM.replace("[ 0.12, 0.9, 3.6]", "[0.1, nan, 3.0]"), "`translation`"),
            (&POSE2SIM.replace("1203.2, 0.0, 959.5", "0.0, 0.0, 959.5"), "fx, fy > 0"),
        ];
        for (text, want) in cases {
            let e = parse(text, Path::new("cap/calibration.toml")).unwrap_err().to_string();
            assert!(e.starts_with("cap/calibration.toml: ") && e.contains(want), "{e}");
        }
    }
}
