#version 450
// swarm_init: seeds every (particle, DOF) generator and scatters the swarm (CPU twin:
// `cpu::swarm_init`). One invocation per (particle, DOF). It runs in every iteration's command
// stream but works only in the iteration that starts a step of the table (`init_pending`).
#include "common.glsl"
#include "mt19937.glsl"
layout(local_size_x = WG_SIZE) in;

void main() {
    if (swarm_stopped() || state.init_pending == 0u) return;
    uint D = step.n_dofs;
    uint G = params.n_particles * D;
    uint g = gl_GlobalInvocationID.x;
    if (g >= G) return;
    uint p = g / D;
    uint k = g % D;
    mt_seed(g, G, stream_seed(step.seed, step.frame, step.index, p, k));
    float u = mt_unit(g, G);
    uint dof = step.dof_index[k];
    // Two starts: particles before alt_from around the estimate, the others around alt; the first
    // particle of each group exactly at its centre.
    bool second = p >= step.alt_from;
    float centre = second ? step.alt[dof] : state.estimate[dof];
    bool exact = p == 0u || p == step.alt_from;
    precise float x = exact ? centre : centre + (2.0 * u - 1.0) * step.spread[k];
    x = clamp(x, params.dof_lo[dof], params.dof_hi[dof]);
    pos[g] = x;
    vel[g] = 0.0;
    pbest[g] = x;
    if (k == 0u) {
        fit[p] = neg_inf();
        pbest_fit[p] = neg_inf();
    }
    if (p == 0u) state.gbest[k] = x;
    if (g == 0u) {
        state.gbest_fit = neg_inf();
        state.k = 0u;
        state.iterations = 0u;
        state.best = 0u;
    }
}
