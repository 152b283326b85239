#version 450
// fitness: one fitness per particle from its per-view counts (CPU twin: `cpu::fitness`,
// `FitnessKind::score`), in double like the CPU. One workgroup per particle: each view's term in
// parallel (one load round instead of one per view), then summed in view order by one invocation,
// the CPU's order, so both backends add the same doubles the same way. A view whose observed
// silhouette is empty this frame (z = 0) adds nothing; each other view's term is times its weight.
// The keypoint terms subdivide wrote are summed in view order in float and added, weighted, as the
// CPU's `keypoint_sum` does.
#include "common.glsl"
layout(local_size_x = FITNESS_WG_SIZE) in;

// Per view its weighted term and keypoint term, 0 where it has none (adding 0 changes no sum).
shared double s_term[MAX_ENGINE_VIEWS];
shared float s_kp[MAX_ENGINE_VIEWS];
shared uint s_any_kp;

void main() {
    if (swarm_stopped()) return;
    uint p = gl_WorkGroupID.x;
    uint lid = gl_LocalInvocationID.x;
    uint V = params.n_views;
    if (lid == 0u) s_any_kp = 0u;
    // The flag is clear before any view sets it.
    barrier();
    for (uint v = lid; v < V; v += FITNESS_WG_SIZE) {
        uint pv = p * V + v;
        CameraGpu c = cameras[v];
        s_kp[v] = c.n_kp != 0u ? kp_terms[pv] : 0.0;
        if (c.n_kp != 0u) atomicOr(s_any_kp, 1u);
        double t = 0.0LF;
        if (c.z != 0u) {
            uvec2 n = counts[pv];
            double and_ = double(n.x), m = double(n.y), z = double(c.z);
            if (params.fitness_kind == FITNESS_OVERLAP) t = and_ / z;
            else if (params.fitness_kind == FITNESS_DICE) t = 2.0LF * and_ / (z + m);
            else t = and_ / (z + m - and_);
            // A view cut by the image border counts less (`pso::fitness::view_weight`).
            t *= double(c.weight);
        }
        s_term[v] = t;
    }
    // Every view's term is in before they are summed.
    barrier();
    if (lid != 0u) return;
    double f = 0.0LF;
    precise float kp = 0.0;
    for (uint v = 0u; v < V; v++) {
        kp += s_kp[v];
        f += s_term[v];
    }
    if (s_any_kp != 0u) f += double(params.kp_weight) * double(kp);
    fit[p] = f;
}
