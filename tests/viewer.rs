//! The viewer page in a real browser (Debian's headless Chromium): a tracked take's page opened at
//! a frame and a camera, its drawn joints checked against the run's joints projected by the
//! tracker's own camera model (from the page's report) and found in the screenshot's pixels, no
//! console message, no error, no request leaving the page; and `batch --view`'s pages and index.
//!
//! Without Chromium (`chromium` on the PATH, or VK_POSETRACK_CHROMIUM) the browser tests say so
//! and pass, unless VK_POSETRACK_REQUIRE_BROWSER=1 (which `.ci/run` sets): then they fail.
//! The screenshot is kept as `viewer.png` in the test's temporary folder of the build, and copied
//! to VK_POSETRACK_SCREENSHOT where that is set (README's picture is made so).

mod common;
use common::*;
use std::path::{Path, PathBuf};
use std::process::Command;
use vk_posetrack::camera::Camera;

const FLAGS: [&str; 8] = ["--backend", "cpu", "--particles", "4", "--passes", "1", "--first-passes", "1"];
const WINDOW: (u32, u32) = (1280, 800);

fn chromium() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("VK_POSETRACK_CHROMIUM") {
        return Some(PathBuf::from(p));
    }
    let found = std::env::var_os("PATH").and_then(|paths| std::env::split_paths(&paths).map(|d| d.join("chromium")).find(|p| p.is_file()));
    if found.is_none() {
        let required = std::env::var("VK_POSETRACK_REQUIRE_BROWSER").is_ok_and(|v| v == "1");
        assert!(!required, "VK_POSETRACK_REQUIRE_BROWSER=1 but no chromium on the PATH (bash .ci/setup installs it)");
        eprintln!("skipped: no chromium on the PATH (bash .ci/setup installs it)");
    }
    found
}

/// Headless Chromium on `url` with a fresh profile and none of its own network traffic (its
/// background services off: this machine's network is closed), and `extra` flags; stdout and
/// the console messages it logged.
fn browse(chrome: &Path, url: &str, extra: &[&str]) -> (String, Vec<String>) {
    let profile = tempfile::tempdir().unwrap();
    let o = Command::new(chrome)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--hide-scrollbars",
            "--enable-logging=stderr",
            "--v=0",
        ])
        .arg(format!("--user-data-dir={}", profile.path().display()))
        .arg(format!("--window-size={},{}", WINDOW.0, WINDOW.1))
        .args(extra)
        .arg(url)
        .output()
        .expect("chromium runs");
    assert!(o.status.success(), "chromium failed: {}", String::from_utf8_lossy(&o.stderr));
    let console = String::from_utf8_lossy(&o.stderr).lines().filter(|l| l.contains(":CONSOLE")).map(str::to_string).collect();
    (String::from_utf8_lossy(&o.stdout).into_owned(), console)
}

/// The page's report (`#report`'s text in the dumped page).
fn report(dom: &str) -> serde_json::Value {
    let start = dom.find("<pre id=\"report\">").expect("the page has its report") + "<pre id=\"report\">".len();
    let end = start + dom[start..].find("</pre>").unwrap();
    let text = dom[start..end].replace("&lt;", "<").replace("&gt;", ">").replace("&quot;", "\"").replace("&amp;", "&");
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("the report is not JSON ({e}): {text}"))
}

fn xy(v: &serde_json::Value) -> Option<(f64, f64)> {
    Some((v.get(0)?.as_f64()?, v.get(1)?.as_f64()?))
}

/// Whether the screenshot has a pixel of the joints' yellow (#ffe600) within 1 pixel of `at`.
fn joint_drawn(shot: &image::RgbImage, at: (f64, f64)) -> bool {
    let (cx, cy) = (at.0.floor() as i64, at.1.floor() as i64);
    (-1..=1).flat_map(|dy| (-1..=1).map(move |dx| (cx + dx, cy + dy))).any(|(x, y)| {
        x >= 0 && y >= 0 && (x as u32) < shot.width() && (y as u32) < shot.height() && {
            let p = shot.get_pixel(x as u32, y as u32).0;
            p[0] > 220 && p[1] > 200 && p[2] < 90
        }
    })
}

#[test]
fn the_viewer_draws_the_run_where_its_cameras_see_it_offline_and_without_errors() {
    let Some(chrome) = chromium() else { return };
    let d = tempfile::tempdir().unwrap();
    let cap = image_capture_with(d.path(), "cap", "0..6", &[]);
    let run_dir = d.path().join("run");
    // `track --view` writes the page with the output set; `view` writes one for a finished run.
    let o = run(&[&["track", cap.to_str().unwrap(), "--out", run_dir.to_str().unwrap(), "--view"][..], &FLAGS].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    let page = run_dir.join("view.html");
    assert!(page.is_file());
    let again = d.path().join("again.html");
    let o = run(&["view", run_dir.to_str().unwrap(), "--capture", cap.to_str().unwrap(), "--out", again.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("pictures: 6 frames (every 1)"), "{}", stderr(&o));
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(!html.contains("http://") && !html.contains("https://"), "the page names no address");

    let (frame, camera) = (3usize, "cam_02");
    let url = format!("file://{}#frame={frame}&camera={camera}&size={}x{}&report", page.display(), WINDOW.0, WINDOW.1);
    // Virtual time lets the page settle (its layout, its pictures decoded) before it is read.
    let (dom, console) = browse(&chrome, &url, &["--dump-dom", "--virtual-time-budget=3000"]);
    assert!(console.is_empty(), "the page logged: {console:?}");
    let r = report(&dom);
    assert_eq!(r["errors"], serde_json::json!([]), "{r}");
    assert_eq!(r["violations"], serde_json::json!([]), "a request was refused: {r}");
    assert_eq!(r["resources"], serde_json::json!([]), "a request left the page: {r}");
    assert_eq!(r["frame"], frame);
    assert_eq!(r["picture_drawn"], true, "{r}");

    // The page's projection of the run's joints is the tracker's.
    let poses: serde_json::Value = serde_json::from_slice(&std::fs::read(run_dir.join("poses.json")).unwrap()).unwrap();
    let joints: Vec<glam::Vec3> = poses["frames"][frame]["joints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|j| glam::Vec3::new(j[0].as_f64().unwrap() as f32, j[1].as_f64().unwrap() as f32, j[2].as_f64().unwrap() as f32))
        .collect();
    let cams: Vec<Camera> = vk_posetrack::camera::calibration::load(&cap.join("calibration.toml")).unwrap();
    let v = cams.iter().position(|c| c.name == camera).unwrap();
    assert_eq!(r["camera"], v);
    let pr = cams[v].projector();
    let uv = r["camera_uv"].as_array().unwrap();
    assert_eq!(uv.len(), joints.len());
    for (j, (p, q)) in joints.iter().zip(uv).enumerate() {
        let want = pr.project(*p).expect("the synthetic cameras see every joint");
        let got = xy(q).expect("projected");
        assert!((got.0 - want.x as f64).abs() < 0.01 && (got.1 - want.y as f64).abs() < 0.01, "joint {j}: page {got:?}, tracker {want}");
    }

    // The page's surface is the tracker's subdivision of the frame's pose (its cage kept to 0.1 mm).
    let dims: vk_posetrack::body::BodyDims = serde_json::from_value(poses["body"].clone()).unwrap();
    let model = vk_posetrack::body::BodyModel::new(dims, poses["levels"].as_u64().unwrap() as u32);
    let pose: vk_posetrack::body::Pose = serde_json::from_value(poses["frames"][frame]["pose"].clone()).unwrap();
    let (mut cage, mut refined) = (Vec::new(), Vec::new());
    vk_posetrack::cpu::subdivide::subdivide(&model, &pose, glam::Mat3::IDENTITY, &mut cage, &mut refined);
    let surface = r["surface"].as_array().expect("the page has the surface");
    assert_eq!(surface.len(), refined.len());
    for (i, (got, want)) in surface.iter().zip(&refined).enumerate() {
        for k in 0..3 {
            let d = (got[k].as_f64().unwrap() - want[k] as f64).abs();
            assert!(d < 1.5e-4, "surface vertex {i}: page {got}, tracker {want} ({d} m apart)");
        }
    }
    assert!(r["surface_faces_drawn"].as_u64().unwrap() * 3 > model.faces.len() as u64, "about half the faces face the eye: {r}");

    // And the screenshot has the joints where the page says, in the camera panel and in the world.
    let shot_path = d.path().join("viewer.png");
    let url = format!("file://{}#frame={frame}&camera={camera}&size={}x{}", page.display(), WINDOW.0, WINDOW.1);
    let (_, console) = browse(&chrome, &url, &[&format!("--screenshot={}", shot_path.display()), "--virtual-time-budget=3000"]);
    assert!(console.is_empty(), "the page logged: {console:?}");
    let shot = image::open(&shot_path).unwrap().to_rgb8();
    assert_eq!((shot.width(), shot.height()), WINDOW);
    for key in ["camera_page", "world_page"] {
        let at: Vec<(f64, f64)> = r[key].as_array().unwrap().iter().filter_map(xy).collect();
        assert_eq!(at.len(), joints.len(), "{key}: every joint is drawn");
        let drawn = at.iter().filter(|&&p| joint_drawn(&shot, p)).count();
        // Bones and other joints may cover a joint's dot; most are in sight.
        assert!(drawn * 10 >= at.len() * 8, "{key}: {drawn} of {} joints in the screenshot", at.len());
    }
    // The picture (the synthetic studio, not black) and the model's outline (cyan) are in the panel.
    let p = &r["camera_panel"];
    let (x0, y0, w, h) = (
        p["left"].as_f64().unwrap() as u32,
        p["top"].as_f64().unwrap() as u32,
        p["width"].as_f64().unwrap() as u32,
        p["height"].as_f64().unwrap() as u32,
    );
    let panel: Vec<[u8; 3]> = (y0..y0 + h).flat_map(|y| (x0..x0 + w).map(move |x| (x, y))).map(|(x, y)| shot.get_pixel(x, y).0).collect();
    let lit = panel.iter().filter(|c| c.iter().map(|&x| x as u32).sum::<u32>() > 60).count();
    let cyan = panel.iter().filter(|c| c[0] < 60 && c[1] > 200 && c[2] > 220).count();
    assert!(lit * 2 > panel.len(), "the camera's picture is drawn ({lit} of {} pixels lit)", panel.len());
    assert!(cyan > 20, "the model's outline is drawn ({cyan} pixels)");
    if let Some(dest) = std::env::var_os("VK_POSETRACK_SCREENSHOT") {
        std::fs::copy(&shot_path, dest).unwrap();
    }
    std::fs::copy(&shot_path, Path::new(env!("CARGO_TARGET_TMPDIR")).join("viewer.png")).unwrap();
}

#[test]
fn view_refuses_what_it_must_not_write_over_and_numbers_out_of_range() {
    let d = tempfile::tempdir().unwrap();
    let cap = small_capture(d.path(), "cap");
    let run_dir = d.path().join("run");
    let o = run(&[&["track", cap.to_str().unwrap(), "--out", run_dir.to_str().unwrap()][..], &FLAGS].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    let view =
        |out: &Path, extra: &[&str]| run(&[&["view", run_dir.to_str().unwrap(), "--out", out.to_str().unwrap()][..], extra].concat());
    // The capture poses.json names is said, not read (a poses.json from elsewhere could name any
    // folder here); the page is written, then kept unless --force.
    let out = d.path().join("v.html");
    let o = view(&out, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains(&format!("poses.json names `{}`", cap.display())), "{}", stderr(&o));
    let page = std::fs::read_to_string(&out).unwrap();
    assert!(!page.contains("data:image/"), "no picture of the named capture went into the page");
    let o = view(&out, &[]);
    assert_clean_failure(&o, &["v.html", "already exists"]);
    assert!(view(&out, &["--force"]).status.success());
    // A folder, a link or a FIFO at --out is the user's, --force or not.
    let folder = d.path().join("folder.html");
    std::fs::create_dir(&folder).unwrap();
    assert_clean_failure(&view(&folder, &["--force"]), &["folder.html", "not a regular file"]);
    #[cfg(unix)]
    {
        let link = d.path().join("link.html");
        std::os::unix::fs::symlink(&out, &link).unwrap();
        assert_clean_failure(&view(&link, &["--force"]), &["link.html", "not a regular file"]);
        let fifo = d.path().join("fifo.html");
        assert!(Command::new("mkfifo").arg(&fifo).status().unwrap().success());
        assert_clean_failure(&view(&fifo, &["--force"]), &["fifo.html", "not a regular file"]);
    }
    let fresh = d.path().join("w.html");
    for (flag, value) in [("--picture-quality", "0"), ("--picture-size", "1"), ("--picture-every", "0"), ("--picture-budget", "nan")] {
        assert_clean_failure(&view(&fresh, &[flag, value]), &[&flag[2..]]);
        assert!(!fresh.exists(), "{flag} {value}: nothing written");
    }
    // A capture that is not the run's: the run's second frame is not there.
    let other = small_capture_with(d.path(), "other", "0..1", &[]);
    assert_clean_failure(&view(&fresh, &["--capture", other.to_str().unwrap()]), &["other", "has no frame"]);
    assert!(!fresh.exists());
}

#[test]
fn batch_view_writes_a_page_per_take_and_an_index_of_them() {
    let d = tempfile::tempdir().unwrap();
    small_capture(d.path(), "cap_a");
    small_capture_with(d.path(), "cap_b", "4..6", &[]);
    let m = d.path().join("takes.toml");
    std::fs::write(&m, "[[take]]\nname = \"a\"\ncapture = \"cap_a\"\n\n[[take]]\nname = \"b b\"\ncapture = \"cap_b\"\n").unwrap();
    let out = d.path().join("runs");
    let o = run(&[&["batch", m.to_str().unwrap(), "--out", out.to_str().unwrap(), "--view"][..], &FLAGS].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    let index = std::fs::read_to_string(out.join("index.html")).unwrap();
    for (take, href) in [("a", "a/view.html"), ("b b", "b%20b/view.html")] {
        assert!(out.join(take).join("view.html").is_file(), "{take}'s page");
        assert!(index.contains(&format!("href=\"{href}\"")) && index.contains(&format!(">{take}</a>")), "{take} in the index: {index}");
    }
    let summary: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("batch.json")).unwrap()).unwrap();
    for t in summary["takes"].as_array().unwrap() {
        let verdict = t["verdict"].as_str().unwrap();
        assert!(index.contains(&format!("class=\"verdict\">{verdict}</td>")), "{verdict} in the index");
    }
    // A take finished without its page gets one when the batch runs again with --view.
    std::fs::remove_file(out.join("a").join("view.html")).unwrap();
    let o = run(&[&["batch", m.to_str().unwrap(), "--out", out.to_str().unwrap(), "--view"][..], &FLAGS].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(out.join("a").join("view.html").is_file());
    assert!(String::from_utf8_lossy(&o.stdout).contains("skipped"));
}

#[test]
fn names_from_the_run_are_shown_as_text_and_a_page_without_a_capture_still_plays() {
    let Some(chrome) = chromium() else { return };
    let d = tempfile::tempdir().unwrap();
    let cap = small_capture(d.path(), "cap");
    let run_dir = d.path().join("run");
    let o = run(&[&["track", cap.to_str().unwrap(), "--out", run_dir.to_str().unwrap()][..], &FLAGS].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    // A poses.json whose frame and capture are named like markup, its capture nowhere.
    let mut r: serde_json::Value = serde_json::from_slice(&std::fs::read(run_dir.join("poses.json")).unwrap()).unwrap();
    let hostile = "<img src=x onerror=\"document.title='owned'\"></script>";
    r["frames"][0]["frame"] = hostile.into();
    r["capture"] = format!("{hostile}/nowhere").into();
    let other = d.path().join("hostile");
    std::fs::create_dir(&other).unwrap();
    std::fs::write(other.join("poses.json"), serde_json::to_vec(&r).unwrap()).unwrap();
    let page = d.path().join("hostile.html");
    let o = run(&["view", other.to_str().unwrap(), "--out", page.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("no capture"), "{}", stderr(&o));
    let (dom, console) =
        browse(&chrome, &format!("file://{}#frame=0&report", page.display()), &["--dump-dom", "--virtual-time-budget=2000"]);
    assert!(console.is_empty(), "the page logged: {console:?}");
    let rep = report(&dom);
    assert_eq!(rep["errors"], serde_json::json!([]), "{rep}");
    assert!(dom.contains("&lt;img src=x"), "the name is text in the page");
    assert!(dom.contains("no cameras: no capture given"), "the page says why it has no camera");
    assert!(!dom.contains("<img src=\"x\"") && !dom.contains("<img src=x"), "no element was made of it");
    assert!(!dom.contains("<title>owned</title>"), "no script of the name ran");
    assert_eq!(rep["world_page"].as_array().unwrap().iter().filter_map(xy).count(), 21, "the skeleton is drawn without cameras");
}
