//! EasyMocap's calibration: `intri.yml` (per camera `K_<name>` 3x3 and `dist_<name>` 1x5) and
//! `extri.yml` (per camera `R_<name>`, a Rodrigues vector, or `Rot_<name>` 3x3, and `T_<name>`,
//! world to camera), both in OpenCV's FileStorage YAML, with the camera names under `names`. The
//! files hold no image size; the caller supplies it (from the silhouettes).
//!
//! Written by hand: the files use OpenCV's `%YAML:1.0` header and `!!opencv-matrix` tags, which
//! general YAML crates reject, and only this small subset is ever written.

use super::Camera;
use crate::error::{read_text, Error, Result};
use std::collections::HashMap;
use std::path::Path;

/// A matrix of an OpenCV YAML file: rows, columns, values row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct Matrix {
    pub rows: usize,
    pub cols: usize,
    pub data: Vec<f64>,
}

/// The names list and the matrices of one file.
#[derive(Debug, Default)]
pub struct OpenCvYaml {
    pub names: Vec<String>,
    pub matrices: HashMap<String, Matrix>,
}

/// Parses the subset of OpenCV FileStorage YAML that EasyMocap writes.
pub fn parse_opencv_yaml(text: &str, path: &Path) -> Result<OpenCvYaml> {
    let bad = |line: usize, what: String| Error::invalid(path, format!("line {}: {what}", line + 1));
    let mut out = OpenCvYaml::default();
    let lines: Vec<&str> = text.lines().collect();
    let mut i = 0;
    while i < lines.len() {
        let line = lines[i].trim_end();
        let t = line.trim();
        if t.is_empty() || t.starts_with('%') || t == "---" || t.starts_with('#') {
            i += 1;
            continue;
        }
        let Some((key, rest)) = t.split_once(':') else { return Err(bad(i, format!("expected `key: value`, found `{t}`"))) };
        let key = key.trim().to_string();
        let rest = rest.trim();
        if key == "names" {
            i += 1;
            while i < lines.len() && lines[i].trim().starts_with('-') {
                out.names.push(lines[i].trim()[1..].trim().trim_matches('"').to_string());
                i += 1;
            }
            continue;
        }
        if rest != "!!opencv-matrix" {
            // Scalars and other entries (image sizes in some versions) are not needed.
            i += 1;
            continue;
        }
        let start = i;
        let (mut rows, mut cols, mut data) = (None, None, None);
        i += 1;
        while i < lines.len() && lines[i].starts_with(char::is_whitespace) && !lines[i].trim().is_empty() {
            let t = lines[i].trim();
            let (k, v) = t.split_once(':').ok_or_else(|| bad(i, format!("expected `key: value` in matrix `{key}`")))?;
            match k.trim() {
                "rows" => rows = v.trim().parse::<usize>().ok(),
                "cols" => cols = v.trim().parse::<usize>().ok(),
                "data" => {
                    let mut s = v.trim().to_string();
                    while !s.contains(']') {
                        i += 1;
                        let more = lines.get(i).ok_or_else(|| bad(i - 1, format!("matrix `{key}`: `data` never closes with ]")))?;
                        s.push(' ');
                        s.push_str(more.trim());
                    }
                    let inner = s.trim().trim_start_matches('[').trim_end_matches(']');
                    let values: std::result::Result<Vec<f64>, _> =
                        inner.split(',').map(|x| x.trim()).filter(|x| !x.is_empty()).map(|x| x.parse::<f64>()).collect();
                    data = Some(values.map_err(|_| bad(i, format!("matrix `{key}`: `data` must be numbers")))?);
                }
                _ => {}
            }
            i += 1;
        }
        let (Some(rows), Some(cols), Some(data)) = (rows, cols, data) else {
            return Err(bad(start, format!("matrix `{key}` needs rows, cols and data")));
        };
        // Finite in the f32 the tracker computes in, too.
        if data.len() != rows * cols || data.iter().any(|x| !x.is_finite() || !(*x as f32).is_finite()) {
            return Err(bad(
                start,
                format!("matrix `{key}`: {} finite values needed (within f32's range), found {}", rows * cols, data.len()),
            ));
        }
        out.matrices.insert(key, Matrix { rows, cols, data });
    }
    Ok(out)
}

/// Loads `intri.yml` and `extri.yml` from `dir`; `size_of(name)` gives each camera's image size.
pub fn load(dir: &Path, size_of: impl FnMut(&str) -> Result<(u32, u32)>) -> Result<Vec<Camera>> {
    let (ip, ep) = (dir.join("intri.yml"), dir.join("extri.yml"));
    from_texts((&read_text(&ip)?, &ip), (&read_text(&ep)?, &ep), size_of)
}

/// [`load`] of the two files' texts, each with the path that names it in errors.
pub fn from_texts(
    (intri_text, ip): (&str, &Path),
    (extri_text, ep): (&str, &Path),
    mut size_of: impl FnMut(&str) -> Result<(u32, u32)>,
) -> Result<Vec<Camera>> {
    let intri = parse_opencv_yaml(intri_text, ip)?;
    let extri = parse_opencv_yaml(extri_text, ep)?;
    if intri.names.is_empty() {
        return Err(Error::invalid(ip, "no camera `names`"));
    }
    let mut cams = Vec::with_capacity(intri.names.len());
    for (i, name) in intri.names.iter().enumerate() {
        super::check_name(name).map_err(|e| Error::invalid(ip, e))?;
        if intri.names[..i].contains(name) {
            return Err(Error::invalid(ip, format!("camera name `{name}` appears twice in `names`")));
        }
        let get = |y: &OpenCvYaml, p: &Path, key: String, n: usize| -> Result<Vec<f64>> {
            match y.matrices.get(&key) {
                Some(m) if m.data.len() == n => Ok(m.data.clone()),
                Some(m) => Err(Error::invalid(p, format!("`{key}` has {} values, {n} expected", m.data.len()))),
                None => Err(Error::invalid(p, format!("missing `{key}` for camera `{name}`"))),
            }
        };
        let k = get(&intri, ip, format!("K_{name}"), 9)?;
        if !(k[0] > 0.0 && k[4] > 0.0) || k[3] != 0.0 || k[6] != 0.0 || k[7] != 0.0 || k[8] != 1.0 {
            return Err(Error::invalid(ip, format!("`K_{name}` must be [fx, s, cx, 0, fy, cy, 0, 0, 1] with fx, fy > 0")));
        }
        let dist = match intri.matrices.get(&format!("dist_{name}")) {
            Some(m) => m.data.clone(),
            None => vec![0.0; 5],
        };
        let rotation = if let Some(r) = extri.matrices.get(&format!("R_{name}")).filter(|m| m.data.len() == 3) {
            [r.data[0], r.data[1], r.data[2]]
        } else {
            let m = get(&extri, ep, format!("Rot_{name}"), 9)?;
            let rot = glam::DMat3::from_cols_array(&[m[0], m[3], m[6], m[1], m[4], m[7], m[2], m[5], m[8]]);
            let off = (rot.transpose() * rot - glam::DMat3::IDENTITY).to_cols_array().iter().fold(0.0f64, |a, x| a.max(x.abs()));
            if !(off < 1e-3 && rot.determinant() > 0.0) {
                return Err(Error::invalid(
                    ep,
                    format!("`Rot_{name}` is not a rotation (singular or not orthonormal: determinant {:.3})", rot.determinant()),
                ));
            }
            super::matrix_to_rodrigues(rot)
        };
        let t = get(&extri, ep, format!("T_{name}"), 3)?;
        let (width, height) = size_of(name)?;
        cams.push(Camera {
            name: name.clone(),
            width,
            height,
            matrix: [[k[0], k[1], k[2]], [k[3], k[4], k[5]], [k[6], k[7], k[8]]],
            distortions: dist,
            rotation,
            translation: [t[0], t[1], t[2]],
            fisheye: false,
        });
    }
    Ok(cams)
}

fn write_matrix(s: &mut String, key: &str, rows: usize, cols: usize, v: &[f64]) {
    use std::fmt::Write;
    let vals: Vec<String> = v.iter().map(|x| format!("{x:e}")).collect();
    // OpenCV breaks long data over lines; so does this.
    let (a, b) = vals.split_at(vals.len() / 2);
    let _ = writeln!(
        s,
        "{key}: !!opencv-matrix\n   rows: {rows}\n   cols: {cols}\n   dt: d\n   data: [ {},\n       {} ]",
        a.join(", "),
        b.join(", ")
    );
}

/// `intri.yml` and `extri.yml` for `cams`, as EasyMocap writes them (rotations as Rodrigues
/// vectors `R_<name>`; OpenCV's distortion `k1 k2 p1 p2 k3`).
pub fn to_yaml(cams: &[Camera]) -> (String, String) {
    let mut names = String::from("%YAML:1.0\n---\nnames:\n");
    for c in cams {
        names += &format!("   - \"{}\"\n", c.name);
    }
    let (mut intri, mut extri) = (names.clone(), names);
    for c in cams {
        let mut d = c.distortions.clone();
        d.resize(5, 0.0);
        write_matrix(&mut intri, &format!("K_{}", c.name), 3, 3, &c.matrix.concat());
        write_matrix(&mut intri, &format!("dist_{}", c.name), 1, 5, &d);
        write_matrix(&mut extri, &format!("R_{}", c.name), 3, 1, &c.rotation);
        write_matrix(&mut extri, &format!("T_{}", c.name), 3, 1, &c.translation);
    }
    (intri, extri)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_what_easymocap_writes() {
        let mut rig = crate::synth::studio_rig(3, 240, 192);
        rig[1].distortions = vec![0.01, 0.0, 0.0, 0.0];
        let (intri, mut extri) = to_yaml(&rig);
        // The first camera's rotation as a 3x3 matrix instead (EasyMocap writes both forms).
        let r = rig[0].rotation_matrix().transpose().to_cols_array(); // R row-major
        let rod = format!("R_{}: !!opencv-matrix", rig[0].name);
        extri = extri.replacen(&rod, &format!("Rot_{}: !!opencv-matrix", rig[0].name), 1);
        let first_data = extri.find("Rot_cam_01").unwrap();
        let start = extri[first_data..].find("   rows: 3\n   cols: 1").unwrap() + first_data;
        let end = extri[start..].find(" ]").unwrap() + start + 2;
        let vals: Vec<String> = r.iter().map(|x| format!("{x:e}")).collect();
        extri.replace_range(start..end, &format!("   rows: 3\n   cols: 3\n   dt: d\n   data: [ {} ]", vals.join(", ")));
        let d = tempfile::tempdir().unwrap();
        std::fs::write(d.path().join("intri.yml"), &intri).unwrap();
        std::fs::write(d.path().join("extri.yml"), &extri).unwrap();
        let cams = load(d.path(), |_| Ok((240, 192))).unwrap();
        assert_eq!(cams.len(), 3);
        for (c, want) in cams.iter().zip(&rig) {
            assert_eq!(c.name, want.name);
            let p = glam::Vec3::new(0.2, -0.1, 1.1);
            let (a, b) = (c.projector().project(p).unwrap(), want.projector().project(p).unwrap());
            assert!((a - b).length() < 1e-3, "{}: {a} vs {b}", c.name);
        }
        // A singular "rotation" (a row of zeros) is refused, naming the matrix.
        let singular = extri.replacen(&format!("data: [ {}", vals[..3].join(", ")), "data: [ 0e0, 0e0, 0e0", 1);
        assert_ne!(singular, extri);
        std::fs::write(d.path().join("extri.yml"), &singular).unwrap();
        let e = load(d.path(), |_| Ok((240, 192))).unwrap_err().to_string();
        assert!(e.contains("extri.yml") && e.contains("`Rot_cam_01` is not a rotation") && e.contains("determinant 0.000"), "{e}");
        std::fs::write(d.path().join("extri.yml"), &extri).unwrap();
        // A matrix of the wrong size is named, with its file and line.
        std::fs::write(d.path().join("intri.yml"), intri.replacen("   rows: 3\n   cols: 3", "   rows: 3\n   cols: 4", 1)).unwrap();
        let e = load(d.path(), |_| Ok((240, 192))).unwrap_err().to_string();
        assert!(e.contains("intri.yml") && e.contains("K_cam_01") && e.contains("12 finite values"), "{e}");
    }
}
