//! Many takes: a manifest of takes tracked into one folder each, by several workers (one per GPU,
//! or several on the CPU backend) and in shards for a scheduler. Each take is one
//! [`take::track_take`] call, so its outputs are a `track` run's; a take whose outputs are complete
//! is skipped and an interrupted one resumes from its checkpoint, so a batch run again after a
//! failure finishes the work without redoing any.
//!
//! The manifest is TOML, one `[[take]]` table per take:
//!
//! ```toml
//! [[take]]
//! name = "walk01"              # DIR/walk01/; a plain file name, unique in the manifest
//! capture = "takes/walk01"     # relative to the manifest, or absolute
//! frames = "0..100"            # and any of: cameras, units, body, fps, offsets, particles, seed,
//!                              # keypoints (a folder, relative to the manifest), refine-cameras,
//!                              # measure-body, fit-shape
//! ```

use crate::error::{Error, Result};
use crate::select::BackendSpec;
use crate::select::Choice;
use crate::take::{self, Events, TakeOptions};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The most takes one manifest may list.
pub const MAX_TAKES: usize = 100_000;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ManifestFile {
    take: Vec<TakeEntry>,
}

/// One `[[take]]` table: its name, its capture and `track`'s options by their long names.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TakeEntry {
    name: String,
    capture: PathBuf,
    cameras: Option<Vec<String>>,
    units: Option<String>,
    frames: Option<String>,
    body: Option<PathBuf>,
    fps: Option<f64>,
    offsets: Option<String>,
    particles: Option<usize>,
    seed: Option<u32>,
    keypoints: Option<PathBuf>,
    #[serde(rename = "refine-cameras")]
    refine_cameras: Option<bool>,
    #[serde(rename = "lab-frame")]
    lab_frame: Option<String>,
    #[serde(rename = "measure-body")]
    measure_body: Option<bool>,
    #[serde(rename = "fit-shape")]
    fit_shape: Option<bool>,
}

/// A take as the batch runs it.
#[derive(Debug, Clone)]
pub struct Take {
    pub name: String,
    pub capture: PathBuf,
    pub opts: TakeOptions,
}

/// Reads a manifest: every take's options are `base` (the command line's) with the take's own
/// on top. Everything is checked before any work: unknown keys, names, duplicates, a capture
/// that is not a folder, option values.
pub fn load_manifest(path: &Path, base: &TakeOptions) -> Result<Vec<Take>> {
    let text = crate::error::read_text(path)?;
    let file: ManifestFile = toml::from_str(&text).map_err(|e| Error::invalid(path, crate::error::toml_error(&text, &e)))?;
    let here = path.parent().unwrap_or(Path::new("."));
    if file.take.is_empty() || file.take.len() > MAX_TAKES {
        return Err(Error::invalid(path, format!("{} takes: a manifest lists 1 to {MAX_TAKES}", file.take.len())));
    }
    let mut seen = std::collections::HashSet::new();
    let mut takes = Vec::with_capacity(file.take.len());
    for e in file.take {
        let bad = |what: String| Error::invalid(path, format!("take `{}`: {what}", e.name.escape_default()));
        crate::camera::check_name(&e.name).map_err(|m| bad(m.replacen("camera name", "name", 1)))?;
        if !seen.insert(e.name.clone()) {
            return Err(bad("listed twice".into()));
        }
        // The take's folder would stand where the batch writes its summary or its index page.
        if e.name == "batch.json" || (e.name.starts_with("batch-shard-") && e.name.ends_with(".json")) {
            return Err(bad("is the name of the batch's summary file; choose another".into()));
        }
        if e.name == "index.html" || (e.name.starts_with("index-shard-") && e.name.ends_with(".html")) {
            return Err(bad("is the name of the batch's index page; choose another".into()));
        }
        let capture = here.join(&e.capture);
        if !capture.is_dir() {
            return Err(bad(format!("capture {}: not a folder", capture.display())));
        }
        let opts = take_options(&e, here, base).map_err(bad)?;
        takes.push(Take { name: e.name, capture, opts });
    }
    Ok(takes)
}

/// A take's options: `base` with the manifest entry's own on top, each checked; the message
/// names the key.
fn take_options(e: &TakeEntry, here: &Path, base: &TakeOptions) -> std::result::Result<TakeOptions, String> {
    let mut opts = base.clone();
    if let Some(c) = &e.cameras {
        opts.load.cameras = Some(c.clone());
    }
    if let Some(u) = &e.units {
        opts.load.units = u.parse()?;
    }
    if let Some(f) = &e.frames {
        opts.load.frames = Some(crate::capture::parse_range(f).map_err(|m| format!("frames {m}"))?);
    }
    if let Some(b) = &e.body {
        opts.body = Some(here.join(b));
    }
    if let Some(f) = e.fps {
        crate::limits::fps(f).map_err(|e| format!("fps {e}"))?;
        opts.fps = Some(f);
    }
    if let Some(o) = &e.offsets {
        opts.offsets = o.parse().map_err(|m| format!("offsets {m}"))?;
    }
    if let Some(k) = &e.keypoints {
        let dir = here.join(k);
        if !dir.is_dir() {
            return Err(format!("keypoints {}: not a folder", dir.display()));
        }
        opts.keypoints = Some(dir);
    }
    if let Some(r) = e.refine_cameras {
        opts.refine_cameras = r;
    }
    if let Some(a) = &e.lab_frame {
        opts.lab_frame = a.parse().map_err(|m| format!("lab-frame: {m}"))?;
    }
    if let Some(m) = e.measure_body {
        opts.measure_body = m;
    }
    if let Some(f) = e.fit_shape {
        opts.fit_shape = f;
    }
    if opts.refine_cameras && opts.keypoints.is_none() {
        return Err("refine-cameras needs keypoints (a folder of the take's 2-D keypoints)".into());
    }
    if let Some(p) = e.particles {
        opts.cfg.particles = p;
    }
    if let Some(s) = e.seed {
        opts.cfg.seed = s;
    }
    opts.cfg.validate()?;
    Ok(opts)
}

/// One shard of a batch split for a scheduler: every `count`-th take from `index`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        let bad = || format!("`{s}`: write I/N, 0 <= I < N (for example 0/4)");
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let (index, count) = (i.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?);
        Shard::new(index, count).ok_or_else(bad)
    }
}

impl Shard {
    pub fn new(index: usize, count: usize) -> Option<Shard> {
        ((1..=MAX_TAKES).contains(&count) && index < count).then_some(Shard { index, count })
    }

    /// The shard a scheduler's environment gives: Slurm's job array task `SLURM_ARRAY_TASK_ID` of
    /// `shards` (default: the array's `SLURM_ARRAY_TASK_COUNT`, if it runs ids 0 to count - 1), or
    /// task `JOB_COMPLETION_INDEX` of a Kubernetes indexed job of `shards` (which Kubernetes does
    /// not tell). A task submitted again alone (`--array=1`) needs `shards`: its array is then
    /// one task long.
    pub fn from_env(var: impl Fn(&str) -> Option<String>, shards: Option<usize>) -> Result<Option<Shard>> {
        let num = |name: &str| -> Result<Option<usize>> {
            match var(name) {
                None => Ok(None),
                Some(v) => v.trim().parse().map(Some).map_err(|_| Error::Usage(format!("{name}={v}: not a whole number"))),
            }
        };
        let task = |index: usize, count: usize, what: &str| {
            Shard::new(index, count)
                .map(Some)
                .ok_or_else(|| Error::Usage(format!("{what} {index} of {count} shards: need 0 <= index < shards")))
        };
        if let Some(id) = num("SLURM_ARRAY_TASK_ID")? {
            if let Some(n) = shards {
                return task(id, n, "Slurm array task");
            }
            let (count, min, max) = (num("SLURM_ARRAY_TASK_COUNT")?, num("SLURM_ARRAY_TASK_MIN")?, num("SLURM_ARRAY_TASK_MAX")?);
            return match (count, min, max) {
                (Some(c), Some(0) | None, m) if m.map_or(true, |m| m + 1 == c) => task(id, c, "Slurm array task"),
                _ => Err(Error::Usage(
                    "this Slurm array does not run ids 0 to count - 1 (a task submitted again?): give `shards` N, the whole array's size"
                        .into(),
                )),
            };
        }
        match (num("JOB_COMPLETION_INDEX")?, shards) {
            (Some(i), Some(n)) => task(i, n, "JOB_COMPLETION_INDEX"),
            (Some(_), None) => Err(Error::Usage("JOB_COMPLETION_INDEX is set: give `shards` N (the job's completions)".into())),
            _ => Ok(None),
        }
    }

    fn has(&self, take: usize) -> bool {
        take % self.count == self.index
    }
}

/// How one take of the batch ended.
#[derive(Debug, Clone, Serialize)]
pub struct Outcome {
    pub take: String,
    /// `tracked`, `resumed`, `skipped` (its outputs were complete) or `failed`.
    pub status: &'static str,
    pub frames: usize,
    pub seconds_per_frame: f64,
    pub mean_fitness: f64,
    /// Seconds loading the capture, tracking, writing the outputs.
    pub load_s: f64,
    pub track_s: f64,
    pub write_s: f64,
    /// The take's verdict and model IoU (the mean over the cameras), where it was checked; for a
    /// skipped take, what its poses.json says.
    pub verdict: Option<crate::record::Verdict>,
    pub iou: Option<f64>,
    pub error: Option<String>,
}

impl Outcome {
    fn empty(take: &str, status: &'static str) -> Outcome {
        Outcome {
            take: take.into(),
            status,
            frames: 0,
            seconds_per_frame: 0.0,
            mean_fitness: 0.0,
            load_s: 0.0,
            track_s: 0.0,
            write_s: 0.0,
            verdict: None,
            iou: None,
            error: None,
        }
    }

    /// With the verdict and IoU of `r`.
    fn judged(self, r: &crate::record::TrackResult) -> Outcome {
        Outcome { verdict: r.verdict, iou: r.model_iou(), ..self }
    }
}

/// Where a batch's lines for the user go: each with the name of the take it is about.
pub type Lines<'a> = &'a (dyn Fn(&str, &str) + Sync);

/// A take's messages, to the batch's [`Lines`] with its name.
struct Prefixed<'a> {
    take: &'a str,
    lines: Lines<'a>,
}

impl Events for Prefixed<'_> {
    fn message(&mut self, line: &str) {
        (self.lines)(self.take, line);
    }
}

/// Runs one take into `dir/<name>/`: skipped when complete, resumed when interrupted, else
/// tracked afresh (over whatever an earlier failure left).
pub fn run_take(take: &Take, dir: &Path, backend: &BackendSpec, lines: Lines) -> Outcome {
    let out = dir.join(&take.name);
    if take::is_complete(&out) {
        let skipped = Outcome::empty(&take.name, "skipped");
        let skipped = match crate::record::TrackResult::load(&out.join("poses.json")) {
            Ok(r) => Outcome { frames: r.frames.len(), ..skipped }.judged(&r),
            Err(_) => skipped,
        };
        return view_of_skipped(take, &out, skipped);
    }
    let resume = crate::checkpoint::Checkpoint::exists(&out);
    let opts = TakeOptions { resume, force: !resume, backend: backend.clone(), ..take.opts.clone() };
    match take::track_take(&take.capture, &out, &opts, &mut Prefixed { take: &take.name, lines }) {
        Ok(r) => {
            let n = r.result.frames.len();
            Outcome {
                take: take.name.clone(),
                status: if resume { "resumed" } else { "tracked" },
                frames: n,
                seconds_per_frame: (r.load_s + r.track_s + r.write_s) / n.max(1) as f64,
                mean_fitness: r.result.frames.iter().map(|f| f.fitness).sum::<f64>() / n.max(1) as f64,
                load_s: r.load_s,
                track_s: r.track_s,
                write_s: r.write_s,
                ..Outcome::empty(&take.name, "tracked")
            }
            .judged(&r.result)
        }
        Err(e) => Outcome { error: Some(e.to_string()), ..Outcome::empty(&take.name, "failed") },
    }
}

/// A take finished by an earlier batch, without its viewer where this one asks for it: the
/// viewer written now from its folder and its capture.
fn view_of_skipped(take: &Take, out: &Path, skipped: Outcome) -> Outcome {
    let Some(v) = &take.opts.view else { return skipped };
    let page = out.join(take::view::VIEW_PAGE);
    if page.exists() {
        return skipped;
    }
    match take::view::view_run(out, Some(&take.capture), &take.opts.load, &page, v, false) {
        Ok(_) => skipped,
        Err(e) => Outcome { error: Some(format!("its viewer: {e}")), ..skipped },
    }
}

/// The workers of a batch: one backend each (`devices`: one per Vulkan device index; else
/// `workers` copies of `base`).
pub fn worker_backends(base: &BackendSpec, devices: Option<&[usize]>, workers: usize) -> Result<Vec<BackendSpec>> {
    match devices {
        Some(d) => {
            if base.choice == Choice::Cpu {
                return Err(Error::Usage("`devices` picks Vulkan devices; the CPU backend takes `workers`".into()));
            }
            if d.is_empty() {
                return Err(Error::Usage("`devices`: no usable Vulkan device".into()));
            }
            Ok(d.iter()
                .map(|i| {
                    let mut s = base.clone();
                    s.choice = Choice::Vulkan;
                    s.context.device = Some(i.to_string());
                    s
                })
                .collect())
        }
        None if (1..=256).contains(&workers) => Ok(vec![base.clone(); workers]),
        None => Err(Error::Usage(format!("`workers` {workers}: need 1 to 256"))),
    }
}

/// Runs the takes of `shard` (all without one) into `dir`, each worker taking the next take from
/// a queue; `lines` gets the takes' messages, `done` is told of each take as it ends. Returns the outcomes in manifest order. The
/// outputs do not depend on the number of workers: a take's poses depend only on its own
/// capture, settings and seed.
pub fn run_batch(
    takes: &[Take],
    dir: &Path,
    workers: &[BackendSpec],
    shard: Option<Shard>,
    lines: Lines,
    done: &(dyn Fn(&Outcome) + Sync),
) -> Result<Vec<Outcome>> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let queue: Mutex<std::collections::VecDeque<usize>> =
        Mutex::new((0..takes.len()).filter(|&i| shard.map_or(true, |s| s.has(i))).collect());
    let results: Mutex<Vec<(usize, Outcome)>> = Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for spec in workers {
            s.spawn(|| loop {
                let next = queue.lock().expect("no worker panics holding the queue").pop_front();
                let Some(i) = next else { break };
                let o = run_take(&takes[i], dir, spec, lines);
                done(&o);
                results.lock().expect("no worker panics holding the results").push((i, o));
            });
        }
    });
    let mut r = results.into_inner().expect("the workers are done");
    r.sort_by_key(|(i, _)| *i);
    Ok(r.into_iter().map(|(_, o)| o).collect())
}

/// The summary's file in the batch folder: `batch.json`, or one per shard (two shards never write
/// the same file).
pub fn summary_path(dir: &Path, shard: Option<Shard>) -> PathBuf {
    match shard {
        Some(s) => dir.join(format!("batch-shard-{}-of-{}.json", s.index, s.count)),
        None => dir.join("batch.json"),
    }
}

/// Writes the batch's summary (the commit, the shard, every take's outcome) as JSON into
/// [`summary_path`], and returns that path.
pub fn write_summary(dir: &Path, shard: Option<Shard>, outcomes: &[Outcome]) -> Result<PathBuf> {
    let summary = serde_json::json!({ "commit": crate::COMMIT, "shard": shard, "takes": outcomes });
    let path = summary_path(dir, shard);
    let bytes = serde_json::to_vec_pretty(&summary).map_err(|e| Error::Usage(format!("{}: {e}", path.display())))?;
    crate::error::write_atomic(&path, &bytes)?;
    Ok(path)
}

/// The index page's file in the batch folder: `index.html`, or one per shard.
pub fn index_path(dir: &Path, shard: Option<Shard>) -> PathBuf {
    match shard {
        Some(s) => dir.join(format!("index-shard-{}-of-{}.html", s.index, s.count)),
        None => dir.join("index.html"),
    }
}

/// Writes the batch's index page ([`index_path`]): every take with its verdict and figures,
/// linking its viewer where it has one; returns its path.
pub fn write_index(dir: &Path, shard: Option<Shard>, outcomes: &[Outcome]) -> Result<PathBuf> {
    let rows: Vec<crate::view::IndexRow> = outcomes
        .iter()
        .map(|o| crate::view::IndexRow {
            take: o.take.clone(),
            view: dir.join(&o.take).join(take::view::VIEW_PAGE).is_file().then(|| format!("{}/{}", o.take, take::view::VIEW_PAGE)),
            status: o.status.to_string(),
            frames: o.frames,
            verdict: o.verdict.map(|v| v.name().to_string()),
            iou: o.iou,
            seconds_per_frame: o.seconds_per_frame,
            error: o.error.clone(),
        })
        .collect();
    let path = index_path(dir, shard);
    let title =
        format!("vk-posetrack batch: {}", dir.file_name().map_or_else(|| dir.display().to_string(), |n| n.to_string_lossy().into_owned()));
    crate::error::write_atomic(&path, &crate::view::index_page(&title, &rows))?;
    Ok(path)
}

/// The summary as a Markdown table.
pub fn table(outcomes: &[Outcome]) -> String {
    let mut s = String::from(
        "| take | status | frames | s/frame | mean fitness | verdict | model IoU | load s | track s | write s |\n|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for o in outcomes {
        let verdict = o.verdict.map_or("-", |v| v.name());
        let iou = o.iou.map_or("-".to_string(), |x| format!("{x:.2}"));
        s += &format!(
            "| {} | {} | {} | {:.3} | {:.4} | {verdict} | {iou} | {:.1} | {:.1} | {:.1} |\n",
            o.take, o.status, o.frames, o.seconds_per_frame, o.mean_fitness, o.load_s, o.track_s, o.write_s
        );
        if let Some(e) = &o.error {
            s += &format!("|   {} | error: {} | | | | | | | | |\n", o.take, e.replace('|', "/"));
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env<'a>(vars: &'a [(&'a str, &'a str)]) -> impl Fn(&str) -> Option<String> + 'a {
        move |k| vars.iter().find(|(n, _)| *n == k).map(|(_, v)| v.to_string())
    }

    #[test]
    fn shards_from_the_flag_and_from_schedulers() {
        assert_eq!("1/3".parse::<Shard>(), Ok(Shard { index: 1, count: 3 }));
        for bad in ["3/3", "1", "a/2", "0/0"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
        let slurm =
            [("SLURM_ARRAY_TASK_ID", "1"), ("SLURM_ARRAY_TASK_MIN", "0"), ("SLURM_ARRAY_TASK_MAX", "2"), ("SLURM_ARRAY_TASK_COUNT", "3")];
        assert_eq!(Shard::from_env(env(&slurm), None).unwrap(), Some(Shard { index: 1, count: 3 }));
        // Task 1 submitted again on its own: its array says 1 of 1, so --shards is needed.
        let again =
            [("SLURM_ARRAY_TASK_ID", "1"), ("SLURM_ARRAY_TASK_MIN", "1"), ("SLURM_ARRAY_TASK_MAX", "1"), ("SLURM_ARRAY_TASK_COUNT", "1")];
        assert!(Shard::from_env(env(&again), None).err().unwrap().to_string().contains("`shards`"));
        assert_eq!(Shard::from_env(env(&again), Some(3)).unwrap(), Some(Shard { index: 1, count: 3 }));
        let k8s = [("JOB_COMPLETION_INDEX", "2")];
        assert_eq!(Shard::from_env(env(&k8s), Some(4)).unwrap(), Some(Shard { index: 2, count: 4 }));
        assert!(Shard::from_env(env(&k8s), None).is_err());
        assert_eq!(Shard::from_env(env(&[]), None).unwrap(), None);
        // Every take is in exactly one shard.
        let shards: Vec<Shard> = (0..3).map(|i| Shard::new(i, 3).unwrap()).collect();
        for t in 0..10 {
            assert_eq!(shards.iter().filter(|s| s.has(t)).count(), 1);
        }
    }

    #[test]
    fn a_bad_manifest_is_refused_before_any_work() {
        let d = tempfile::tempdir().unwrap();
        std::fs::create_dir(d.path().join("cap")).unwrap();
        let m = d.path().join("takes.toml");
        let check = |text: &str, needle: &str| {
            std::fs::write(&m, text).unwrap();
            let e = load_manifest(&m, &TakeOptions::default()).err().map(|e| e.to_string()).unwrap_or_default();
            assert!(e.contains("takes.toml") && e.contains(needle), "`{needle}` not in: {e}");
        };
        check("[[take]]\nname = \"a\"\ncapture = \"cap\"\nparticle = 3\n", "unknown field `particle`");
        check("[[take]]\nname = \"a\"\ncapture = \"nope\"\n", "not a folder");
        check("[[take]]\nname = \"a\"\ncapture = \"cap\"\n[[take]]\nname = \"a\"\ncapture = \"cap\"\n", "listed twice");
        check("[[take]]\nname = \"../x\"\ncapture = \"cap\"\n", "plain file name");
        check("[[take]]\nname = \"batch.json\"\ncapture = \"cap\"\n", "the batch's summary file");
        check("[[take]]\nname = \"index.html\"\ncapture = \"cap\"\n", "the batch's index page");
        check("[[take]]\nname = \"a\"\ncapture = \"cap\"\nparticles = 1\n", "particles");
        check("[[take]]\nname = \"a\"\ncapture = \"cap\"\nframes = \"5..2\"\n", "frames");
        check("take = []\n", "0 takes");
        check("[[take]]\nname = \"a\"\ncapture = \"cap\"\nkeypoints = \"kp\"\n", "keypoints");
        check("[[take]]\nname = \"a\"\ncapture = \"cap\"\nrefine-cameras = true\n", "refine-cameras needs keypoints");
        std::fs::write(&m, "[[take]]\nname = \"a\"\ncapture = \"cap\"\nseed = 7\nframes = \"0..3\"\n").unwrap();
        let base = TakeOptions { cfg: crate::pso::PsoConfig { particles: 20, ..Default::default() }, ..Default::default() };
        let t = load_manifest(&m, &base).unwrap();
        assert_eq!((t[0].opts.cfg.seed, t[0].opts.cfg.particles, t[0].opts.load.frames.clone()), (7, 20, Some(0..3)));
        assert_eq!(t[0].capture, d.path().join("cap"));
        std::fs::write(&m, "[[take]]\nname = \"a\"\ncapture = \"cap\"\nkeypoints = \"cap\"\n").unwrap();
        assert_eq!(load_manifest(&m, &base).unwrap()[0].opts.keypoints, Some(d.path().join("cap")));
        std::fs::write(&m, "[[take]]\nname = \"a\"\ncapture = \"cap\"\nkeypoints = \"cap\"\nrefine-cameras = true\n").unwrap();
        assert!(load_manifest(&m, &base).unwrap()[0].opts.refine_cameras);
        assert!(base.measure_body);
        std::fs::write(&m, "[[take]]\nname = \"a\"\ncapture = \"cap\"\nmeasure-body = false\n").unwrap();
        assert!(!load_manifest(&m, &base).unwrap()[0].opts.measure_body);
        assert!(base.fit_shape);
        std::fs::write(&m, "[[take]]\nname = \"a\"\ncapture = \"cap\"\nfit-shape = false\n").unwrap();
        let t = &load_manifest(&m, &base).unwrap()[0];
        assert!(!t.opts.fit_shape && t.opts.measure_body);
    }
}
