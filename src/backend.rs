//! What a tracking backend does: hold one frame's observed silhouettes and run one hierarchical
//! step's PSO on them. The CPU backend is the reference; the Vulkan backend runs the same stages.

use crate::body::Pose;
use crate::pso::swarm::{StepJob, StepResult};
use crate::silhouette::Bitmask;
use crate::Result;

pub trait Backend {
    /// A name for logs and output files, with the device where there is one.
    fn name(&self) -> String;
    /// Makes `observed` (one mask per camera, in calibration order) the frame to fit.
    fn load_frame(&mut self, observed: &[Bitmask]) -> Result<()>;
    /// Runs one step's PSO to its stop and returns the global best.
    fn run_step(&mut self, job: StepJob) -> Result<StepResult>;
    /// Fitness of one pose against the loaded frame.
    fn score(&mut self, pose: &Pose) -> Result<f64>;
    /// What the Vulkan validation layers reported since the last call (empty elsewhere).
    fn validation_messages(&self) -> Vec<String> {
        Vec::new()
    }
}
