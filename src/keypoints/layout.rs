//! The keypoint orders detectors write (`pose_keypoints_2d` holds x, y, confidence per keypoint in
//! this order), told apart by their length, and which of their keypoints are our joints.
//!
//! Indices are those of OpenPose's BODY_25, COCO's 17 (also the first 17 of COCO-WholeBody's 133,
//! Pose2Sim's default with RTMPose), AlphaPose's HALPE_26 and MediaPipe's BlazePose 33.

use crate::body::joints::{Source, HEAD_TOP, L, NECK, R};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layout {
    Body25,
    Coco17,
    Halpe26,
    MediaPipe33,
    CocoWholeBody133,
}

crate::choices::named_choices!(Layout, "keypoint layout", { Body25 => "BODY_25", Coco17 => "COCO_17", Halpe26 => "HALPE_26", MediaPipe33 => "MediaPipe-33", CocoWholeBody133 => "COCO_133" });

impl Layout {
    /// Keypoints per person.
    pub fn count(self) -> usize {
        match self {
            Layout::Body25 => 25,
            Layout::Coco17 => 17,
            Layout::Halpe26 => 26,
            Layout::MediaPipe33 => 33,
            Layout::CocoWholeBody133 => 133,
        }
    }

    /// The layout of a person with `n` keypoints.
    pub fn of_len(n: usize) -> Option<Layout> {
        Layout::ALL.into_iter().find(|l| l.count() == n)
    }

    /// The keypoints that are our joints: (index in the layout, name, what it is).
    pub fn slots(self) -> Vec<(usize, &'static str, Source)> {
        use Source::{Joint, Mid};
        // Left then right index of shoulder, elbow, wrist, hip, knee and ankle.
        let pairs: [(usize, usize); 6] = match self {
            Layout::Coco17 | Layout::Halpe26 | Layout::CocoWholeBody133 => [(5, 6), (7, 8), (9, 10), (11, 12), (13, 14), (15, 16)],
            Layout::Body25 => [(5, 2), (6, 3), (7, 4), (12, 9), (13, 10), (14, 11)],
            Layout::MediaPipe33 => [(11, 12), (13, 14), (15, 16), (23, 24), (25, 26), (27, 28)],
        };
        const NAMES: [[&str; 2]; 6] = [
            ["LShoulder", "RShoulder"],
            ["LElbow", "RElbow"],
            ["LWrist", "RWrist"],
            ["LHip", "RHip"],
            ["LKnee", "RKnee"],
            ["LAnkle", "RAnkle"],
        ];
        let mut v = Vec::new();
        for k in 0..6 {
            v.push((pairs[k].0, NAMES[k][0], Joint(L[k])));
            v.push((pairs[k].1, NAMES[k][1], Joint(R[k])));
        }
        match self {
            Layout::Halpe26 => v.extend([(17, "Head", Joint(HEAD_TOP)), (18, "Neck", Joint(NECK)), (19, "Hip", Mid(L[3], R[3]))]),
            Layout::Body25 => v.extend([(1, "Neck", Joint(NECK)), (8, "MidHip", Mid(L[3], R[3]))]),
            _ => {}
        }
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::skeleton::JOINT_NAMES;

    #[test]
    fn every_layout_maps_each_joint_once_inside_its_length() {
        for l in Layout::ALL {
            let s = l.slots();
            assert!(s.len() <= crate::shared::MAX_VIEW_KEYPOINTS, "{}", l.name());
            for (i, (idx, name, src)) in s.iter().enumerate() {
                assert!(*idx < l.count(), "{} {name}", l.name());
                assert!(s[i + 1..].iter().all(|o| o.0 != *idx && o.2 != *src), "{} {name} twice", l.name());
                if let Source::Joint(j) = src {
                    let ours = JOINT_NAMES[*j].replace('_', "").to_lowercase();
                    let theirs = name.to_lowercase();
                    // l_wrist <-> LWrist; head_top <-> Head; neck <-> Neck.
                    assert!(ours.starts_with(&theirs) || theirs.starts_with(&ours[..ours.len().min(4)]), "{name} -> {ours}");
                }
            }
        }
        assert_eq!(Layout::of_len(26), Some(Layout::Halpe26));
        assert_eq!(Layout::of_len(18), None);
        // OpenPose BODY_25: 4 is the right wrist, 12 the left hip.
        let b = Layout::Body25.slots();
        assert!(b.contains(&(4, "RWrist", Source::Joint(R[2]))) && b.contains(&(12, "LHip", Source::Joint(L[3]))));
    }
}
