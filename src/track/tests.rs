use super::first::hypotheses;
use super::*;
use crate::body::skeleton::t_pose;
use crate::body::{BodyDims, BodyModel};
use crate::camera::Camera;
use crate::cpu::CpuBackend;
use crate::synth::studio_rig;

/// A capture of `poses` seen by a small rig, in memory, with the ground truth's joints.
fn capture_of(poses: &[Pose], d: BodyDims, cams: &[Camera]) -> (Capture, Vec<[glam::Vec3; 21]>) {
    let render = CpuBackend::new(BodyModel::new(d, 2), cams, PsoConfig::default());
    let views = poses.iter().map(|p| render.render(p)).collect();
    let skel = Skeleton::new(d);
    (Capture::from_masks(cams.to_vec(), views), poses.iter().map(|p| skel.joints(p)).collect())
}

fn error_cm(r: &FrameResult, truth: &[glam::Vec3; 21]) -> f32 {
    let e: f32 = crate::body::skeleton::TABLE3_JOINTS.iter().map(|&j| glam::Vec3::from_array(r.joints[j]).distance(truth[j])).sum();
    100.0 * e / 16.0
}

/// A sudden jump between two frames (the right arm swung up by 100 degrees and the elbow bent,
/// beyond one frame's search) is noticed by the fitness drop and searched again, wider.
#[test]
fn a_frame_that_fits_much_worse_than_the_last_is_searched_again() {
    let d = BodyDims::default();
    let mut a = t_pose(&d);
    let (sg, el) =
        (crate::body::skeleton::dof_index("r_shoulder_gamma").unwrap(), crate::body::skeleton::dof_index("r_elbow_gamma").unwrap());
    a[sg] = 1.3;
    let mut b = a;
    b[sg] = 1.3 - 100f32.to_radians();
    b[el] = 1.5;
    let cams = studio_rig(6, 240, 192);
    let (capture, truth) = capture_of(&[a, a, b], d, &cams);
    let run = |recover_drop: f32| {
        let cfg = PsoConfig { fitness: crate::pso::fitness::FitnessKind::Dice, recover_drop, ..PsoConfig::default() };
        let model = BodyModel::new(d, 1);
        let mut cpu = CpuBackend::new(model.clone(), &cams, cfg);
        let mut t = Tracker { backend: &mut cpu, skeleton: model.skeleton.clone(), cfg, levels: 1 };
        t.track_from(&capture, Some(a), |_, _, _| {}).unwrap()
    };
    let (off, on) = (run(0.0), run(0.02));
    assert!(!off.frames.iter().any(|f| f.recovered));
    assert!(!on.frames[1].recovered, "a frame as good as the last is not searched again");
    assert!(on.frames[2].recovered, "fitness {} after {}", off.frames[2].fitness, off.frames[1].fitness);
    assert!(on.frames[2].fitness > off.frames[2].fitness);
    let (e_off, e_on) = (error_cm(&off.frames[2], &truth[2]), error_cm(&on.frames[2], &truth[2]));
    assert!(e_on < e_off, "recovered {e_on} cm, not recovered {e_off} cm");
}

#[test]
fn a_later_frame_starts_half_the_swarm_at_the_prediction_and_searches_as_far_as_it_moved() {
    let d = BodyDims::default();
    let cams = studio_rig(2, 64, 48);
    let model = BodyModel::new(d, 0);
    let before = t_pose(&d);
    let mut last = before;
    last[3] += 0.5; // torso_alpha moved by 0.5 rad in one frame
    last[10] += 0.2; // and a shoulder by 0.2
    for rebase in [false, true] {
        let cfg = PsoConfig { predict: true, motion_spread: 1.5, rebase, ..PsoConfig::default() };
        let mut cpu = CpuBackend::new(model.clone(), &cams, cfg);
        let t = Tracker { backend: &mut cpu, skeleton: model.skeleton.clone(), cfg, levels: 0 };
        let s = t.follow_search(&last, Some(&before));
        // Rebased, the trunk starts at the zero turn from the last pose's and moved by the
        // same 0.5 rad about the same axis (a lean from upright is the same in both).
        let trunk = if rebase { 0.0 } else { last[3] };
        assert!((s.start[3] - trunk).abs() < 1e-6 && s.start[10] == last[10], "rebase {rebase}: {:?}", &s.start[3..6]);
        let alt = s.alt.expect("a prediction");
        assert!((alt[3] - (trunk + 0.5)).abs() < 1e-5 && alt[4].abs() < 1e-6, "rebase {rebase}: {:?}", &alt[3..6]);
        assert!((alt[10] - (last[10] + 0.2)).abs() < 1e-6);
        assert!((s.spread[3] - 0.75).abs() < 1e-5, "1.5 times the motion");
        assert_eq!(s.spread[4], DOFS[4].spread, "a DOF that did not move keeps its spread");
        assert_eq!(s.basis == Basis::IDENTITY, !rebase);
        assert!(t.follow_search(&last, None).alt.is_none(), "no prediction from one frame");
    }
}

/// The first frame searches every start with every torso step asked for, each on its own
/// random streams, and keeps the best fit; one start with the paper's step is the single
/// search it always was.
#[test]
fn the_first_frame_keeps_the_best_fit_of_its_candidates() {
    let d = BodyDims::default();
    let cams = studio_rig(3, 64, 48);
    let mut pose = t_pose(&d);
    pose[3] = 1.2; // leaning far over: a start upright is not the only one worth trying
    let views = CpuBackend::new(BodyModel::new(d, 0), &cams, PsoConfig::default()).render(&pose);
    let cfg = PsoConfig {
        first_starts: 3,
        first_steps: crate::pso::FirstSteps::Both,
        first_passes: 2,
        particles: 4,
        max_iterations: 20,
        ..PsoConfig::default()
    };
    let model = BodyModel::new(d, 0);
    let mut cpu = CpuBackend::new(model.clone(), &cams, cfg);
    cpu.load_frame(&views).unwrap();
    let mut t = Tracker { backend: &mut cpu, skeleton: model.skeleton.clone(), cfg, levels: 0 };
    let search = t.initial_search(&cams, &views);
    let candidates = t.first_candidates(&search);
    assert_eq!(candidates.len(), 6, "3 starts times 2 torso steps");
    assert_eq!(candidates.iter().map(|c| c.torso_root).collect::<Vec<_>>(), [false, true, false, true, false, true]);
    let mut offsets: Vec<u32> = candidates.iter().map(|c| c.stream_offset).collect();
    offsets.sort_unstable();
    offsets.dedup();
    assert_eq!(offsets.len(), 6, "each candidate its own streams: {offsets:?}");
    assert_eq!((candidates[0].start, candidates[0].stream_offset), (search.start, 0));
    let fits: Vec<(Pose, f64)> = candidates.iter().map(|c| t.search_from_nothing(0, c).map(|(p, _, f)| (p, f)).unwrap()).collect();
    let best = fits.iter().max_by(|a, b| a.1.total_cmp(&b.1)).unwrap();
    let (p, _, f) = t.initialise(0, &search).unwrap();
    assert_eq!((p, f), *best);
    assert!(fits.iter().any(|x| x.1 < f), "the candidates differ: {:?}", fits.iter().map(|x| x.1).collect::<Vec<_>>());
}

/// A subject leaning far over at frame 0, then stepping a little and standing still for
/// `frames - 1` frames, seen by 3 small views.
fn window_scene(frames: usize) -> (BodyDims, Vec<Camera>, Capture) {
    let d = BodyDims::default();
    let cams = studio_rig(3, 64, 48);
    let mut a = t_pose(&d);
    a[3] = 1.0;
    let mut b = a;
    b[0] += 0.05;
    let poses: Vec<Pose> = std::iter::once(a).chain(std::iter::repeat(b).take(frames - 1)).collect();
    let (capture, _) = capture_of(&poses, d, &cams);
    (d, cams, capture)
}

/// Small first-frame searches (3 starts, one pass, 4 particles) with `first_keep` fits followed.
fn window_cfg(first_keep: u32) -> PsoConfig {
    PsoConfig { first_starts: 3, first_keep, first_passes: 1, passes: 1, particles: 4, max_iterations: 20, ..PsoConfig::default() }
}

/// Keeping two of the first frame's fits and following each through the first frames never
/// ends with a worse sum of fits over them than keeping the best one alone (which is the first
/// of the two), and counts the work of both.
#[test]
fn the_first_frames_keep_the_hypothesis_that_fits_them_best() {
    let (d, cams, capture) = window_scene(3);
    let run = |first_keep| {
        let cfg = window_cfg(first_keep);
        let model = BodyModel::new(d, 0);
        let mut cpu = CpuBackend::new(model.clone(), &cams, cfg);
        let mut t = Tracker { backend: &mut cpu, skeleton: model.skeleton.clone(), cfg, levels: 0 };
        t.track(&capture, |_, _, _| {}).unwrap()
    };
    let (one, two) = (run(1), run(2));
    let sum = |r: &TrackResult| r.frames.iter().map(|f| f.fitness).sum::<f64>();
    assert_eq!(two.frames.len(), 3);
    assert!(sum(&two) >= sum(&one), "{} < {}", sum(&two), sum(&one));
    // Each of the two hypotheses followed on its own: the kept run is the one that sums higher.
    let cfg = window_cfg(2);
    let model = BodyModel::new(d, 0);
    let mut cpu = CpuBackend::new(model.clone(), &cams, cfg);
    let mut t = Tracker { backend: &mut cpu, skeleton: model.skeleton.clone(), cfg, levels: 0 };
    let views: Vec<Vec<Bitmask>> = (0..3).map(|f| capture.views(f).unwrap().into_owned()).collect();
    t.backend.load_frame(&views[0]).unwrap();
    let search = t.initial_search(&cams, &views[0]);
    let (fits, _) = t.first_fits(0, &search).unwrap();
    let runs: Vec<Vec<f64>> = hypotheses(fits, 2)
        .into_iter()
        .map(|(pose, fitness)| {
            let mut run = Vec::new();
            for (f, v) in views.iter().enumerate() {
                run.push(t.frame_result(&capture, f, super::Views::Masks(v), &run, None, (f == 0).then_some((pose, 0, fitness))).unwrap());
            }
            run.iter().map(|r| r.fitness).collect()
        })
        .collect();
    assert!(runs.len() == 2 && runs[0] != runs[1], "two different hypotheses: {runs:?}");
    let best = runs.iter().max_by(|a, b| a.iter().sum::<f64>().total_cmp(&b.iter().sum::<f64>())).unwrap();
    assert_eq!(&two.frames.iter().map(|f| f.fitness).collect::<Vec<_>>(), best);
    for (f2, f1) in two.frames.iter().zip(&one.frames).skip(1) {
        assert!(f2.iterations > f1.iterations, "frame {}: both hypotheses' iterations", f2.frame);
    }
}

/// A run resumed inside the first frames' window (a checkpoint of its first two frames)
/// redoes the window and ends with the uninterrupted run's poses and iterations; resumed after
/// it, it keeps the frames done.
#[test]
fn a_run_resumed_inside_the_first_window_redoes_it() {
    let (d, cams, capture) = window_scene(5);
    let cfg = window_cfg(2);
    let model = BodyModel::new(d, 0);
    let run = |done: Vec<FrameResult>| {
        let mut cpu = CpuBackend::new(model.clone(), &cams, cfg);
        let mut t = Tracker { backend: &mut cpu, skeleton: model.skeleton.clone(), cfg, levels: 0 };
        t.track_resumed(&capture, None, done, |_, _, _| Ok(())).unwrap()
    };
    let same = |r: &TrackResult| r.frames.iter().map(|f| (f.pose, f.iterations, f.fitness)).collect::<Vec<_>>();
    let whole = run(Vec::new());
    assert_eq!(same(&run(whole.frames[..2].to_vec())), same(&whole), "resumed inside the window");
    assert_eq!(whole_window(&cfg, None, 5, whole.frames[..2].to_vec()).len(), 0);
    assert_eq!(whole_window(&cfg, None, 5, whole.frames[..4].to_vec()).len(), 4);
    assert_eq!(whole_window(&PsoConfig { first_keep: 1, ..cfg }, None, 5, whole.frames[..2].to_vec()).len(), 2);
    assert_eq!(same(&run(whole.frames[..4].to_vec())), same(&whole), "resumed after the window");
}

/// The fits followed are turned apart where the candidates allow: two near each other and one
/// turned round give the best and the turned one.
#[test]
fn the_hypotheses_followed_are_turned_apart() {
    let d = BodyDims::default();
    let beta = crate::body::skeleton::dof_index("torso_beta").unwrap();
    let at = |turn: f32| {
        let mut p = t_pose(&d);
        p[beta] = turn;
        p
    };
    let fits = vec![(at(0.0), 5.0), (at(0.2), 4.9), (at(3.1), 4.0), (at(3.0), 3.9)];
    let kept = hypotheses(fits.clone(), 2);
    assert_eq!(kept.iter().map(|f| f.1).collect::<Vec<_>>(), [5.0, 4.0]);
    // With no candidate left apart, the best left.
    assert_eq!(hypotheses(fits.clone(), 3).iter().map(|f| f.1).collect::<Vec<_>>(), [5.0, 4.0, 4.9]);
    assert_eq!(hypotheses(fits, 9).len(), 4);
}
