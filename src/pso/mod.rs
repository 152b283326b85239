//! Particle swarm optimisation as the paper runs it: settings, the 11-step hierarchy, and the swarm
//! state that the backends' stages (`position_update`, ..., `best_update`) advance.

pub mod fitness;
pub mod hierarchy;
pub mod rng;
pub mod swarm;

pub use hierarchy::{pass_steps, LimbSteps, Step, STEPS};
pub use swarm::Swarm;

use crate::pso::fitness::FitnessKind;

/// The largest swarm: at 10 views of 1,400 refined vertices the GPU holds 8 bytes per particle,
/// view and vertex for the snapped vertices alone (1.1 GB at this limit).
pub const MAX_PARTICLES: usize = 10_000;
/// The most iterations one step may run (the inertia table on the GPU has one entry per iteration
/// for each of up to 64 steps).
pub const MAX_ITERATIONS: u32 = 100_000;

/// PSO settings. The swarm's constants are the paper's (10 particles, C1 = C2 = 2, w = 2/e^x with
/// its schedule); the fitness and how a later frame is searched are this project's defaults.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PsoConfig {
    pub particles: usize,
    pub c1: f32,
    pub c2: f32,
    /// Inertia `w = w_scale / e^x`.
    pub w_scale: f32,
    /// `x` at the start of every step on the first frame, and on later frames.
    pub x_first: f32,
    pub x_later: f32,
    /// Added to `x` after every iteration that does not improve the global best.
    pub x_step: f32,
    /// A step ends when `w` falls below this...
    pub w_stop: f32,
    /// ...or after this many iterations (a safety net; the paper has none).
    pub max_iterations: u32,
    pub fitness: FitnessKind,
    pub seed: u32,
    /// Passes of the 11-step hierarchy on the first frame, and on every later frame. The paper
    /// makes one; two are the default because a second pass lets the global position and the trunk
    /// be refitted with the limbs in place (measured: BENCHMARKS.md). Later passes search around
    /// the estimate as on a later frame.
    pub first_passes: u32,
    pub passes: u32,
    /// Later frames: the second half of the swarm starts around a constant-velocity prediction
    /// (the last pose plus the last frame's motion), the first half around the last pose, so the
    /// swarm itself chooses between them. Off in files written before it existed.
    #[serde(default)]
    pub predict: bool,
    /// Later frames: each DOF's search spread in the first pass is at least this many times its
    /// motion over the last frame (capped at the first frame's spread); 0 keeps the fixed spreads.
    #[serde(default)]
    pub motion_spread: f32,
    /// Recovery: a frame whose fitness per view falls more than this below the median of the last
    /// frames' is searched again, wider (as on the first frame's inertia schedule, spreads times
    /// [`RECOVERY_SPREAD`]), and the better of the two fits is kept; 0 turns it off.
    #[serde(default)]
    pub recover_drop: f32,
    /// First frame: independent first passes from this many starting poses (see
    /// [`crate::track::Tracker::initialise`]), the best one refined.
    #[serde(default = "one")]
    pub first_starts: u32,
    /// Later frames search the trunk as a turn from the last frame's (`body::basis`) instead of
    /// in absolute angles, which are singular for a trunk lying on its side and stop at a half
    /// turn of forward lean. Off in files written before it existed.
    #[serde(default)]
    pub rebase: bool,
    /// Weight of the 2-D keypoint term against the silhouettes' (each view adds a term of 0 to
    /// 1 to both), where keypoints are given (`--keypoints`).
    #[serde(default)]
    pub keypoint_weight: f32,
    /// The torso step searches the global position again beside the trunk's angles (6 DOFs
    /// instead of the paper's 3): the position step before it fits the root with last frame's
    /// trunk, and a trunk turned back alone about a misplaced root moves the body off its
    /// silhouettes (BENCHMARKS.md, "Why it loses track", cause 6). Off in files written before
    /// it existed.
    #[serde(default)]
    pub torso_root: bool,
    /// First frame: which torso step each start is searched with, the better fit kept
    /// ([`FirstSteps`]). The paper's in files written before it existed.
    #[serde(default)]
    pub first_steps: FirstSteps,
    /// First frame: this many of the best candidates' fits are each followed through the first
    /// frames ([`crate::track::FIRST_WINDOW`]), and the one that fits them best is kept; 1 keeps
    /// the first frame's best fit.
    #[serde(default = "one")]
    pub first_keep: u32,
    /// How a pass's limb steps run: in turn (the paper's) or side by side ([`LimbSteps`]). In turn in
    /// files written before it existed.
    #[serde(default)]
    pub limb_steps: LimbSteps,
    /// Which torso steps carry the limbs ([`crate::body::carry`], [`Carry`]): correcting the trunk
    /// keeps the shoulders' and hips' world directions. Off in files written before it existed.
    #[serde(default)]
    pub carry: Carry,
}

/// Which torso steps carry the limbs ([`crate::body::carry`]). A first frame's wide first pass
/// never does: its limbs are not fitted yet.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Carry {
    #[default]
    Off,
    /// The passes after a frame's first, whose limbs were fitted to this frame.
    Later,
    /// Every pass, the first of a later frame too (its limbs are the last frame's).
    All,
    /// As `All`, the first pass's carried torso step after an uncarried one: the trunk first
    /// followed with its limbs (a turn of the whole body), then corrected under them.
    Both,
}

crate::choices::named_choices!(Carry, "carry", { Off => "off", Later => "later", All => "all", Both => "both" });

/// The torso step of the first frame's wide search, where nothing is known yet: the paper's
/// (position, then the trunk), the one that moves the root too, or both, each start searched
/// with each and the better fit kept (BENCHMARKS.md, "The first frame from several searches").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FirstSteps {
    #[default]
    Paper,
    Root,
    Both,
}

crate::choices::named_choices!(FirstSteps, "first steps", { Paper => "paper", Root => "root", Both => "both" });

impl FirstSteps {
    /// The `torso_root` of each search a start gets, in the order they run.
    pub fn forms(self) -> &'static [bool] {
        match self {
            FirstSteps::Paper => &[false],
            FirstSteps::Root => &[true],
            FirstSteps::Both => &[false, true],
        }
    }
}

fn one() -> u32 {
    1
}

/// Named settings: the default, a faster one for real time and a thorough one. Each was chosen on
/// the whole accuracy suite (BENCHMARKS.md, "Accuracy suite"), never on one clip.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Preset {
    #[default]
    Default,
    Realtime,
    Accurate,
}

crate::choices::named_choices!(Preset, "preset", { Default => "default", Realtime => "realtime", Accurate => "accurate" });

impl Preset {
    /// The preset's settings.
    pub fn config(self) -> PsoConfig {
        let d = PsoConfig::default();
        match self {
            Preset::Default => d,
            // One pass of the hierarchy on later frames: about half the evaluations per frame (the
            // quick suite 2.83 cm over seeds 1 to 3 at 360 evaluations a frame, against the
            // default's 2.23 at 680; H200, BENCHMARKS.md, "Out of the trap").
            Preset::Realtime => PsoConfig { passes: 1, ..d },
            // Three times the swarm: three times the evaluations, for offline work (the quick suite
            // 2.11 cm against the default's 2.23, seeds 1 to 3, H200); and the first
            // frame from 12 starts with both torso steps, three fits followed (the small suite
            // with cold starts 16.9 cm against the default's 26.9, no clip worse, at 12 times
            // the first frame's searches; BENCHMARKS.md, "The first frame from several searches").
            Preset::Accurate => PsoConfig { particles: 30, first_starts: 12, first_keep: 3, ..d },
        }
    }
}

/// The keypoint term's weight by default (BENCHMARKS.md, "Keypoints").
pub const DEFAULT_KEYPOINT_WEIGHT: f32 = 1.0;

/// How much wider than its usual spread a recovery search looks, per DOF.
pub const RECOVERY_SPREAD: f32 = 5.0;

impl Default for PsoConfig {
    fn default() -> Self {
        PsoConfig {
            particles: 10,
            c1: 2.0,
            c2: 2.0,
            w_scale: 2.0,
            x_first: 1.0,
            x_later: 2.0,
            x_step: 0.05,
            w_stop: 0.1,
            max_iterations: 1000,
            // IoU, the prediction, spreads of 1.5 times the last motion and recovery: chosen on the
            // whole quick suite (5.55 cm against 6.99 cm for the paper's overlap without them;
            // BENCHMARKS.md, "Accuracy suite").
            fitness: FitnessKind::Iou,
            seed: 1,
            first_passes: 2,
            // Three passes with whole limbs and the carried trunk: the quick suite 2.23 cm over
            // seeds 1 to 3 against 2.50 with two, at 680 swarm evaluations per frame against the
            // 890 of the 11-step table's two passes (H200; BENCHMARKS.md, "Out of the trap").
            passes: 3,
            predict: true,
            motion_spread: 1.5,
            recover_drop: 0.05,
            first_starts: 1,
            rebase: true,
            keypoint_weight: DEFAULT_KEYPOINT_WEIGHT,
            // The quick suite's mean 4.49 and 4.68 cm against 5.43 and 6.58 with the paper's torso
            // step (seeds 1 and 2), the roll 3.1 to 3.4 cm instead of lost (BENCHMARKS.md,
            // "The torso step moves the root too").
            torso_root: true,
            // Both torso steps from the one start, the two fits each followed through the first
            // frames: the small suite with cold starts 26.9 cm against 36.8 with the paper's
            // step alone, no clip worse; the torso step alone turned the walk round
            // (BENCHMARKS.md, "The first frame from several searches").
            first_steps: FirstSteps::Both,
            first_keep: 2,
            // Each limb as one step of 6 DOFs, the torso step run free and then carrying the
            // limbs: the quick suite 4.52 to 2.50 cm at two passes (seeds 1 to 3, H200), no clip
            // lost; each alone 3.89 (whole limbs) and 3.81 (carried in every pass), and
            // together with the carry in every pass but not the free step first 3.15, in later
            // passes only 3.26 (BENCHMARKS.md, "Out of the trap").
            limb_steps: LimbSteps::Whole,
            carry: Carry::Both,
        }
    }
}

impl PsoConfig {
    /// The inertia weight for `x`.
    pub fn inertia(&self, x: f32) -> f32 {
        self.w_scale / x.exp()
    }

    /// The most DOFs any step this configuration runs moves, the first frame's included (what the
    /// GPU's random streams are sized for).
    pub fn max_step_dofs(&self) -> usize {
        let moves_root = self.torso_root || self.first_steps.forms().contains(&true);
        hierarchy::max_step_dofs(moves_root, self.limb_steps)
    }

    /// Checks the settings; the message names the offending one.
    /// (Limits: [`MAX_PARTICLES`], [`MAX_ITERATIONS`].)
    pub fn validate(&self) -> Result<(), String> {
        if !(2..=MAX_PARTICLES).contains(&self.particles) {
            return Err(format!("particles = {}: need 2 to {MAX_PARTICLES}", self.particles));
        }
        if !(1..=MAX_ITERATIONS).contains(&self.max_iterations) {
            return Err(format!("max_iterations = {}: need 1 to {MAX_ITERATIONS}", self.max_iterations));
        }
        // A step too small to move x in f32 would leave the inertia weight where it is.
        if !(self.x_step >= 1e-4 && self.x_step <= 100.0) {
            return Err(format!("x_step = {}: need 1e-4 to 100", self.x_step));
        }
        // Written so that NaN settings fail too.
        let ok = self.x_step > 0.0 && self.w_stop > 0.0 && self.w_scale > self.w_stop;
        if !ok {
            return Err("inertia schedule never stops: need x_step > 0 and w_scale > w_stop > 0".into());
        }
        if !(1..=10).contains(&self.passes) || !(1..=10).contains(&self.first_passes) {
            return Err(format!("passes = {}, first_passes = {}: need 1 to 10", self.passes, self.first_passes));
        }
        if !(1..=64).contains(&self.first_starts) || !(1..=64).contains(&self.first_keep) {
            return Err(format!("first_starts = {}, first_keep = {}: need 1 to 64", self.first_starts, self.first_keep));
        }
        let ok = self.motion_spread >= 0.0 && self.motion_spread <= 100.0 && self.recover_drop >= 0.0 && self.recover_drop <= 1.0;
        if !ok {
            return Err("motion_spread must be 0 to 100, recover_drop 0 to 1".into());
        }
        let ok = self.keypoint_weight >= 0.0 && self.keypoint_weight <= 100.0;
        if !ok {
            return Err(format!("keypoint_weight = {}: need 0 to 100", self.keypoint_weight));
        }
        // Every float in its range (a NaN fails every comparison, so it fails here too): the
        // inertia `w_scale / e^x` and the velocities must stay finite in the GPU's f32.
        for (name, v, lo, hi) in [
            ("c1", self.c1, 0.0, 10.0),
            ("c2", self.c2, 0.0, 10.0),
            ("w_scale", self.w_scale, 1e-3, 100.0),
            ("w_stop", self.w_stop, 1e-4, 100.0),
            ("x_first", self.x_first, -10.0, 50.0),
            ("x_later", self.x_later, -10.0, 50.0),
        ] {
            crate::limits::check(f64::from(v), (lo, hi)).map_err(|e| format!("`{name}` = {e}"))?;
        }
        Ok(())
    }
}
