//! The 11 hierarchical steps of the paper's Table 2: each a PSO over a few DOFs with the rest held at
//! the current estimate.

use crate::body::skeleton::{dof_index, DOFS};

/// One step: its name and the DOFs it optimises.
#[derive(Debug, Clone)]
pub struct Step {
    pub name: &'static str,
    pub dofs: Vec<usize>,
    /// Runs beside the step before it, as one of a group of swarms in lockstep that share no
    /// DOF (side-by-side limbs, [`LimbSteps::SideBySide`]); false: after it.
    pub beside: bool,
}

/// How the limbs' steps of a pass run once the trunk is placed (they share no DOF): one after
/// another as in the paper, or side by side (the head and the four upper limbs as one group of
/// swarms, then the four lower limbs), each swarm's particles scored with the other limbs at
/// their swarms' current global bests. Side by side a pass has 4 steps in sequence instead of 11.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LimbSteps {
    #[default]
    InTurn,
    SideBySide,
    /// Each limb as one step (its upper and lower limb's DOFs together, 6), in turn: the swing,
    /// the twist and the bend that trade off against each other searched together. A pass has 7
    /// steps instead of 11.
    Whole,
}

crate::choices::named_choices!(LimbSteps, "limb steps", { InTurn => "in-turn", SideBySide => "side-by-side", Whole => "whole" });

/// Whole limbs: the steps of the table that each limb's step joins (upper, then lower).
const WHOLE: [(&str, usize, usize); 4] = [("left arm", 3, 5), ("right arm", 4, 6), ("left leg", 7, 9), ("right leg", 8, 10)];

/// Side by side, the steps of the table in the order they run and whether each runs beside the
/// one before: the head and the upper limbs (the clavicles, shoulders and hips), then the lower
/// limbs, each of which hangs from an upper limb of the group before.
const SIDE_BY_SIDE: [(usize, bool); 11] =
    [(0, false), (1, false), (2, false), (3, true), (4, true), (7, true), (8, true), (5, false), (6, true), (9, true), (10, true)];

const TABLE: [(&str, &[&str]); 11] = [
    ("global position", &["root_x", "root_y", "root_z"]),
    ("torso", &["torso_alpha", "torso_beta", "torso_gamma"]),
    ("head", &["neck_alpha", "neck_gamma"]),
    ("left upper arm", &["l_clavicle_alpha", "l_clavicle_gamma", "l_shoulder_alpha", "l_shoulder_gamma"]),
    ("right upper arm", &["r_clavicle_alpha", "r_clavicle_gamma", "r_shoulder_alpha", "r_shoulder_gamma"]),
    ("left lower arm", &["l_shoulder_beta", "l_elbow_gamma"]),
    ("right lower arm", &["r_shoulder_beta", "r_elbow_gamma"]),
    ("left upper leg", &["l_hip_root_alpha", "l_hip_root_gamma", "l_hip_alpha", "l_hip_gamma"]),
    ("right upper leg", &["r_hip_root_alpha", "r_hip_root_gamma", "r_hip_alpha", "r_hip_gamma"]),
    ("left lower leg", &["l_hip_beta", "l_knee_gamma"]),
    ("right lower leg", &["r_hip_beta", "r_knee_gamma"]),
];

/// The steps in order.
pub static STEPS: std::sync::LazyLock<Vec<Step>> = std::sync::LazyLock::new(|| {
    TABLE
        .iter()
        .map(|(name, dofs)| Step { name, dofs: dofs.iter().map(|d| dof_index(d).expect("DOF name in the table")).collect(), beside: false })
        .collect()
});

/// The steps of one pass: the paper's 11, where with `torso_root`
/// ([`crate::pso::PsoConfig::torso_root`]) the torso step searches the global position again
/// beside the trunk's three angles, and the limbs' steps run as `limb_steps` says.
pub fn pass_steps(torso_root: bool, limb_steps: LimbSteps) -> Vec<Step> {
    let mut steps: Vec<Step> = STEPS.clone();
    if torso_root {
        let position = steps[0].dofs.clone();
        steps[1].name = "torso and position";
        steps[1].dofs.splice(0..0, position);
    }
    match limb_steps {
        LimbSteps::InTurn => steps,
        LimbSteps::SideBySide => SIDE_BY_SIDE.iter().map(|&(k, beside)| Step { beside, ..steps[k].clone() }).collect(),
        LimbSteps::Whole => steps[..3]
            .iter()
            .cloned()
            .chain(WHOLE.iter().map(|&(name, upper, lower)| Step {
                name,
                dofs: steps[upper].dofs.iter().chain(&steps[lower].dofs).copied().collect(),
                beside: false,
            }))
            .collect(),
    }
}

/// The most DOFs any step of a pass moves (what the GPU's random streams are sized for).
pub fn max_step_dofs(torso_root: bool, limb_steps: LimbSteps) -> usize {
    pass_steps(torso_root, limb_steps).iter().map(|s| s.dofs.len()).max().unwrap_or(1)
}

/// Half-width of the first frame's search for a DOF: the person may stand in any orientation and
/// any pose, so rotations search their whole range (up to a half turn either way) and the
/// position half a metre around the silhouettes' triangulated centre.
pub fn first_frame_spread(dof: usize) -> f32 {
    let d = DOFS[dof];
    match d.param {
        crate::body::skeleton::Param::Translate(_) => 0.5,
        _ => ((d.hi - d.lo) / 2.0).min(std::f32::consts::PI),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::skeleton::NUM_DOFS;

    /// Every DOF is optimised by exactly one step.
    pub fn covers_every_dof_once() -> bool {
        let mut seen = [0; NUM_DOFS];
        for s in STEPS.iter() {
            for &d in &s.dofs {
                seen[d] += 1;
            }
        }
        seen.iter().all(|&n| n == 1)
    }

    #[test]
    fn eleven_steps_cover_32_dofs() {
        assert_eq!(super::STEPS.len(), 11);
        assert!(covers_every_dof_once());
        assert_eq!(super::STEPS.iter().map(|s| s.dofs.len()).sum::<usize>(), 32);
    }

    /// Side by side, each group's steps share no DOF, every step of the table runs once, and a
    /// lower limb's step comes in a group after its upper limb's.
    #[test]
    fn side_by_side_groups_share_no_dof_and_keep_the_chain_order() {
        let steps = pass_steps(true, LimbSteps::SideBySide);
        let mut names: Vec<&str> = steps.iter().map(|s| s.name).collect();
        names.sort();
        let mut all: Vec<&str> = pass_steps(true, LimbSteps::InTurn).iter().map(|s| s.name).collect();
        all.sort();
        assert_eq!(names, all);
        let mut groups: Vec<Vec<&Step>> = Vec::new();
        for s in &steps {
            match groups.last_mut() {
                Some(g) if s.beside => g.push(s),
                _ => groups.push(vec![s]),
            }
        }
        assert_eq!(groups.iter().map(|g| g.len()).collect::<Vec<_>>(), [1, 1, 5, 4]);
        for g in &groups {
            let mut dofs: Vec<usize> = g.iter().flat_map(|s| s.dofs.clone()).collect();
            let n = dofs.len();
            dofs.sort();
            dofs.dedup();
            assert_eq!(dofs.len(), n, "a group's steps share no DOF");
        }
        let group_of = |name: &str| groups.iter().position(|g| g.iter().any(|s| s.name == name)).unwrap();
        for side in ["left", "right"] {
            for (upper, lower) in [("upper arm", "lower arm"), ("upper leg", "lower leg")] {
                assert!(group_of(&format!("{side} {upper}")) < group_of(&format!("{side} {lower}")));
            }
        }
        assert!(pass_steps(true, LimbSteps::InTurn).iter().all(|s| !s.beside));
    }

    /// Whole limbs: 7 steps, each limb's upper and lower DOFs in one, every DOF once.
    #[test]
    fn whole_limbs_join_each_limbs_two_steps() {
        let steps = pass_steps(false, LimbSteps::Whole);
        assert_eq!(steps.len(), 7);
        let mut all: Vec<usize> = steps.iter().flat_map(|s| s.dofs.clone()).collect();
        all.sort();
        assert_eq!(all, (0..32).collect::<Vec<_>>());
        assert_eq!(steps[3].dofs, [STEPS[3].dofs.clone(), STEPS[5].dofs.clone()].concat(), "the left arm: upper, then lower");
    }

    #[test]
    fn the_torso_step_can_move_the_root_too() {
        let steps = pass_steps(true, LimbSteps::InTurn);
        assert_eq!(steps.len(), 11);
        assert_eq!(steps[1].dofs, (0..6).collect::<Vec<_>>(), "position, then the trunk's angles");
        let others = |s: &[Step]| s.iter().enumerate().filter(|(k, _)| *k != 1).map(|(_, s)| s.dofs.clone()).collect::<Vec<_>>();
        assert_eq!(others(&steps), others(&STEPS), "every other step as the paper's");
        assert_eq!(
            pass_steps(false, LimbSteps::InTurn).iter().map(|s| s.dofs.clone()).collect::<Vec<_>>(),
            STEPS.iter().map(|s| s.dofs.clone()).collect::<Vec<_>>()
        );
        assert_eq!((max_step_dofs(false, LimbSteps::InTurn), max_step_dofs(true, LimbSteps::InTurn)), (4, 6));
        assert_eq!(max_step_dofs(false, LimbSteps::Whole), 6);
        // The GPU's streams are sized for the first frame's steps too.
        use crate::pso::{FirstSteps, PsoConfig};
        let sized = |torso_root, first_steps| {
            PsoConfig { torso_root, first_steps, limb_steps: LimbSteps::InTurn, ..PsoConfig::default() }.max_step_dofs()
        };
        assert_eq!(sized(false, FirstSteps::Paper), 4);
        let whole = PsoConfig { torso_root: false, first_steps: FirstSteps::Paper, ..PsoConfig::default() };
        assert_eq!((whole.limb_steps, whole.max_step_dofs()), (LimbSteps::Whole, 6), "whole limbs: 6 DOFs a step");
        assert_eq!((sized(false, FirstSteps::Root), sized(false, FirstSteps::Both), sized(true, FirstSteps::Paper)), (6, 6, 6));
    }
}
