//! Tracking: the hierarchical PSO over a whole capture, frame by frame. Frame 0 starts from a T-pose
//! placed at the silhouettes' triangulated centre and searches widely (`first`); every later frame
//! starts from the previous frame's estimate.

mod first;
#[cfg(test)]
mod tests;

pub use first::{whole_window, FIRST_WINDOW};

use crate::backend::Backend;
use crate::body::basis::Basis;
use crate::body::skeleton::{Pose, DOFS};
use crate::body::Skeleton;
use crate::capture::Capture;
use crate::geometry::MIN_VIEWS;
use crate::pso::hierarchy::{first_frame_spread, pass_steps, LimbSteps};
use crate::pso::swarm::StepJob;
use crate::pso::PsoConfig;
use crate::record::{FrameResult, TrackResult};
use crate::segment::frame::MaskSummary;
use crate::silhouette::Bitmask;
use crate::Result;

/// Runs the tracker over a capture.
pub struct Tracker<'a> {
    pub backend: &'a mut dyn Backend,
    pub skeleton: Skeleton,
    pub cfg: PsoConfig,
    pub levels: u32,
}

impl Tracker<'_> {
    /// Tracks one frame through the 11 steps, `search` saying where and how widely the first pass
    /// looks; later passes refine around the estimate as on a later frame. Each step starts from
    /// the best of the one before; the backend chains them (the Vulkan one on the device, the
    /// whole frame at once). The pose comes back in absolute angles.
    pub fn track_frame(&mut self, index: u32, search: &FrameSearch) -> Result<(Pose, u32)> {
        let (first_pass, later) = (pass_steps(search.torso_root, search.limb_steps), pass_steps(self.cfg.torso_root, self.cfg.limb_steps));
        let torso = |step: &crate::pso::Step| step.dofs.contains(&crate::body::basis::TRUNK_DOFS[1]);
        // (step, in the first pass, carries the limbs); with `Carry::Both` a carried first-pass
        // torso step is run uncarried first, so that a trunk turning with its limbs is followed
        // before the limbs are held.
        let mut plan: Vec<(&crate::pso::Step, bool, bool)> = Vec::new();
        for step in &first_pass {
            let carry = torso(step) && self.carries(search.carry, false);
            if carry && self.cfg.carry == crate::pso::Carry::Both {
                plan.push((step, true, false));
            }
            plan.push((step, true, carry));
        }
        for step in later.iter().cycle().take(later.len() * (search.passes as usize).saturating_sub(1)) {
            plan.push((step, false, torso(step) && self.carries(false, true)));
        }
        let jobs = plan
            .into_iter()
            .enumerate()
            .map(|(k, (step, first, carry))| StepJob {
                frame: index,
                // Recovery searches draw other random numbers than the first try at the frame.
                step: k as u32 + search.stream_offset,
                dofs: step.dofs.clone(),
                estimate: search.start,
                spread: step.dofs.iter().map(|&d| if first { search.spread[d] } else { DOFS[d].spread }).collect(),
                x0: if first { search.x0 } else { self.cfg.x_later },
                alt: if first { search.alt } else { None },
                basis: search.basis.rot,
                beside: step.beside,
                carry,
            })
            .collect();
        let (pose, iterations) = self.backend.run_steps(jobs)?;
        Ok((search.basis.absolute(&pose), iterations))
    }

    /// Whether a torso step carries the limbs ([`PsoConfig::carry`]): in a later pass, or in the
    /// first pass of a search that allows it ([`FrameSearch::carry`]).
    fn carries(&self, first_allowed: bool, later_pass: bool) -> bool {
        match self.cfg.carry {
            crate::pso::Carry::Off => false,
            crate::pso::Carry::Later => later_pass,
            crate::pso::Carry::All | crate::pso::Carry::Both => later_pass || first_allowed,
        }
    }

    /// [`Tracker::track_frame`] and the fitness of its result.
    fn fit(&mut self, index: u32, search: &FrameSearch) -> Result<(Pose, u32, f64)> {
        let (pose, iterations) = self.track_frame(index, search)?;
        Ok((pose, iterations, self.backend.score(&pose)?))
    }

    /// The basis a search around `pose` turns the trunk from: `pose`'s own trunk
    /// ([`PsoConfig::rebase`]), or none.
    fn basis_at(&self, pose: &Pose) -> Basis {
        if self.cfg.rebase {
            Basis::at(pose)
        } else {
            Basis::IDENTITY
        }
    }

    /// A later frame's search, from the last two estimates (`before` is `None` on frame 1): around
    /// the last pose, with a second start at the constant-velocity prediction (`cfg.predict`) and
    /// spreads widened to the last frame's motion (`cfg.motion_spread`), the trunk as a turn from
    /// the last pose's (`cfg.rebase`).
    pub fn follow_search(&self, last: &Pose, before: Option<&Pose>) -> FrameSearch {
        let basis = self.basis_at(last);
        let last = &basis.rebase(last);
        let before = before.map(|b| basis.rebase(b));
        let motion: Pose = match before {
            Some(b) => std::array::from_fn(|d| last[d] - b[d]),
            None => [0.0; DOFS.len()],
        };
        let spread = std::array::from_fn(|d| {
            let s = DOFS[d].spread.max(self.cfg.motion_spread * motion[d].abs());
            s.min(first_frame_spread(d).max(DOFS[d].spread))
        });
        let predicted: Pose = std::array::from_fn(|d| (last[d] + motion[d]).clamp(DOFS[d].lo, DOFS[d].hi));
        FrameSearch {
            start: *last,
            spread,
            x0: self.cfg.x_later,
            alt: (self.cfg.predict && before.is_some()).then_some(predicted),
            passes: self.cfg.passes,
            stream_offset: 0,
            basis,
            torso_root: self.cfg.torso_root,
            limb_steps: self.cfg.limb_steps,
            carry: true,
        }
    }

    /// Tracks every frame of `capture`; `progress(done, total, last)` after each frame.
    pub fn track(&mut self, capture: &Capture, progress: impl FnMut(usize, usize, &FrameResult)) -> Result<TrackResult> {
        self.track_from(capture, None, progress)
    }

    /// [`Tracker::track`], with the first frame searched around `known` (as a later frame is
    /// around the last one) instead of found from nothing: for following the middle of a take
    /// whose previous pose is known (the accuracy suite's stretches).
    pub fn track_from(
        &mut self,
        capture: &Capture,
        known: Option<Pose>,
        mut progress: impl FnMut(usize, usize, &FrameResult),
    ) -> Result<TrackResult> {
        self.track_resumed(capture, known, Vec::new(), |d, t, r| {
            progress(d, t, r);
            Ok(())
        })
    }

    /// [`Tracker::track_from`], continuing after `done`, the first frames of an earlier run of
    /// the same capture with the same settings (an interrupted run's checkpoint). The poses are
    /// those of an uninterrupted run: a frame's search depends only on the frames before it and
    /// its own random streams. `progress` may fail (a checkpoint that cannot be written), which
    /// ends the run.
    pub fn track_resumed(
        &mut self,
        capture: &Capture,
        known: Option<Pose>,
        done: Vec<FrameResult>,
        mut progress: impl FnMut(usize, usize, &FrameResult) -> Result<()>,
    ) -> Result<TrackResult> {
        if done.len() > capture.num_frames() {
            return Err(crate::Error::Usage(format!("{} frames done of a capture of {}", done.len(), capture.num_frames())));
        }
        let mut frames = whole_window(&self.cfg, known.as_ref(), capture.num_frames(), done);
        frames.reserve(capture.num_frames() - frames.len());
        if frames.is_empty() && known.is_none() && self.cfg.first_keep > 1 && capture.num_frames() > 0 {
            for r in self.first_window(capture)? {
                progress(frames.len() + 1, capture.num_frames(), &r)?;
                frames.push(r);
            }
        }
        // Read frame by frame, ahead of the search: no capture from files is ever held whole.
        // From nothing, the first frame's silhouettes are wanted on the host (`initial_search`).
        let mut rest = frames.len()..capture.num_frames();
        if frames.is_empty() && known.is_none() && !rest.is_empty() {
            let r = self.frame_result(capture, 0, Views::Masks(&capture.views(0)?), &frames, known, None)?;
            progress(1, capture.num_frames(), &r)?;
            frames.push(r);
            rest.start = 1;
        }
        let on_device = self.backend.segments_pictures();
        let each_picture_frame = |f, pictures: crate::segment::frame::PictureFrame| {
            let summaries = self.backend.load_pictures(&pictures)?;
            drop(pictures);
            capture.counted(f, &summaries, || self.backend.loaded_masks())?;
            let r = self.frame_result(capture, f, Views::Loaded(&summaries), &frames, known, None)?;
            progress(f + 1, capture.num_frames(), &r)?;
            frames.push(r);
            Ok(())
        };
        match on_device.then(|| capture.for_each_picture_frame(rest.clone(), each_picture_frame)).flatten() {
            Some(done) => done?,
            None => capture.for_each_frame(rest, |f, views| {
                let r = self.frame_result(capture, f, Views::Masks(views), &frames, known, None)?;
                progress(f + 1, capture.num_frames(), &r)?;
                frames.push(r);
                Ok(())
            })?,
        }
        let fps = frame_rate(capture);
        Ok(TrackResult {
            pso: self.cfg,
            levels: self.levels,
            fps,
            body: Some(self.skeleton.dims),
            offsets: capture.offsets.clone(),
            ..TrackResult::bare(capture.dir.display().to_string(), self.backend.name(), frames)
        })
    }

    /// Tracks frame `f` of `capture`, whose silhouettes are `views`, after `frames` (the frames
    /// before it): from `known` or from nothing where there are none (from `first`, a first
    /// frame's fit already found, where given), then the recovery search where the fit dropped.
    /// A frame seen by too few views carries the last pose.
    fn frame_result(
        &mut self,
        capture: &Capture,
        f: usize,
        views: Views,
        frames: &[FrameResult],
        known: Option<Pose>,
        first: Option<(Pose, u32, f64)>,
    ) -> Result<FrameResult> {
        let t0 = std::time::Instant::now();
        let summaries = views.summaries();
        let seen = summaries.iter().filter(|m| m.count > 0).count();
        if seen < MIN_VIEWS {
            let Some(pose) = frames.last().map(|l| l.pose).or(known) else {
                return Err(crate::Error::Usage(format!(
                    "frame {}: the subject is in {seen} view(s); the first frame needs at least {MIN_VIEWS}",
                    capture.frame_names[f]
                )));
            };
            let carried = self.result(&capture.frame_names[f], pose, (0.0, 0), t0, seen);
            return Ok(FrameResult { carried: true, ..carried });
        }
        let views_n = seen as f64;
        if let Views::Masks(masks) = views {
            self.backend.load_frame(masks)?;
        }
        self.backend.load_keypoints(capture.keypoints(f))?;
        let search = match frames {
            [] => match (&known, views) {
                (Some(k), _) => self.follow_search(k, None),
                (None, Views::Masks(masks)) => self.initial_search(&capture.cameras, masks),
                (None, Views::Loaded(_)) => self.initial_search(&capture.cameras, &capture.views(f)?),
            },
            [.., b, l] => self.follow_search(&l.pose, Some(&b.pose)),
            [.., l] => self.follow_search(&l.pose, None),
        };
        let (mut pose, mut iterations, mut fitness) = match (frames.is_empty() && known.is_none(), first) {
            (true, Some(found)) => found,
            (true, None) => self.initialise(f as u32, &search)?,
            (false, _) => self.fit(f as u32, &search)?,
        };
        let mut recovered = false;
        let dropped =
            recovery_reference(frames, self.cfg.recover_drop).is_some_and(|r| fitness / views_n < r - self.cfg.recover_drop as f64);
        if dropped {
            let (p2, it2, f2) = self.fit(f as u32, &self.recovery_search(&search))?;
            iterations += it2;
            if f2 > fitness {
                (pose, fitness, recovered) = (p2, f2, true);
            }
        }
        let r = self.result(&capture.frame_names[f], pose, (fitness, iterations), t0, seen);
        let cut = (0..summaries.len() as u32).filter(|&v| summaries[v as usize].touches_border()).collect();
        Ok(FrameResult { recovered, cut, ..r })
    }

    /// The recovery search of a frame whose fit dropped: `search` five times wider (at most the
    /// first frame's spreads), on the first frame's inertia schedule, with its own random streams.
    fn recovery_search(&self, search: &FrameSearch) -> FrameSearch {
        FrameSearch {
            spread: std::array::from_fn(|d| {
                (search.spread[d] * crate::pso::RECOVERY_SPREAD).min(first_frame_spread(d).max(search.spread[d]))
            }),
            x0: self.cfg.x_first,
            stream_offset: 1000,
            ..*search
        }
    }

    /// Frame `name`'s result at `pose` with its (fitness, iterations), timed from `t0`, seen by
    /// `seen` views: not carried, not recovered, cut by no border.
    fn result(&self, name: &str, pose: Pose, (fitness, iterations): (f64, u32), t0: std::time::Instant, seen: usize) -> FrameResult {
        FrameResult {
            frame: name.to_string(),
            pose,
            joints: self.skeleton.joints(&pose).iter().map(|j| j.to_array()).collect(),
            fitness,
            iterations,
            seconds: t0.elapsed().as_secs_f64(),
            recovered: false,
            views: seen as u32,
            carried: false,
            cut: Vec::new(),
        }
    }
}

/// Where and how widely one frame's first pass searches.
#[derive(Debug, Clone, Copy)]
pub struct FrameSearch {
    /// The estimate the swarm starts around (particle 0 exactly there).
    pub start: Pose,
    /// Per DOF (all 32), the half-width of the first pass's scatter and its velocity limit.
    pub spread: Pose,
    /// Initial `x` of the first pass's inertia schedule.
    pub x0: f32,
    /// A second start for half the swarm (see [`StepJob::alt`]).
    pub alt: Option<Pose>,
    pub passes: u32,
    /// Added to the step number that seeds the random streams.
    pub stream_offset: u32,
    /// The root's orientation during the search: `start` and `alt` hold the trunk's angles as a
    /// turn from it.
    pub basis: Basis,
    /// Whether the first pass's torso step moves the root too ([`PsoConfig::torso_root`]; later
    /// passes follow the setting).
    pub torso_root: bool,
    /// How the first pass's limb steps run (later passes follow [`PsoConfig::limb_steps`]).
    pub limb_steps: LimbSteps,
    /// Whether the first pass's torso step may carry the limbs ([`PsoConfig::carry`]): not on a
    /// first frame's wide search, whose limbs are not fitted yet.
    pub carry: bool,
}

/// Frames whose fitness per view the recovery test compares a new frame with.
const RECOVERY_WINDOW: usize = 10;

/// The fitness per view (of the views that saw the subject) a new frame is expected to reach: the
/// median over the last fitted frames; `None` when recovery is off or there is no such frame.
fn recovery_reference(frames: &[FrameResult], drop: f32) -> Option<f64> {
    let fitted: Vec<&FrameResult> = frames.iter().rev().filter(|f| !f.carried && f.views > 0).take(RECOVERY_WINDOW).collect();
    if drop <= 0.0 || fitted.is_empty() {
        return None;
    }
    let mut q: Vec<f64> = fitted.iter().map(|f| f.fitness / f.views as f64).collect();
    q.sort_by(f64::total_cmp);
    Some(q[q.len() / 2])
}

/// The frame rate a run of `capture` records: its ground truth's, else its videos', else 25.
pub fn frame_rate(capture: &Capture) -> f64 {
    capture.ground_truth.as_ref().map(|g| g.fps).or(capture.fps).unwrap_or_else(crate::record::default_fps)
}

/// A frame's silhouettes as the tracker gets them: on the host, or made and loaded where the
/// backend tracks (`Backend::load_pictures`), of which it has only what each is.
#[derive(Clone, Copy)]
enum Views<'a> {
    Masks(&'a [Bitmask]),
    Loaded(&'a [MaskSummary]),
}

impl Views<'_> {
    fn summaries(&self) -> Vec<MaskSummary> {
        match self {
            Views::Masks(m) => m.iter().map(MaskSummary::of).collect(),
            Views::Loaded(s) => s.to_vec(),
        }
    }
}
