//! Caliscope's calibration, `camera_array.toml`: one table `[cameras.<id>]` per camera with
//! `size`, `matrix`, `distortions` (OpenCV's `k1 k2 p1 p2 k3`, or 4 with `fisheye`), `rotation`
//! and `translation` (world to camera, metres), the rotation a Rodrigues vector or, in older
//! files, a 3x3 matrix. Read as Caliscope reads it (`CameraArray.from_toml`): camera `<id>` is
//! named `cam_<id>`, as Caliscope names its videos (`cam_<id>.mp4`) and its own anipose export;
//! cameras marked `ignore` are left out. `rotation_count` turns the pictures for Caliscope's
//! detector only (its points are turned back), so the calibration is of the pictures as
//! recorded and the field is not used.

use super::{calibration, matrix_to_rodrigues, Camera};
use crate::error::{read_text, Error, Result};
use glam::{DMat3, DVec3};
use std::path::Path;
use toml::Value;

/// The file's name in a Caliscope workspace.
pub const FILE: &str = "camera_array.toml";

/// Parses the text of a `camera_array.toml`; `path` names it in errors.
pub fn parse(text: &str, path: &Path) -> Result<Vec<Camera>> {
    let doc: toml::Table =
        toml::from_str(text).map_err(|e| Error::invalid(path, format!("not valid TOML: {}", crate::error::toml_error(text, &e))))?;
    let list = doc
        .get("cameras")
        .and_then(Value::as_table)
        .ok_or_else(|| Error::invalid(path, "no [cameras] table (Caliscope's camera array)"))?;
    let mut cams = Vec::new();
    for (id, value) in list {
        let key = format!("cameras.{id}");
        let bad = |what: &str| Error::invalid(path, format!("camera [{key}]: {what}"));
        let t = value.as_table().ok_or_else(|| bad("not a table"))?;
        if t.get("ignore").and_then(Value::as_bool) == Some(true) {
            continue;
        }
        let n: u32 =
            id.parse().ok().filter(|_| id.chars().all(|c| c.is_ascii_digit())).ok_or_else(|| bad("a camera's id must be a number"))?;
        for f in ["rotation", "translation"] {
            if !t.contains_key(f) {
                return Err(bad(&format!("no `{f}`: the camera has no pose yet (its extrinsic calibration is not done in Caliscope)")));
            }
        }
        let mut t = t.clone();
        t.insert("name".into(), Value::String(format!("cam_{n}")));
        if let Some(m) = t.get("rotation").and_then(Value::as_array).filter(|rows| rows.len() == 3 && rows.iter().all(Value::is_array)) {
            let r =
                rotation(m).ok_or_else(|| bad("`rotation` as a matrix must be 3x3 numbers and a rotation (orthonormal, determinant 1)"))?;
            t.insert("rotation".into(), Value::Array(matrix_to_rodrigues(r).iter().map(|&x| Value::Float(x)).collect()));
        }
        let cam = calibration::camera(&key, &t, path)?;
        if cams.iter().any(|c: &Camera| c.name == cam.name) {
            return Err(bad(&format!("camera `{}` appears twice", cam.name)));
        }
        cams.push(cam);
    }
    if cams.is_empty() {
        return Err(Error::invalid(path, "no camera in [cameras] that is not ignored"));
    }
    cams.sort_by_key(|c| c.name[4..].parse::<u32>().unwrap_or(u32::MAX));
    Ok(cams)
}

/// Reads a `camera_array.toml`.
pub fn load(path: &Path) -> Result<Vec<Camera>> {
    parse(&read_text(path)?, path)
}

/// A 3x3 rotation matrix from rows of numbers; `None` where it is not one (to 1e-6).
fn rotation(rows: &[Value]) -> Option<DMat3> {
    let mut r = [[0.0; 3]; 3];
    for (i, row) in rows.iter().enumerate() {
        let row = row.as_array().filter(|x| x.len() == 3)?;
        for (j, v) in row.iter().enumerate() {
            r[i][j] = calibration::number(v)?;
        }
    }
    let m = DMat3::from_cols(DVec3::from(r[0]), DVec3::from(r[1]), DVec3::from(r[2])).transpose();
    let off = (m.transpose() * m - DMat3::IDENTITY).to_cols_array().iter().fold(0.0f64, |a, x| a.max(x.abs()));
    (off < 1e-6 && (m.determinant() - 1.0).abs() < 1e-6).then_some(m)
}

#[cfg(test)]
mod tests {
    use super::*;

    const TWO: &str = "[cameras.0]\nsize = [640, 480]\nmatrix = [[500.0, 0.0, 320.0], [0.0, 500.0, 240.0], [0.0, 0.0, 1.0]]\n\
        distortions = [0.1, -0.2, 0.0, 0.0, 0.05]\nrotation = [0.0, 0.1, 0.0]\ntranslation = [0.0, 0.0, 2.0]\n\
        [cameras.1]\nsize = [640, 480]\nmatrix = [[500.0, 0.0, 320.0], [0.0, 500.0, 240.0], [0.0, 0.0, 1.0]]\n\
        distortions = [0.1, -0.2, 0.0, 0.0, 0.05]\nrotation = [[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]\ntranslation = [0.0, 0.0, 2.0]\n";

    #[test]
    fn both_forms_of_the_rotation_are_read() {
        let cams = parse(TWO, Path::new("camera_array.toml")).unwrap();
        assert_eq!(cams.iter().map(|c| c.name.as_str()).collect::<Vec<_>>(), ["cam_0", "cam_1"]);
        assert_eq!(cams[0].rotation, [0.0, 0.1, 0.0]);
        // Rows [1 0 0], [0 0 -1], [0 1 0]: a quarter turn about x.
        let r = cams[1].rotation_matrix();
        assert!((r * DVec3::Y - DVec3::Z).length() < 1e-12, "{r:?}");
    }

    #[test]
    fn what_cannot_be_tracked_is_refused_by_name() {
        let p = Path::new("camera_array.toml");
        for (text, says) in [
            (TWO.replace("rotation = [0.0, 0.1, 0.0]\n", ""), "[cameras.0]: no `rotation`"),
            (TWO.replace("[0.0, 0.0, -1.0], [0.0, 1.0, 0.0]", "[0.0, 0.0, -2.0], [0.0, 1.0, 0.0]"), "[cameras.1]: `rotation` as a matrix"),
            (TWO.replace("[cameras.1]", "[cameras.x]"), "must be a number"),
            ("[other]\na = 1\n".to_string(), "no [cameras] table"),
            (TWO.replace("size = [640, 480]\nmatrix", "ignore = true\nsize = [640, 480]\nmatrix"), "not ignored"),
        ] {
            let e = parse(&text, p).unwrap_err().to_string();
            assert!(e.contains(says) && e.contains("camera_array.toml"), "{e}");
        }
    }

    /// A real Caliscope calibration (`tests/data/caliscope`, from Caliscope's own tests: a
    /// 4-camera recording, rotations as 3x3 matrices): every camera read, and a point in front of
    /// them projects where Caliscope's matrices put it (`matrix @ [R | t]`, without distortion
    /// near the principal point).
    #[test]
    fn a_real_camera_array_is_read_as_caliscope_reads_it() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/caliscope/camera_array.toml");
        let text = std::fs::read_to_string(&path).unwrap();
        let cams = load(&path).unwrap();
        assert_eq!(cams.iter().map(|c| c.name.as_str()).collect::<Vec<_>>(), ["cam_0", "cam_1", "cam_2", "cam_3"]);
        assert!(cams.iter().all(|c| (c.width, c.height) == (1280, 720) && c.distortions.len() == 5 && !c.fisheye));
        let doc: toml::Table = toml::from_str(&text).unwrap();
        for c in &cams {
            let t = &doc["cameras"][&c.name[4..]];
            let rows: Vec<Vec<f64>> = t["rotation"]
                .as_array()
                .unwrap()
                .iter()
                .map(|r| r.as_array().unwrap().iter().map(|x| x.as_float().unwrap()).collect())
                .collect();
            let r = c.rotation_matrix();
            for (i, row) in rows.iter().enumerate() {
                for (j, want) in row.iter().enumerate() {
                    assert!((r.row(i)[j] - want).abs() < 1e-9, "{} R[{i}][{j}] {} vs {want}", c.name, r.row(i)[j]);
                }
            }
            // A point of the volume the cameras share, projected by hand from the file's own
            // numbers (`matrix @ (R X + t)`) and by the camera (its distortion set aside).
            let tr: Vec<f64> = t["translation"].as_array().unwrap().iter().map(|x| x.as_float().unwrap()).collect();
            let x = DVec3::new(0.3, 0.2, 0.9);
            let q = DVec3::from_slice(&rows.iter().map(|row| row[0] * x.x + row[1] * x.y + row[2] * x.z).collect::<Vec<_>>())
                + DVec3::from_slice(&tr);
            let want = (c.matrix[0][0] * q.x / q.z + c.matrix[0][2], c.matrix[1][1] * q.y / q.z + c.matrix[1][2]);
            let plain = Camera { distortions: vec![0.0; 5], ..c.clone() };
            let p = plain.projector().project(x.as_vec3()).unwrap();
            assert!(q.z > 0.0 && (p.x as f64 - want.0).abs() < 0.01 && (p.y as f64 - want.1).abs() < 0.01, "{} {p:?} {want:?}", c.name);
        }
        // cam_1 anchors Caliscope's array: at the origin, unturned.
        assert!(cams[1].centre().length() < 0.01 && DVec3::from(cams[1].rotation).length() < 0.01);
    }
}
