//! The first frames: the first frame found from nothing by several candidate searches (starts
//! and torso steps), and the first frames' window in which the best few of them are followed and
//! the one that fits the window best is kept.

use super::{FrameSearch, Tracker};
use crate::body::basis::Basis;
use crate::body::skeleton::{t_pose, Pose, DOFS};
use crate::camera::Camera;
use crate::capture::Capture;
use crate::geometry::{triangulate_centre, MIN_VIEWS};
use crate::pso::hierarchy::{first_frame_spread, pass_steps, LimbSteps};
use crate::pso::PsoConfig;
use crate::record::FrameResult;
use crate::silhouette::Bitmask;
use crate::Result;

/// Frames over which the first frame's hypotheses ([`PsoConfig::first_keep`]) are compared: the
/// small suite's stretch, where a subject turned round at frame 0 had fallen behind the right
/// pose by its last frame (BENCHMARKS.md, "The first frame from several searches").
pub const FIRST_WINDOW: usize = 4;

impl Tracker<'_> {
    /// The first frame's starting pose: T-pose, root at the triangulated centre of the silhouettes.
    pub fn initial_pose(&self, cams: &[Camera], views: &[Bitmask]) -> Pose {
        let mut p = t_pose(&self.skeleton.dims);
        if let Some(c) = triangulate_centre(cams, views) {
            p[0] = c.x as f32;
            p[1] = c.y as f32;
            p[2] = (c.z as f32).clamp(DOFS[2].lo, DOFS[2].hi);
        }
        p
    }

    /// The first frame's candidate searches: `cfg.first_starts` starting poses (the T-pose
    /// upright, leaning forward a quarter turn and back a quarter turn, each turned to equally
    /// spaced headings), each searched with every torso step of `cfg.first_steps`; every candidate
    /// with its own random streams. One upright start often settles upright and crouched when the
    /// subject lies or bends (BENCHMARKS.md, "Why it loses track", cause 3).
    pub fn first_candidates(&self, search: &FrameSearch) -> Vec<FrameSearch> {
        let dof = |n| crate::body::skeleton::dof_index(n).expect("a DOF of the table");
        let (beta, gamma) = (dof("torso_beta"), dof("torso_gamma"));
        let starts = self.cfg.first_starts.max(1);
        const LEANS: [f32; 3] = [0.0, -std::f32::consts::FRAC_PI_2, std::f32::consts::FRAC_PI_2];
        let leans = if starts >= 3 { 3 } else { 1 };
        let headings = starts.div_ceil(leans);
        let mut out = Vec::new();
        for k in 0..starts {
            let mut start = search.start;
            start[gamma] += LEANS[(k % leans) as usize];
            start[beta] += (k / leans) as f32 * std::f32::consts::TAU / headings as f32;
            for (j, &torso_root) in self.cfg.first_steps.forms().iter().enumerate() {
                // Apart by more than the 110 steps of ten passes, so that no two candidates share
                // a random stream; the first is the single search's.
                let stream_offset = search.stream_offset + 2000 * k + 200 * j as u32;
                out.push(FrameSearch { start, stream_offset, torso_root, ..*search });
            }
        }
        out
    }

    /// The first frame: every candidate of [`Tracker::first_candidates`] searched through the first
    /// frame's passes, the best fit kept.
    pub fn initialise(&mut self, index: u32, search: &FrameSearch) -> Result<(Pose, u32, f64)> {
        let (mut fits, iterations) = self.first_fits(index, search)?;
        let (pose, fitness) = fits.swap_remove(0);
        Ok((pose, iterations, fitness))
    }

    /// Every candidate's fit, best first (the first of equals first), and the evaluations of all.
    pub(super) fn first_fits(&mut self, index: u32, search: &FrameSearch) -> Result<(Vec<(Pose, f64)>, u32)> {
        let mut fits = Vec::new();
        let mut iterations = 0;
        for one in self.first_candidates(search) {
            let (p, it, f) = self.search_from_nothing(index, &one)?;
            iterations += it;
            fits.push((p, f));
        }
        // Stable: of equal fits the earlier candidate wins, as the single search always did.
        fits.sort_by(|a, b| b.1.total_cmp(&a.1));
        Ok((fits, iterations))
    }

    /// One first-frame search: the first pass of `search`, then the remaining passes around its
    /// result as on a later frame.
    pub(super) fn search_from_nothing(&mut self, index: u32, search: &FrameSearch) -> Result<(Pose, u32, f64)> {
        let (mut pose, mut iterations, mut fitness) = self.fit(index, &FrameSearch { passes: 1, ..*search })?;
        if search.passes > 1 {
            let basis = self.basis_at(&pose);
            let refine = FrameSearch {
                start: basis.rebase(&pose),
                basis,
                spread: std::array::from_fn(|d| DOFS[d].spread),
                x0: self.cfg.x_later,
                alt: None,
                passes: search.passes - 1,
                // Numbered after the first pass's steps, as in `track_frame`, so that no step of
                // the refinement reuses a random stream of the first pass.
                stream_offset: search.stream_offset + pass_steps(search.torso_root, search.limb_steps).len() as u32,
                torso_root: self.cfg.torso_root,
                limb_steps: self.cfg.limb_steps,
                carry: true,
            };
            let (p, it, f) = self.fit(index, &refine)?;
            iterations += it;
            (pose, fitness) = (p, f);
        }
        Ok((pose, iterations, fitness))
    }

    /// The first frame's search: from the T-pose at the silhouettes' centre, every rotation over
    /// its whole range.
    pub fn initial_search(&self, cams: &[Camera], views: &[Bitmask]) -> FrameSearch {
        FrameSearch {
            start: self.initial_pose(cams, views),
            spread: std::array::from_fn(first_frame_spread),
            x0: self.cfg.x_first,
            alt: None,
            passes: self.cfg.first_passes,
            stream_offset: 0,
            basis: Basis::IDENTITY,
            // From nothing the torso step is `first_steps`'s (`initialise` tries each of its
            // forms), not `torso_root`'s: at the first frame's spreads (half a metre, every
            // heading) the 6-DOF step alone settled the walk's first frame 13 cm off
            // (BENCHMARKS.md, "The torso step moves the root too").
            torso_root: self.cfg.first_steps.forms()[0],
            // From nothing each limb is searched as the paper's two steps: at the first frame's
            // spreads (every rotation over its whole range) one step of 6 DOFs left a walk's
            // left arm 14 cm off (`tests/end_to_end.rs`; BENCHMARKS.md, "Out of the trap").
            limb_steps: match self.cfg.limb_steps {
                LimbSteps::Whole => LimbSteps::InTurn,
                other => other,
            },
            carry: false,
        }
    }

    /// The first [`FIRST_WINDOW`] frames of a take found from nothing, with `cfg.first_keep` of
    /// the first frame's candidates' fits ([`hypotheses`]) each followed through them and the one
    /// whose fits sum highest kept: one frame's silhouettes may fit a subject turned round better than
    /// the right pose half-fitted, and the next frames tell them apart (BENCHMARKS.md, "The first
    /// frame from several searches"). Each frame's iterations and seconds are those of all the
    /// hypotheses (frame 0's seconds also the window's reading).
    pub(super) fn first_window(&mut self, capture: &Capture) -> Result<Vec<FrameResult>> {
        let t0 = std::time::Instant::now();
        let window = FIRST_WINDOW.min(capture.num_frames());
        // The window's silhouettes, read once for every hypothesis (a video's frames are decoded
        // and segmented once): a few frames, not the capture.
        let views = (0..window).map(|f| capture.views(f).map(|v| v.into_owned())).collect::<Result<Vec<_>>>()?;
        if views[0].iter().filter(|m| m.count() > 0).count() < MIN_VIEWS {
            // Too few views: the single path says so.
            return Ok(vec![self.frame_result(capture, 0, super::Views::Masks(&views[0]), &[], None, None)?]);
        }
        self.backend.load_frame(&views[0])?;
        self.backend.load_keypoints(capture.keypoints(0))?;
        let search = self.initial_search(&capture.cameras, &views[0]);
        let (fits, iterations) = self.first_fits(0, &search)?;
        let first_seconds = t0.elapsed().as_secs_f64();
        let mut work = vec![(0u32, 0f64); window];
        let mut best: Option<(Vec<FrameResult>, f64)> = None;
        for (pose, fitness) in hypotheses(fits, self.cfg.first_keep as usize) {
            let mut run: Vec<FrameResult> = Vec::with_capacity(window);
            for (f, w) in work.iter_mut().enumerate() {
                let r =
                    self.frame_result(capture, f, super::Views::Masks(&views[f]), &run, None, (f == 0).then_some((pose, 0, fitness)))?;
                (w.0, w.1) = (w.0 + r.iterations, w.1 + r.seconds);
                run.push(r);
            }
            let total: f64 = run.iter().map(|r| r.fitness).sum();
            if best.as_ref().map_or(true, |b| total > b.1) {
                best = Some((run, total));
            }
        }
        let mut run = best.expect("at least one candidate").0;
        for (r, (it, secs)) in run.iter_mut().zip(work) {
            (r.iterations, r.seconds) = (it, secs);
        }
        run[0].iterations += iterations;
        run[0].seconds += first_seconds;
        Ok(run)
    }
}

/// iterations of an uninterrupted one; a caller that writes the checkpoint again writes these.
pub fn whole_window(cfg: &PsoConfig, known: Option<&Pose>, frames: usize, mut done: Vec<FrameResult>) -> Vec<FrameResult> {
    if known.is_none() && cfg.first_keep > 1 && done.len() < FIRST_WINDOW.min(frames) {
        done.clear();
    }
    done
}

/// The `k` fits to follow from `fits` (best first): each the best of those whose trunk is turned
/// more than a quarter turn from every one kept so far, else the best left. Several candidates may
/// land turned round the same way, and the fit to follow beside them is the other way round.
pub(super) fn hypotheses(mut fits: Vec<(Pose, f64)>, k: usize) -> Vec<(Pose, f64)> {
    let turn = |a: &Pose, b: &Pose| {
        let r = crate::body::basis::trunk_rotation(a).transpose() * crate::body::basis::trunk_rotation(b);
        ((r.x_axis.x + r.y_axis.y + r.z_axis.z - 1.0) / 2.0).clamp(-1.0, 1.0).acos()
    };
    let mut kept: Vec<(Pose, f64)> = Vec::with_capacity(k);
    while kept.len() < k && !fits.is_empty() {
        let apart = fits.iter().position(|(p, _)| kept.iter().all(|(q, _)| turn(p, q) > std::f32::consts::FRAC_PI_2));
        kept.push(fits.remove(apart.unwrap_or(0)));
    }
    kept
}
