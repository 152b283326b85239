//! Qualisys' calibration, `*.qca.txt` (XML): per `<camera>` its `serial`, the video window
//! `fov_video` (pixels), `intrinsic` (focal lengths and principal point in 1/64 pixel) and
//! `transform` (the camera's orientation `r11..r33` and its centre `x y z` in millimetres, in the
//! lab's frame). Read as Pose2Sim reads it (`calibration.py`, `read_qca` and `calib_qca_fun`), so
//! that a Qualisys lab gets the cameras Pose2Sim would give it: the cameras with a video model
//! (`video`, `hybrid` or `none`; marker-only cameras have no pictures), in the natural order of
//! their serials; the distortion coefficients divided by 64 as Pose2Sim does; the camera turned by
//! half a turn about its x axis into OpenCV's (y down, z forward).

use super::Camera;
use crate::error::{read_text, Error, Result};
use glam::{DMat3, DVec3};
use std::path::Path;

/// The file ending that marks a Qualisys calibration.
pub const SUFFIX: &str = ".qca.txt";

/// Parses the text of a `.qca.txt` file; `path` names it in errors.
pub fn parse(text: &str, path: &Path) -> Result<Vec<Camera>> {
    let doc = roxmltree::Document::parse(text).map_err(|e| Error::invalid(path, format!("not valid XML: {e}")))?;
    let root = doc.root_element();
    if root.tag_name().name() != "calibration" {
        return Err(Error::invalid(
            path,
            format!("not a Qualisys calibration: the root element is <{}>, not <calibration>", root.tag_name().name()),
        ));
    }
    let list = root.children().find(|n| n.has_tag_name("cameras")).ok_or_else(|| Error::invalid(path, "no <cameras> element"))?;
    let mut cams = Vec::new();
    for (i, node) in list.children().filter(|n| n.has_tag_name("camera")).enumerate() {
        let model = node.attribute("model").unwrap_or("").to_ascii_lowercase();
        if !["video", "hybrid", "none"].iter().any(|m| model.contains(m)) {
            continue;
        }
        cams.push(camera(node, i, path)?);
    }
    if cams.is_empty() {
        return Err(Error::invalid(path, "no video camera (a <camera> whose model is video, hybrid or none)"));
    }
    cams.sort_by_key(|c| natural_key(&c.name));
    for pair in cams.windows(2) {
        if pair[0].name == pair[1].name {
            return Err(Error::invalid(path, format!("camera serial `{}` appears twice", pair[0].name)));
        }
    }
    Ok(cams)
}

/// Reads a `.qca.txt` file.
pub fn load(path: &Path) -> Result<Vec<Camera>> {
    parse(&read_text(path)?, path)
}

/// One `<camera>` element, the `i`-th.
fn camera(node: roxmltree::Node, i: usize, path: &Path) -> Result<Camera> {
    let name = node.attribute("serial").ok_or_else(|| Error::invalid(path, format!("camera {}: no `serial`", i + 1)))?.to_string();
    let bad = |what: String| Error::invalid(path, format!("camera `{name}`: {what}"));
    super::check_name(&name).map_err(&bad)?;
    let child = |tag: &str| node.children().find(|n| n.has_tag_name(tag)).ok_or_else(|| bad(format!("no <{tag}>")));
    let (fov, intrinsic, transform) = (child("fov_video")?, child("intrinsic")?, child("transform")?);
    let num = |n: roxmltree::Node, a: &str| -> Result<f64> {
        let v = n.attribute(a).ok_or_else(|| bad(format!("<{}> has no `{a}`", n.tag_name().name())))?;
        v.trim()
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite() && (*x as f32).is_finite())
            .ok_or_else(|| bad(format!("<{}> `{a}` = `{v}` is not a finite number", n.tag_name().name())))
    };
    let (left, top) = (num(fov, "left")?, num(fov, "top")?);
    let (w, h) = (num(fov, "right")? - left + 1.0, num(fov, "bottom")? - top + 1.0);
    if !(w >= 1.0 && h >= 1.0 && w < 1e5 && h < 1e5 && w.fract() == 0.0 && h.fract() == 0.0) {
        return Err(bad(format!("<fov_video> gives a {w}x{h} window: expected whole pixels, 1 to 99999")));
    }
    let sub = |a: &str| Ok::<f64, Error>(num(intrinsic, a)? / 64.0);
    let (fu, fv) = (sub("focalLengthU")?, sub("focalLengthV")?);
    if !(fu > 0.0 && fv > 0.0) {
        return Err(bad(format!("focal lengths {fu} and {fv} pixels: expected both above 0")));
    }
    let matrix = [[fu, 0.0, sub("centerPointU")? - left], [0.0, fv, sub("centerPointV")? - top], [0.0, 0.0, 1.0]];
    let distortions =
        vec![sub("radialDistortion1")?, sub("radialDistortion2")?, sub("tangentalDistortion1")?, sub("tangentalDistortion2")?];
    let mut m = [[0.0; 3]; 3];
    for (r, row) in m.iter_mut().enumerate() {
        for (c, v) in row.iter_mut().enumerate() {
            *v = num(transform, &format!("r{}{}", r + 1, c + 1))?;
        }
    }
    // The rows of `r11..r33` are the camera's axes in the lab, Qualisys' camera looking down its
    // -z with y up: turned half a turn about x, they are OpenCV's world-to-camera rotation.
    let axes = DMat3::from_cols_array_2d(&m).transpose();
    if (axes.transpose() * axes - DMat3::IDENTITY).to_cols_array().iter().any(|e| e.abs() > 1e-3) {
        return Err(bad("<transform> r11..r33 is not a rotation".into()));
    }
    let rot = DMat3::from_diagonal(DVec3::new(1.0, -1.0, -1.0)) * axes;
    let centre = DVec3::new(num(transform, "x")?, num(transform, "y")?, num(transform, "z")?) / 1000.0;
    Ok(Camera {
        name,
        width: w as u32,
        height: h as u32,
        matrix,
        distortions,
        rotation: super::matrix_to_rodrigues(rot),
        translation: (-(rot * centre)).into(),
        fisheye: false,
    })
}

/// Serials in natural order: `cam2` before `cam10`.
fn natural_key(s: &str) -> Vec<(u8, u64, String)> {
    let mut out = Vec::new();
    let mut rest = s;
    while let Some(c) = rest.chars().next() {
        let n = rest.find(|x: char| x.is_ascii_digit() != c.is_ascii_digit()).unwrap_or(rest.len());
        let (part, tail) = rest.split_at(n);
        out.push(match part.parse::<u64>() {
            Ok(v) if c.is_ascii_digit() => (0, v, String::new()),
            _ => (1, 0, part.to_lowercase()),
        });
        rest = tail;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn natural_order() {
        let mut v = vec!["cam10", "cam2", "Cam1", "cam2b"];
        v.sort_by_key(|s| natural_key(s));
        assert_eq!(v, ["Cam1", "cam2", "cam2b", "cam10"]);
    }

    #[test]
    fn errors_name_the_camera_and_attribute() {
        let cam = r#"<calibration><cameras><camera serial="c1" model="none">
            <fov_video left="0" top="0" right="99" bottom="79"/>
            <transform r11="1" r12="0" r13="0" r21="0" r22="1" r23="0" r31="0" r32="0" r33="1" x="0" y="0" z="3000"/>
            <intrinsic focalLengthU="6400" focalLengthV="6400" centerPointU="3200" centerPointV="2560"
              radialDistortion1="0" radialDistortion2="0" tangentalDistortion1="0" tangentalDistortion2="0"/>
            </camera></cameras></calibration>"#;
        let p = Path::new("Calib.qca.txt");
        let ok = parse(cam, p).unwrap();
        assert_eq!((ok[0].width, ok[0].height, ok[0].matrix[0][0]), (100, 80, 100.0));
        for (text, want) in [
            (cam.replace("r22=\"1\"", "r22=\"2\""), "not a rotation"),
            (cam.replace("x=\"0\"", "x=\"inf\""), "`x` = `inf`"),
            (cam.replace("focalLengthU=\"6400\"", ""), "no `focalLengthU`"),
            (cam.replace("model=\"none\"", "model=\"Miqus M3\""), "no video camera"),
            (cam.replace("serial=\"c1\"", "serial=\"../x\""), "plain file name"),
            ("<calib/>".to_string(), "not a Qualisys calibration"),
            ("<calibration".to_string(), "not valid XML"),
        ] {
            let e = parse(&text, p).unwrap_err().to_string();
            assert!(e.starts_with("Calib.qca.txt: ") && e.contains(want), "{e}");
        }
    }
}
