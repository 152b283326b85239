//! Marker sets: the TRC's markers under the names and in the order of a keypoint set that
//! Pose2Sim's OpenSim models use, so that its scaling and inverse kinematics find them.
//!
//! Orders are those Pose2Sim writes its TRC in (the pre-order of its skeleton trees, `skeletons.py`
//! of perfanalytics/pose2sim). A marker is one of our joints, or the midpoint of two where the
//! keypoint is defined as one (the mid-hip). Keypoints of the face and the feet have no joint in
//! our skeleton, and none is made up: those markers are left out and [`MarkerSet::missing`] names
//! them.

use crate::body::joints::{Source, HEAD_TOP, L, NECK, R};
use crate::body::skeleton::JOINT_NAMES;

pub use crate::body::joints::position;

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum MarkerSet {
    /// The tracker's own 21 joints under their own names.
    #[default]
    Native,
    /// AlphaPose's HALPE_26, Pose2Sim's default (`Model_Pose2Sim_Halpe26.osim`).
    Halpe26,
    /// OpenPose's BODY_25.
    Body25,
    /// COCO's 17 keypoints, as Pose2Sim extends them with a mid-hip and a neck
    /// (`Model_Pose2Sim_Coco17`).
    Coco17,
}

crate::choices::named_choices!(MarkerSet, "marker set", { Native => "native", Halpe26 => "halpe26", Body25 => "body25", Coco17 => "coco17" });

impl MarkerSet {
    /// The markers written, in the set's order, with where each comes from.
    pub fn markers(self) -> Vec<(&'static str, Source)> {
        use Source::{Joint, Mid};
        let legs_arms = |hip: (&'static str, Source)| {
            vec![
                hip,
                ("RHip", Joint(R[3])),
                ("RKnee", Joint(R[4])),
                ("RAnkle", Joint(R[5])),
                ("LHip", Joint(L[3])),
                ("LKnee", Joint(L[4])),
                ("LAnkle", Joint(L[5])),
            ]
        };
        let arms = [
            ("RShoulder", Joint(R[0])),
            ("RElbow", Joint(R[1])),
            ("RWrist", Joint(R[2])),
            ("LShoulder", Joint(L[0])),
            ("LElbow", Joint(L[1])),
            ("LWrist", Joint(L[2])),
        ];
        match self {
            MarkerSet::Native => JOINT_NAMES.iter().enumerate().map(|(j, n)| (*n, Joint(j))).collect(),
            MarkerSet::Halpe26 => {
                let mut v = legs_arms(("Hip", Mid(L[3], R[3])));
                // HALPE's Head is the top of the head.
                v.extend([("Neck", Joint(NECK)), ("Head", Joint(HEAD_TOP))]);
                v.extend(arms);
                v
            }
            MarkerSet::Body25 => {
                let mut v = legs_arms(("CHip", Mid(L[3], R[3])));
                v.push(("Neck", Joint(NECK)));
                v.extend(arms);
                v
            }
            MarkerSet::Coco17 => {
                let mut v = legs_arms(("Hip", Mid(L[3], R[3])));
                // COCO has no neck keypoint: Pose2Sim's is the shoulders' midpoint, so ours is too
                // (our own neck joint sits higher, and the model's Neck marker was placed for theirs).
                v.push(("Neck", Mid(L[0], R[0])));
                v.extend(arms);
                v
            }
        }
    }

    /// The set's markers that the tracker cannot give: no face, no feet in its skeleton.
    pub fn missing(self) -> &'static [&'static str] {
        match self {
            MarkerSet::Native => &[],
            MarkerSet::Halpe26 | MarkerSet::Body25 => &["RBigToe", "RSmallToe", "RHeel", "LBigToe", "LSmallToe", "LHeel", "Nose"],
            // COCO's eyes and ears are not among the markers of Pose2Sim's Coco17 model.
            MarkerSet::Coco17 => &["Nose"],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sets_name_their_joints_and_none_twice() {
        assert_eq!((JOINT_NAMES[NECK], JOINT_NAMES[HEAD_TOP]), ("neck", "head_top"));
        let names = ["shoulder", "elbow", "wrist", "hip", "knee", "ankle"];
        for k in 0..6 {
            assert_eq!((JOINT_NAMES[L[k]], JOINT_NAMES[R[k]]), (&*format!("l_{}", names[k]), &*format!("r_{}", names[k])));
        }
        for set in MarkerSet::ALL {
            let m = set.markers();
            let mut n: Vec<&str> = m.iter().map(|(n, _)| *n).chain(set.missing().iter().copied()).collect();
            let count = n.len();
            n.sort();
            n.dedup();
            assert_eq!(n.len(), count, "{set:?}: a marker named twice");
        }
        // HALPE_26 as Pose2Sim writes it: 22 markers, of which 7 (feet, nose) we cannot give.
        assert_eq!(MarkerSet::Halpe26.markers().len() + MarkerSet::Halpe26.missing().len(), 22);
        assert_eq!(MarkerSet::Body25.markers().len() + MarkerSet::Body25.missing().len(), 21);
        // COCO_17 in Pose2Sim's tree: 15 nodes (13 keypoints with a model marker, plus Hip and Neck).
        assert_eq!(MarkerSet::Coco17.markers().len() + MarkerSet::Coco17.missing().len(), 15);
        assert_eq!("halpe26".parse::<MarkerSet>(), Ok(MarkerSet::Halpe26));
    }
}
