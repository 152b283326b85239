#version 450
// fitness: one fitness per particle from its per-view counts (CPU twin: `cpu::fitness`,
// `FitnessKind::score`), in double like the CPU. One invocation per particle. A view whose observed silhouette is
// empty this frame (z = 0) adds nothing; each other view's term is times its weight. The
// keypoint terms subdivide wrote are summed in view order in float and added, weighted, as the
// CPU's `keypoint_sum` does.
#include "common.glsl"
layout(local_size_x = WG_SIZE) in;

void main() {
    if (swarm_stopped()) return;
    uint p = gl_GlobalInvocationID.x;
    if (p >= params.n_particles) return;
    double f = 0.0LF;
    precise float kp = 0.0;
    bool any_kp = false;
    for (uint v = 0u; v < params.n_views; v++) {
        uint pv = p * params.n_views + v;
        if (cameras[v].n_kp != 0u) {
            kp += kp_terms[pv];
            any_kp = true;
        }
        uvec2 c = counts[pv];
        if (cameras[v].z == 0u) continue;
        double and_ = double(c.x), m = double(c.y), z = double(cameras[v].z), t;
        if (params.fitness_kind == FITNESS_OVERLAP) t = and_ / z;
        else if (params.fitness_kind == FITNESS_DICE) t = 2.0LF * and_ / (z + m);
        else t = and_ / (z + m - and_);
        // A view cut by the image border counts less (`pso::fitness::view_weight`).
        f += t * double(cameras[v].weight);
    }
    if (any_kp) f += double(params.kp_weight) * double(kp);
    fit[p] = f;
}
