//! One frame's search, apart from drift: each of a few frames of every clip's quick stretch is
//! searched from the true poses of the two frames before it (as a later frame is from the last
//! two estimates), and its error and fitness are set against the truth's. The suite's error grows
//! over a stretch; this says how much of it one frame's search leaves, per setting. CPU backend.
//!
//!     cargo bench --bench one_frame -- ../shared/data/motions/deepmimic_jump.bvh ...
//!
//! (BENCHMARKS.md, "Why it loses track", cause 6.)

use vk_posetrack::backend::Backend;
use vk_posetrack::body::skeleton::TABLE3_JOINTS;
use vk_posetrack::body::{BodyDims, BodyModel};
use vk_posetrack::cpu::CpuBackend;
use vk_posetrack::pso::PsoConfig;
use vk_posetrack::suite::{film_clip, Form};
use vk_posetrack::track::Tracker;

/// Frames of the 16-frame stretch searched (each needs two true frames before it).
const FRAMES: [usize; 5] = [2, 5, 8, 11, 14];

fn main() {
    // Cargo passes `--bench`; every other argument is a clip.
    let clips: Vec<String> = std::env::args().skip(1).filter(|a| !a.starts_with("--")).collect();
    let d = PsoConfig::default();
    let variants = [
        ("default", d),
        (
            "11 steps, no carry, 2 passes",
            PsoConfig { limb_steps: vk_posetrack::pso::LimbSteps::InTurn, carry: vk_posetrack::pso::Carry::Off, passes: 2, ..d },
        ),
        ("30 particles", PsoConfig { particles: 30, ..d }),
        ("3 passes", PsoConfig { passes: 3, ..d }),
        ("x step 0.02", PsoConfig { x_step: 0.02, ..d }),
        ("paper's torso step", PsoConfig { torso_root: false, ..d }),
    ];
    let body = BodyDims::default();
    let model = BodyModel::new(body, vk_posetrack::body::DEFAULT_LEVELS);
    println!("| clip | setting | one-frame error cm | truth's fitness - the estimate's | evaluations |\n|---|---|---|---|---|");
    for clip in &clips {
        let (cap, _) = film_clip(std::path::Path::new(clip), Form::Quick, body, None).expect("a clip the suite can film");
        let gt = cap.ground_truth.as_ref().expect("a filmed clip has its truth");
        let name = std::path::Path::new(clip).file_stem().unwrap_or_default().to_string_lossy();
        for (setting, cfg) in &variants {
            let mut cpu = CpuBackend::new(model.clone(), &cap.cameras, *cfg);
            let (mut err, mut gap, mut evals) = (0.0f64, 0.0f64, 0u32);
            for &f in FRAMES.iter().filter(|&&f| f < cap.num_frames()) {
                cpu.load_frame(&cap.views(f).expect("in memory")).expect("a frame");
                let truth_fit = cpu.score(&gt.frames[f].pose).expect("scored");
                let mut t =
                    Tracker { backend: &mut cpu, skeleton: model.skeleton.clone(), cfg: *cfg, levels: vk_posetrack::body::DEFAULT_LEVELS };
                let search = t.follow_search(&gt.frames[f - 1].pose, Some(&gt.frames[f - 2].pose));
                let (pose, it) = t.track_frame(f as u32, &search).expect("tracked");
                gap += truth_fit - cpu.score(&pose).expect("scored");
                evals += it;
                let j = model.skeleton.joints(&pose);
                let truth = &gt.frames[f].joints;
                err += TABLE3_JOINTS.iter().map(|&k| j[k].distance(glam::Vec3::from_array(truth[k])) as f64).sum::<f64>() / 16.0;
            }
            let n = FRAMES.iter().filter(|&&f| f < cap.num_frames()).count().max(1) as f64;
            println!("| {name} | {setting} | {:.2} | {:.3} | {:.0} |", 100.0 * err / n, gap / n, evals as f64 / n);
        }
    }
}
