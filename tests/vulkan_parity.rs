//! The GPU stages against their CPU twins, on whatever Vulkan device the machine has (lavapipe in
//! CI), with the Khronos validation layers on: any validation message fails the test.

use std::sync::Arc;
use vk_posetrack::backend::Backend;
use vk_posetrack::body::basis::Basis;
use vk_posetrack::body::skeleton::{t_pose, DOFS};
use vk_posetrack::body::{BodyDims, BodyModel, Pose};
use vk_posetrack::cpu::{fitness, raster, subdivide, CpuBackend};
use vk_posetrack::pso::swarm::StepJob;
use vk_posetrack::pso::{pass_steps, rng, LimbSteps, PsoConfig, STEPS};
use vk_posetrack::silhouette::Bitmask;
use vk_posetrack::synth::studio_rig;
use vk_posetrack::vulkan::backend::{inertia_table, step_params};
use vk_posetrack::vulkan::{Context, ContextOptions, Engine, EngineConfig, VulkanBackend};

fn context() -> Arc<Context> {
    Arc::new(Context::new(&ContextOptions { device: None, validation: true }).expect("a Vulkan device with the validation layers"))
}

/// Fails the test if the validation layers reported anything.
fn assert_no_validation_messages(ctx: &Context) {
    let m = ctx.take_validation_messages();
    assert!(m.is_empty(), "{} validation messages, the first: {}", m.len(), m[0]);
}

/// Poses around a walking stance: every DOF moved by up to a quarter of its spread on later
/// frames (deterministic, seeded).
fn poses(n: usize, seed: u32) -> Vec<Pose> {
    let base = t_pose(&BodyDims::default());
    let mut r = rng::stream(seed, 0, 0, 0, 0);
    (0..n)
        .map(|i| {
            let mut p = base;
            for (k, d) in DOFS.iter().enumerate() {
                let u = rng::unit(&mut r) * 2.0 - 1.0;
                // Arms down a little so that limbs overlap the trunk in some views.
                let centre = if k == 12 || k == 18 { 1.2 } else { p[k] };
                p[k] = (centre + u * d.spread * if i == 0 { 0.0 } else { 2.0 }).clamp(d.lo, d.hi);
            }
            p
        })
        .collect()
}

struct Setup {
    model: BodyModel,
    cpu: CpuBackend,
    observed: Vec<Bitmask>,
    cameras: Vec<vk_posetrack::camera::Camera>,
}

fn setup(views: usize, w: u32, h: u32, cfg: PsoConfig) -> Setup {
    let model = BodyModel::new(BodyDims::default(), 1);
    let cameras = studio_rig(views, w, h);
    let mut cpu = CpuBackend::new(model.clone(), &cameras, cfg);
    let observed = cpu.render(&poses(2, 99)[1]);
    cpu.load_frame(&observed).unwrap();
    Setup { model, cpu, observed, cameras }
}

/// An engine with host copies of its intermediate buffers; `raster_wg` varies between tests so
/// that the specialised workgroup sizes are all exercised.
fn engine(ctx: &Arc<Context>, s: &Setup, particles: usize, cfg: PsoConfig, raster_wg: u32) -> Engine {
    engine_projecting(ctx, s, particles, cfg, raster_wg, true)
}

/// `engine`, with raster projecting its own vertices (`projects`, the default) or raster_project
/// running before it.
fn engine_projecting(ctx: &Arc<Context>, s: &Setup, particles: usize, cfg: PsoConfig, raster_wg: u32, projects: bool) -> Engine {
    let cfg = PsoConfig { particles, ..cfg };
    let ecfg = EngineConfig {
        batch: 4,
        raster_wg,
        raster_projects: projects,
        band_words: None,
        // The queue of front faces on the largest workgroups only: both paths are tested.
        front_queue: raster_wg == 1024,
        readback: true,
    };
    let mut e = Engine::new(ctx.clone(), &s.model, &s.cameras, cfg, ecfg).unwrap();
    // lavapipe and the GPUs measured hold level 1's vertices beside a band in shared memory.
    assert_eq!(e.dims.raster_projects, projects, "raster projects its own vertices only where asked");
    e.load_frame(&s.observed).unwrap();
    e
}

#[test]
fn raster_is_bit_exact_on_the_same_snapped_vertices() {
    let ctx = context();
    let cfg = PsoConfig::default();
    let s = setup(3, 200, 160, cfg);
    let all = snapped_vertices(&s, &poses(6, 7));
    // raster reading them from `snapped` as raster_project leaves them, too.
    let mut two_stage = engine_projecting(&ctx, &s, 6, cfg, 128, false);
    assert_raster_matches(&mut two_stage, &s, &all, "read from snapped");
    let mut e = engine(&ctx, &s, 6, cfg, 1024);
    let counts = assert_raster_matches(&mut e, &s, &all, "as projected");
    assert!(counts.iter().all(|c| c.model > 200), "the poses cover pixels in every view: {counts:?}");

    // The same vertices blown up 150 times about the image centre: triangles of thousands of
    // pixels, which take the 64-bit path, clipped to the image.
    let counts = assert_raster_matches(&mut e, &s, &blown_up(&all, [100, 80], 150), "blown up 150 times");
    assert!(counts.iter().any(|c| c.model > 10_000), "big triangles cover most of a view: {counts:?}");
    assert_no_validation_messages(&ctx);
}

#[test]
fn raster_is_bit_exact_when_a_silhouette_spans_several_bands() {
    // Views of 1024 x 1024 and silhouettes blown up to cover most of them: each box holds more
    // words than a band, so the workgroup fills it a band at a time.
    let ctx = context();
    let cfg = PsoConfig::default();
    let s = setup(2, 1024, 1024, cfg);
    let mut e = engine(&ctx, &s, 3, cfg, 256);
    // Twice as large: boxes of several bands, faces small enough for lavapipe's loop budget
    // (glsl/raster.comp, before span_edge32).
    let big = blown_up(&snapped_vertices(&s, &poses(3, 11)), [512, 512], 2);
    let box_words = |vs: &[[i32; 2]]| {
        let (mut lo, mut hi) = ([i32::MAX; 2], [i32::MIN; 2]);
        for v in vs.iter().filter(|v| v[0] != i32::MIN) {
            lo = [lo[0].min(v[0]), lo[1].min(v[1])];
            hi = [hi[0].max(v[0]), hi[1].max(v[1])];
        }
        let px = |x: i32| (x / 16).clamp(0, 1023) as u32;
        ((px(hi[0]) / 32) - (px(lo[0]) / 32) + 1) * (px(hi[1]) - px(lo[1]) + 1)
    };
    let most = big.chunks(s.model.num_refined_vertices()).map(box_words).max().unwrap();
    assert!(most > e.dims.band_words, "a box of {most} words, against bands of {}", e.dims.band_words);
    assert_raster_matches(&mut e, &s, &big, "blown up twice");
    assert_no_validation_messages(&ctx);
}

#[test]
fn raster_is_bit_exact_on_jittered_and_grid_aligned_triangles_of_many_sizes() {
    // A span's ends come from a float quotient that one exact test corrects (glsl/raster.comp,
    // span_edge32). Here the silhouettes are blown up 1 to 12 times (triangles from under a pixel
    // to hundreds across), their vertices jittered by a few sixteenths of a pixel (slivers, ends
    // near pixel centres) or put exactly on pixel centres and corners (edges through centres,
    // horizontal and vertical edges: the fill rule's ties).
    let ctx = context();
    let cfg = PsoConfig::default();
    let s = setup(2, 1024, 1024, cfg);
    let mut e = engine(&ctx, &s, 3, cfg, 64);
    let all = snapped_vertices(&s, &poses(3, 23));
    let mut r = rng::stream(5, 0, 0, 0, 0);
    let mut jitter = |v: i32| v + (rng::unit(&mut r) * 31.0) as i32 - 15;
    let on_grid = |v: i32, offset: i32| v.div_euclid(16) * 16 + offset;
    let variants: Vec<(&str, Vec<[i32; 2]>)> = vec![
        ("jittered", all.iter().map(|v| if v[0] == i32::MIN { *v } else { [jitter(v[0]), jitter(v[1])] }).collect()),
        (
            "on pixel centres, 3 times",
            blown_up(&all, [512, 512], 3).iter().map(|v| if v[0] == i32::MIN { *v } else { v.map(|c| on_grid(c, 8)) }).collect(),
        ),
        (
            "jittered, 6 times",
            blown_up(&all, [512, 512], 6).iter().map(|v| if v[0] == i32::MIN { *v } else { [jitter(v[0]), jitter(v[1])] }).collect(),
        ),
        (
            "on pixel corners, 12 times",
            blown_up(&all, [512, 512], 12).iter().map(|v| if v[0] == i32::MIN { *v } else { v.map(|c| on_grid(c, 0)) }).collect(),
        ),
    ];
    for (what, vs) in &variants {
        let counts = assert_raster_matches(&mut e, &s, vs, what);
        assert!(counts.iter().all(|c| c.model > 100), "{what}: every view covers pixels: {counts:?}");
    }
    assert_no_validation_messages(&ctx);
}

/// Every pose's refined vertices as the CPU twins project and snap them into every view
/// (`i32::MIN` where unprojected), laid out as `Engine::raster_snapped` takes them.
fn snapped_vertices(s: &Setup, ps: &[Pose]) -> Vec<[i32; 2]> {
    let (mut cage, mut refined, mut snapped) = (Vec::new(), Vec::new(), Vec::new());
    let mut all = Vec::new();
    for p in ps {
        subdivide::subdivide(&s.model, p, glam::Mat3::IDENTITY, &mut cage, &mut refined);
        for cam in &s.cpu.cameras {
            raster::project(cam, &refined, &mut snapped);
            all.extend(snapped.iter().map(|v| v.unwrap_or([i32::MIN; 2])));
        }
    }
    all
}

/// Rasterises `vs` on the device and on the CPU; fails unless the counts and every bitmask word
/// agree. Returns the counts.
fn assert_raster_matches(e: &mut Engine, s: &Setup, vs: &[[i32; 2]], what: &str) -> Vec<vk_posetrack::pso::fitness::Counts> {
    let (want_counts, want_masks) = cpu_raster(s, vs);
    let (counts, masks) = e.raster_snapped(vs).unwrap();
    assert_eq!(counts, want_counts, "{what}");
    let masks = masks.unwrap();
    let differ = masks.iter().zip(&want_masks).filter(|(a, b)| a != b).count();
    assert_eq!(differ, 0, "{what}: {differ} of {} mask words differ", masks.len());
    counts
}

/// Snapped vertices (`i32::MIN` where unprojected) scaled by `k` about pixel `centre`.
fn blown_up(all: &[[i32; 2]], centre: [i32; 2], k: i32) -> Vec<[i32; 2]> {
    let (cx, cy) = (centre[0] * 16, centre[1] * 16);
    all.iter().map(|v| if v[0] == i32::MIN { *v } else { [cx + (v[0] - cx) * k, cy + (v[1] - cy) * k] }).collect()
}

/// The CPU rasteriser's counts and bitmasks for snapped vertices laid out as `raster_snapped`
/// takes them (particle, then view, then vertex).
fn cpu_raster(s: &Setup, all: &[[i32; 2]]) -> (Vec<vk_posetrack::pso::fitness::Counts>, Vec<u32>) {
    let nr = s.model.num_refined_vertices();
    let (mut counts, mut masks) = (Vec::new(), Vec::new());
    for (i, chunk) in all.chunks(nr).enumerate() {
        let obs = &s.observed[i % s.observed.len()];
        let snapped: Vec<raster::Snapped> = chunk.iter().map(|v| (v[0] != i32::MIN).then_some(*v)).collect();
        let mut m = Bitmask::new(obs.width, obs.height);
        raster::raster_snapped(&snapped, &s.model.triangles, &mut m);
        counts.push(fitness::fitness_counts(&m, obs));
        masks.extend_from_slice(&m.words);
    }
    (counts, masks)
}

#[test]
fn fk_subdivision_projection_and_counts_match_the_cpu() {
    surface_and_counts_match_the_cpu(true);
}

#[test]
fn with_raster_project_before_raster_the_surface_and_counts_match_the_cpu() {
    surface_and_counts_match_the_cpu(false);
}

/// subdivide's cage and refined vertices, the snapped vertices (raster's own, or raster_project's
/// where `projects` is false) and the counts of the whole GPU chain against the CPU twins.
fn surface_and_counts_match_the_cpu(projects: bool) {
    let ctx = context();
    let cfg = PsoConfig::default();
    let s = setup(4, 240, 192, cfg);
    let ps = poses(8, 3);
    let mut e = engine_projecting(&ctx, &s, ps.len(), cfg, 64, projects);
    let got = e.evaluate(&ps).unwrap();
    let im = e.intermediates().unwrap();
    let (nc, nr, v) = (s.model.cage.local.len(), s.model.num_refined_vertices(), s.cameras.len());
    let (mut cage, mut refined, mut snapped) = (Vec::new(), Vec::new(), Vec::new());
    let (mut max_cage, mut max_refined, mut snap_diff, mut snap_far) = (0f32, 0f32, 0usize, 0usize);
    for (i, p) in ps.iter().enumerate() {
        subdivide::subdivide(&s.model, p, glam::Mat3::IDENTITY, &mut cage, &mut refined);
        for (k, c) in cage.iter().enumerate() {
            let g = im.cage[i * nc + k];
            max_cage = max_cage.max((glam::Vec3::new(g[0], g[1], g[2]) - *c).length());
        }
        for (k, r) in refined.iter().enumerate() {
            let g = im.refined[i * nr + k];
            max_refined = max_refined.max((glam::Vec3::new(g[0], g[1], g[2]) - *r).length());
        }
        // Projection on the GPU's own refined vertices, so that only the projection differs.
        let gpu_refined: Vec<glam::Vec3> = im.refined[i * nr..(i + 1) * nr].iter().map(|g| glam::Vec3::new(g[0], g[1], g[2])).collect();
        for (view, cam) in s.cpu.cameras.iter().enumerate() {
            raster::project(cam, &gpu_refined, &mut snapped);
            for (k, sv) in snapped.iter().enumerate() {
                let g = im.snapped[(i * v + view) * nr + k];
                let want = sv.unwrap_or([i32::MIN; 2]);
                if g != want {
                    snap_diff += 1;
                    if (g[0] - want[0]).abs() > 1 || (g[1] - want[1]).abs() > 1 {
                        snap_far += 1;
                    }
                }
            }
        }
        // Counts of the full GPU chain against the CPU's for the same pose: FK and projection
        // rounding can move a boundary pixel or two.
        let want = s.cpu.counts(p);
        for (g, w) in got.counts[i].iter().zip(&want) {
            let tol = 2 + w.model / 500;
            assert!(g.and.abs_diff(w.and) <= tol && g.model.abs_diff(w.model) <= tol, "pose {i}: GPU {g:?}, CPU {w:?}");
        }
        let cpu_fit = cfg.fitness.score(&want, &s.observed.iter().map(|m| m.count() as u32).collect::<Vec<_>>());
        assert!((got.fitness[i] - cpu_fit).abs() < 2e-3 * v as f64, "pose {i}: {} vs {cpu_fit}", got.fitness[i]);
    }
    // f32 forward kinematics over a chain of at most 6 joints, 1 to 2 m from the origin: a few
    // ulps of 2 m (2.4e-7 each) per joint. 10 um is 30 times below one snap step at the subject
    // (1/16 px at 4.5 m and f = 267 px is 1 mm).
    assert!(max_cage < 1e-5, "cage differs by {max_cage} m");
    assert!(max_refined < 1e-5, "refined vertices differ by {max_refined} m");
    // GPU division is within 2.5 ulp, not correctly rounded: a snapped coordinate that lands on a
    // rounding boundary may move by one step (1/16 px), never more.
    assert_eq!(snap_far, 0, "{snap_far} snapped vertices differ by more than one step");
    assert!(snap_diff * 1000 <= ps.len() * v * nr, "{snap_diff} snapped vertices differ");
    assert_no_validation_messages(&ctx);
}

/// Words of generator `g` of `G` in the GPU's interleaved MT19937 state: the next `n` outputs.
fn next_outputs(state: &[u32], g: usize, gens: usize, n: usize) -> Vec<u32> {
    let mut mt: Vec<u32> = (0..624).map(|i| state[i * gens + g]).collect();
    let mut i = state[624 * gens + g] as usize;
    (0..n)
        .map(|_| {
            let (j, m) = ((i + 1) % 624, (i + 397) % 624);
            let y = (mt[i] & 0x8000_0000) | (mt[j] & 0x7fff_ffff);
            let mut v = mt[m] ^ (y >> 1) ^ ((y & 1) * 0x9908_b0df);
            mt[i] = v;
            i = j;
            v ^= v >> 11;
            v ^= (v << 7) & 0x9d2c_5680;
            v ^= (v << 15) & 0xefc6_0000;
            v ^ (v >> 18)
        })
        .collect()
}

#[test]
fn rng_streams_initial_swarm_and_position_update_are_bit_exact() {
    let ctx = context();
    let cfg = PsoConfig { particles: 12, seed: 5, ..PsoConfig::default() };
    let s = setup(2, 96, 80, cfg);
    let mut e = engine(&ctx, &s, cfg.particles, cfg, 256);
    let st = &STEPS[7];
    let job = StepJob {
        frame: 3,
        step: 7,
        dofs: st.dofs.clone(),
        estimate: poses(1, 1)[0],
        spread: st.dofs.iter().map(|&d| DOFS[d].spread).collect(),
        x0: cfg.x_later,
        // A second start, so that both groups of the swarm are compared.
        alt: Some(poses(2, 3)[1]),
        basis: glam::Mat3::IDENTITY,
        beside: false,
        carry: false,
    };
    let (w, stop_k) = inertia_table(&cfg, job.x0);
    let mut step = step_params(&cfg, &job);
    step.stop_k = stop_k;
    e.set_steps(&[step], &[w], &job.estimate).unwrap();
    e.init_only().unwrap();
    // The first iteration of a table initialises its first step: swarm_init, one evaluation.
    let (_, state) = e.profile_iteration().unwrap();
    let cpu = vk_posetrack::cpu::swarm_init::swarm_init(&cfg, job.clone());
    // Particle 0 sits at the estimate; the global best after one evaluation is some particle's start.
    let d = job.dofs.len();
    let gbest = &state.gbest[..d];
    assert!((0..cfg.particles).any(|p| cpu.pos[p * d..(p + 1) * d] == *gbest), "GPU gbest {gbest:?} is no CPU start position");
    // swarm_init placed every particle exactly where the CPU twin does.
    let [pos, vel, pbest] = e.read_swarm(d).unwrap();
    assert_eq!(pos, cpu.pos, "initial positions");
    let (a, alt) = (job.alt_from(cfg.particles), job.alt.unwrap());
    let at_alt: Vec<f32> = job.dofs.iter().map(|&k| alt[k]).collect();
    assert_eq!(pos[a * d..(a + 1) * d], at_alt[..], "the second group's first particle sits at the second start");
    assert!(vel.iter().all(|&v| v == 0.0) && pbest == pos);

    // The state after one draw per stream: the following 700 outputs (past a twist) equal rand_mt's.
    let gens = cfg.particles * d;
    let state_words = e.read_rng().unwrap();
    for g in [0, 1, gens / 2, gens - 1] {
        let (p, k) = (g / d, g % d);
        let mut r = rng::stream(cfg.seed, job.frame, job.step, p as u32, k as u32);
        r.next_u32();
        let want: Vec<u32> = (0..700).map(|_| r.next_u32()).collect();
        assert_eq!(next_outputs(&state_words, g, gens, 700), want, "generator {g}");
    }

    // position_update on the same inputs: the CPU twin, given the GPU's swarm after init (bests,
    // inertia counter), moves every particle to the same bits.
    let mut twin = cpu.clone();
    twin.pbest = pbest;
    twin.gbest = gbest.to_vec();
    // The first evaluation always improves on nothing, so x is still x0. The CPU streams have
    // made swarm_init's one draw, as the GPU's have.
    assert_eq!(state.k, 0);
    vk_posetrack::cpu::position_update::position_update(&cfg, &mut twin);
    e.profile_iteration().unwrap();
    let [pos1, vel1, _] = e.read_swarm(d).unwrap();
    assert_eq!(pos1, twin.pos, "positions after one position_update");
    assert_eq!(vel1, twin.vel, "velocities after one position_update");
    assert_no_validation_messages(&ctx);
}

#[test]
fn one_pso_step_reaches_the_same_best_on_both_backends() {
    let ctx = context();
    let cfg = PsoConfig { particles: 16, ..PsoConfig::default() };
    let s = setup(4, 160, 128, cfg);
    let mut start = poses(2, 99)[1];
    // The left upper arm starts off by a few degrees; the step must find it again.
    let st = &STEPS[3];
    for &dof in &st.dofs {
        start[dof] += 0.1;
    }
    let job = StepJob {
        frame: 1,
        step: 3,
        dofs: st.dofs.clone(),
        estimate: start,
        spread: st.dofs.iter().map(|&d| DOFS[d].spread).collect(),
        x0: cfg.x_later,
        alt: None,
        basis: glam::Mat3::IDENTITY,
        beside: false,
        carry: false,
    };
    let mut cpu = CpuBackend::new(s.model.clone(), &s.cameras, cfg);
    cpu.load_frame(&s.observed).unwrap();
    let c = cpu.run_step(job.clone()).unwrap();
    let ecfg = EngineConfig { batch: 4, raster_wg: 512, raster_projects: true, band_words: None, front_queue: false, readback: false };
    let mut gpu = VulkanBackend::with_context(ctx.clone(), &s.model, &s.cameras, cfg, ecfg).unwrap();
    gpu.load_frame(&s.observed).unwrap();
    let g = gpu.run_step(job.clone()).unwrap();
    let start_fit = cpu.score(&start).unwrap();
    let top = 4.0; // four views, each at most 1
    assert!(c.fitness > start_fit && g.fitness > start_fit, "both improve on the start: {start_fit}, cpu {}, gpu {}", c.fitness, g.fitness);
    // The GPU's own score of its best agrees with the CPU's score of it.
    let g_on_cpu = cpu.score(&g.best).unwrap();
    assert!((g_on_cpu - g.fitness).abs() < 2e-3 * top, "{g_on_cpu} vs {}", g.fitness);
    // Within 1% of the best possible on the fitness, both.
    assert!((c.fitness - g.fitness).abs() < 0.01 * top, "cpu {} gpu {}", c.fitness, g.fitness);
    // The same best, DOF by DOF (on lavapipe the two runs are identical to the bit; elsewhere a
    // boundary pixel may tip a near tie, so the check allows a small difference).
    for &dof in &st.dofs {
        assert!((g.best[dof] - c.best[dof]).abs() < 0.05, "{}: cpu {} gpu {}", DOFS[dof].name, c.best[dof], g.best[dof]);
    }
    assert!(g.iterations >= 21, "the schedule runs at least 21 evaluations from x = 2");
    assert_no_validation_messages(&ctx);
}

#[test]
fn a_whole_frame_on_the_device_ends_where_the_cpu_ends() {
    whole_frame_parity(false, false);
}

/// The same with the torso step moving the root too, 6 DOFs (`--torso-root`).
#[test]
fn a_whole_frame_with_the_root_in_the_torso_step_ends_where_the_cpu_ends() {
    whole_frame_parity(true, false);
}

/// The same with both torso steps carrying the limbs (`--carry all`): the shoulders' and hips'
/// angles set by carry.glsl in every particle and at the step's end, as `body::carry` sets them.
#[test]
fn a_whole_frame_with_the_limbs_carried_ends_where_the_cpu_ends() {
    whole_frame_parity(true, true);
}

/// Two passes of a frame's steps, chained on the device (each step from the best of the one
/// before, no read-back between them) against the CPU backend running them one by one.
fn whole_frame_parity(torso_root: bool, carry: bool) {
    let ctx = context();
    let cfg = PsoConfig { particles: 8, torso_root, ..PsoConfig::default() };
    let steps = pass_steps(torso_root, LimbSteps::InTurn);
    let s = setup(3, 120, 96, cfg);
    let mut start = poses(2, 99)[1];
    for (k, d) in DOFS.iter().enumerate() {
        start[k] = (start[k] + 0.3 * d.spread).clamp(d.lo, d.hi);
    }
    // The trunk searched as a turn from another pose's (`body::basis`), so that both backends
    // turn the root by the same basis.
    let basis = Basis::at(&poses(3, 5)[1]);
    assert_ne!(basis, Basis::IDENTITY);
    let start = basis.rebase(&start);
    let jobs: Vec<StepJob> = steps
        .iter()
        .cycle()
        .take(2 * steps.len())
        .enumerate()
        .map(|(k, st)| StepJob {
            frame: 2,
            step: k as u32,
            dofs: st.dofs.clone(),
            estimate: start,
            spread: st.dofs.iter().map(|&d| DOFS[d].spread).collect(),
            x0: if k < steps.len() { cfg.x_first } else { cfg.x_later },
            alt: (k < steps.len()).then(|| basis.rebase(&poses(3, 5)[2])),
            basis: basis.rot,
            beside: false,
            carry: carry && k % steps.len() == 1,
        })
        .collect();
    let mut cpu = CpuBackend::new(s.model.clone(), &s.cameras, cfg);
    cpu.load_frame(&s.observed).unwrap();
    let (c, c_iter) = cpu.run_steps(jobs.clone()).unwrap();
    if carry {
        // The carry moved the limbs: the shoulders' angles left the start before their own step.
        let (mut first_torso, mut cpu2) = (jobs[1].clone(), CpuBackend::new(s.model.clone(), &s.cameras, cfg));
        cpu2.load_frame(&s.observed).unwrap();
        first_torso.estimate = cpu2.run_step(jobs[0].clone()).unwrap().best;
        let after = cpu2.run_step(first_torso.clone()).unwrap().best;
        let shoulder = vk_posetrack::body::skeleton::dof_index("l_shoulder_gamma").unwrap();
        assert_ne!(after[shoulder], first_torso.estimate[shoulder], "the torso step carried the arm");
    }
    // A batch of 4 iterations per submission: steps start and end inside submissions. Bands of
    // 128 words: each silhouette's box is filled a few bands at a time.
    let ecfg = EngineConfig { batch: 4, raster_wg: 256, raster_projects: true, band_words: Some(128), front_queue: true, readback: false };
    let mut gpu = VulkanBackend::with_context(ctx.clone(), &s.model, &s.cameras, cfg, ecfg).unwrap();
    gpu.load_frame(&s.observed).unwrap();
    let (g, g_iter) = gpu.run_steps(jobs.clone()).unwrap();
    assert!(c_iter >= 2 * steps.len() as u32 * 21, "every step runs its schedule: {c_iter} evaluations");
    // On lavapipe the two are identical to the bit (779 evaluations each, 2026-12-16); a GPU may
    // tip a near tie on a boundary pixel, so there the check leaves a little room.
    // The carry's asin and atan2 are GLSL's built-ins against the CPU's libm: the same to a few
    // ulps, not to the bit, so a carried frame is held to the tolerance below.
    if gpu.engine.ctx.info.kind == "CPU" && !carry {
        assert_eq!((g, g_iter), (c, c_iter), "lavapipe follows the CPU to the bit");
    }
    let worst = (0..DOFS.len()).map(|k| (g[k] - c[k]).abs()).fold(0.0f32, f32::max);
    assert!(worst < 0.05, "largest DOF difference {worst}: cpu {c:?} gpu {g:?}");
    assert!(g_iter.abs_diff(c_iter) * 20 <= c_iter, "evaluations: cpu {c_iter}, gpu {g_iter}");
    let (fc, fg) = (cpu.score(&c).unwrap(), cpu.score(&g).unwrap());
    assert!(
        fc > cpu.score(&start).unwrap() && (fc - fg).abs() < 0.01 * 3.0,
        "fitness: start {}, cpu {fc}, gpu {fg}",
        cpu.score(&start).unwrap()
    );
    // The same table twice: the device's table state starts afresh each time.
    let (g2, g2_iter) = gpu.run_steps(jobs).unwrap();
    assert_eq!((g2, g2_iter), (g, g_iter));
    assert_no_validation_messages(&ctx);
}

#[test]
fn a_view_without_the_subject_adds_nothing_on_both_backends() {
    let ctx = context();
    let cfg = PsoConfig::default();
    let s = setup(3, 120, 96, cfg);
    let mut observed = s.observed.clone();
    observed[1] = Bitmask::new(observed[1].width, observed[1].height);
    let ps = poses(4, 21);
    let mut e = engine(&ctx, &s, ps.len(), cfg, 256);
    e.load_frame(&observed).unwrap();
    let got = e.evaluate(&ps).unwrap();
    let mut cpu = CpuBackend::new(s.model.clone(), &s.cameras, cfg);
    cpu.load_frame(&observed).unwrap();
    let mut two = CpuBackend::new(s.model.clone(), &[s.cameras[0].clone(), s.cameras[2].clone()], cfg);
    two.load_frame(&[observed[0].clone(), observed[2].clone()]).unwrap();
    for (i, p) in ps.iter().enumerate() {
        let (g, c) = (got.fitness[i], cpu.score(p).unwrap());
        assert!(g.is_finite() && (g - c).abs() < 2e-3 * 2.0, "pose {i}: gpu {g}, cpu {c}");
        // The empty view counts for nothing: the same as a rig without it.
        assert_eq!(c, two.score(p).unwrap(), "pose {i}");
    }
    assert_no_validation_messages(&ctx);
}

/// The keypoint term on the GPU (inside subdivide, summed by fitness) against `cpu::keypoints`:
/// keypoints of a pose with a detector's faults, scored for poses around it on both backends.
#[test]
fn keypoint_term_matches_its_cpu_twin() {
    use vk_posetrack::synth::keypoints::{detect, KeypointNoise};
    let ctx = context();
    let cfg = PsoConfig { keypoint_weight: 2.0, ..PsoConfig::default() };
    let mut s = setup(3, 200, 160, cfg);
    let truth = poses(2, 99)[1];
    let joints = s.model.skeleton.joints(&truth);
    let faults = KeypointNoise { sigma_px: 2.0, outliers: 0.1, swaps: 0.3 };
    let mut kp: Vec<_> = s
        .cameras
        .iter()
        .enumerate()
        .map(|(v, c)| vk_posetrack::keypoints::read::person(&detect(c, &joints, faults, v as u32)).unwrap().1)
        .collect();
    // One view without keypoints, one with a left/right pair (the test's swaps) and a mid-hip.
    kp[2] = Default::default();
    assert!(kp[0].points.iter().any(|p| p.a != p.b) && kp[0].points.iter().any(|p| p.mirror != 0));
    let ps = poses(12, 5);
    let without = s.cpu.evaluate(&ps);
    s.cpu.load_keypoints(&kp).unwrap();
    let want = s.cpu.evaluate(&ps);
    let mut e = engine(&ctx, &s, ps.len(), cfg, 256);
    e.load_keypoints(&kp).unwrap();
    let got = e.evaluate(&ps).unwrap().fitness;
    let mut moved = 0.0f64;
    for i in 0..ps.len() {
        moved = moved.max(want[i] - without[i]);
        assert!((got[i] - want[i]).abs() < 2e-3 * 3.0, "pose {i}: GPU {} CPU {}", got[i], want[i]);
    }
    // The term counts: at most 2 views x weight 2 added, and well above nothing.
    assert!(moved > 0.3 && moved <= 4.0 + 1e-9, "the keypoints add {moved}");
    // Loading none turns it off again on both.
    e.load_keypoints(&[]).unwrap();
    let off = e.evaluate(&ps).unwrap().fitness;
    for i in 0..ps.len() {
        assert!((off[i] - without[i]).abs() < 2e-3 * 3.0, "pose {i}: {} vs {}", off[i], without[i]);
        // The keypoint part alone (the silhouettes' part cancels on each side) agrees closely:
        // the joints differ by float rounding only.
        let (g, c) = (got[i] - off[i], want[i] - without[i]);
        assert!((g - c).abs() < 1e-4, "pose {i}: keypoint part GPU {g} CPU {c}");
    }
    // The wrong number of views is refused.
    assert!(e.load_keypoints(&kp[..2]).is_err());
    assert_no_validation_messages(&ctx);
}

/// A silhouette cut by the image border counts half in the fitness, on both backends alike.
#[test]
fn a_view_cut_by_the_border_counts_half_on_both() {
    let ctx = context();
    let cfg = PsoConfig::default();
    let mut s = setup(3, 200, 160, cfg);
    let ps = poses(6, 7);
    let whole = s.cpu.evaluate(&ps);
    // A strip along view 1's left edge: its silhouette now touches the border.
    for y in 40..120 {
        s.observed[1].set_span(y, 0, 3);
    }
    assert!(s.observed[1].touches_border() && !s.observed[0].touches_border());
    s.cpu.load_frame(&s.observed).unwrap();
    let counts: Vec<_> = ps.iter().map(|p| s.cpu.counts(p)).collect();
    let z: Vec<u32> = s.observed.iter().map(|m| m.count() as u32).collect();
    let want = s.cpu.evaluate(&ps);
    let mut e = engine(&ctx, &s, ps.len(), cfg, 512);
    let got = e.evaluate(&ps).unwrap().fitness;
    for i in 0..ps.len() {
        let t: Vec<f64> = (0..3).map(|v| cfg.fitness.term(counts[i][v], z[v])).collect();
        assert!((want[i] - (t[0] + 0.5 * t[1] + t[2])).abs() < 1e-12, "pose {i}: view 1 at half weight");
        assert!((got[i] - want[i]).abs() < 2e-3 * 3.0, "pose {i}: GPU {} CPU {}", got[i], want[i]);
        assert!(want[i] < whole[i], "pose {i}: the cut view counts less");
    }
    assert_no_validation_messages(&ctx);
}
