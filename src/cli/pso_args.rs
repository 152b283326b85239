//! The PSO flags shared by track, bench, fit-body, demo and eval-suite. Every flag is optional:
//! unset, it takes the value of `--preset` (the library's [`Preset`]), so no default is restated here.

use vk_posetrack::body::DEFAULT_LEVELS;
use vk_posetrack::pso::fitness::FitnessKind;
use vk_posetrack::pso::{Preset, PsoConfig};

#[derive(clap::Args, Clone, Default)]
#[command(next_help_heading = "Search")]
pub struct PsoArgs {
    /// Settings to start from: default, realtime (fewer evaluations per frame) or accurate (more);
    /// the flags below override single values
    #[arg(long, default_value = "default")]
    pub preset: Preset,
    /// Particles of each PSO step's swarm (more search more per iteration, and cost as much more)
    #[arg(long)]
    pub particles: Option<usize>,
    /// Seed of the random numbers (Mersenne Twister): the same seed, settings and capture give the
    /// same poses again
    #[arg(long)]
    pub seed: Option<u32>,
    /// overlap (the paper's Eq. 5), dice or iou
    #[arg(long)]
    pub fitness: Option<FitnessKind>,
    /// Subdivision levels of the body model [default: 1]
    #[arg(long)]
    pub levels: Option<u32>,
    /// Cognitive weight: the pull of each particle towards its own best position
    #[arg(long)]
    pub c1: Option<f32>,
    /// Social weight: the pull of each particle towards the swarm's best position
    #[arg(long)]
    pub c2: Option<f32>,
    /// Initial x of w = 2/e^x on the first frame
    #[arg(long)]
    pub x_first: Option<f32>,
    /// Initial x on later frames
    #[arg(long)]
    pub x_later: Option<f32>,
    /// Added to x per iteration without improvement
    #[arg(long)]
    pub x_step: Option<f32>,
    /// A step stops when w falls below this
    #[arg(long)]
    pub w_stop: Option<f32>,
    /// The 2 of w = 2/e^x
    #[arg(long)]
    pub w_scale: Option<f32>,
    /// Safety limit on iterations per step (the paper has none)
    #[arg(long)]
    pub max_iterations: Option<u32>,
    /// Passes of the 11-step hierarchy on the first frame
    #[arg(long)]
    pub first_passes: Option<u32>,
    /// Passes of the 11-step hierarchy on every later frame (the paper makes 1)
    #[arg(long)]
    pub passes: Option<u32>,
    /// Half the swarm starts at a constant-velocity prediction (true or false)
    #[arg(long)]
    pub predict: Option<bool>,
    /// Each DOF's spread is at least this many times its last frame's motion (0: fixed spreads)
    #[arg(long)]
    pub motion_spread: Option<f32>,
    /// Search a frame again, wider, when its fitness per view drops this much below the recent
    /// median (0: never)
    #[arg(long)]
    pub recover_drop: Option<f32>,
    /// First frame: search from this many starting poses (upright, leaning forward and back, at
    /// several headings) and keep the best fit
    #[arg(long)]
    pub first_starts: Option<u32>,
    /// First frame: the torso step each start is searched with: paper (position, then the
    /// trunk), root (the trunk moves the root too) or both (the better fit kept)
    #[arg(long)]
    pub first_steps: Option<vk_posetrack::pso::FirstSteps>,
    /// First frame: follow this many of its fits (the best, turned apart where they can be)
    /// through the first 4 frames and keep the one that fits them best
    #[arg(long)]
    pub first_keep: Option<u32>,
    /// How each pass's limb steps run once the trunk is placed: whole (each limb one step of 6
    /// DOFs), in-turn (the paper's upper and lower steps) or side-by-side (the head and upper
    /// limbs as one group of swarms, then the lower limbs; CPU backend only for now)
    #[arg(long)]
    pub limb_steps: Option<vk_posetrack::pso::LimbSteps>,
    /// Later frames search the trunk as a turn from the last frame's, not in absolute angles
    /// (true or false)
    #[arg(long)]
    pub rebase: Option<bool>,
    /// The torso step searches the global position again beside the trunk's angles (true or
    /// false; false is the paper's)
    #[arg(long)]
    pub torso_root: Option<bool>,
    /// Which torso steps carry the limbs (the shoulders and hips keep their directions in the
    /// world while the trunk turns): off, later (a frame's passes after its first), all, or both
    /// (as all, the first pass's torso step run free first)
    #[arg(long)]
    pub carry: Option<vk_posetrack::pso::Carry>,
    /// Weight of the 2-D keypoint term against the silhouettes' (with track --keypoints)
    #[arg(long)]
    pub keypoint_weight: Option<f32>,
}

impl PsoArgs {
    /// The preset with the given flags applied, checked.
    pub fn config(&self) -> anyhow::Result<PsoConfig> {
        let mut c = self.preset.config();
        macro_rules! set {
            ($($f:ident),*) => { $(if let Some(v) = self.$f { c.$f = v; })* };
        }
        set!(particles, seed, fitness, c1, c2, x_first, x_later, x_step, w_stop, w_scale, max_iterations, first_passes, passes);
        set!(
            predict,
            motion_spread,
            recover_drop,
            first_starts,
            first_steps,
            first_keep,
            rebase,
            keypoint_weight,
            torso_root,
            limb_steps,
            carry
        );
        c.validate().map_err(|e| anyhow::anyhow!(super::flags_in(&e)))?;
        anyhow::ensure!(self.levels() <= 4, "--levels {}: at most 4", self.levels());
        Ok(c)
    }

    /// Subdivision levels of the tracker's body model.
    pub fn levels(&self) -> u32 {
        self.levels.unwrap_or(DEFAULT_LEVELS)
    }

    /// The seed (the preset's where `--seed` is not given).
    pub fn seed(&self) -> u32 {
        self.seed.unwrap_or(self.preset.config().seed)
    }
}
