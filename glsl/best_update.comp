#version 450
// best_update: personal bests, the global best, the inertia counter and the stop flag, all on
// the GPU (CPU twin: `cpu::best_update`, same decisions: strict improvement, lowest index among
// equal bests). One workgroup for the whole swarm.
#include "common.glsl"
layout(local_size_x = BEST_WG_SIZE) in;

shared double s_fit[BEST_WG_SIZE];
shared uint s_idx[BEST_WG_SIZE];
shared uint s_improved;

void main() {
    if (swarm_stopped()) return;
    uint lid = gl_LocalInvocationID.x;
    uint P = params.n_particles;
    uint D = step.n_dofs;
    double bf = neg_inf();
    uint bi = 0xffffffffu;
    for (uint p = lid; p < P; p += BEST_WG_SIZE) {
        if (fit[p] > pbest_fit[p]) {
            pbest_fit[p] = fit[p];
            for (uint k = 0u; k < D; k++) pbest[p * D + k] = pos[p * D + k];
        }
        // Ascending p: a later particle wins only if strictly better (lowest index on ties).
        if (bi == 0xffffffffu || pbest_fit[p] > bf) {
            bf = pbest_fit[p];
            bi = p;
        }
    }
    s_fit[lid] = bf;
    s_idx[lid] = bi;
    // Every invocation's best candidate is in shared memory before the reduction.
    barrier();
    for (uint s = BEST_WG_SIZE / 2u; s > 0u; s >>= 1) {
        if (lid < s) {
            uint o = lid + s;
            bool take = s_idx[o] != 0xffffffffu &&
                (s_idx[lid] == 0xffffffffu || s_fit[o] > s_fit[lid] || (s_fit[o] == s_fit[lid] && s_idx[o] < s_idx[lid]));
            if (take) {
                s_fit[lid] = s_fit[o];
                s_idx[lid] = s_idx[o];
            }
        }
        // Each level of the tree reads the previous level's winners.
        barrier();
    }
    if (lid == 0u) {
        uint best = s_idx[0];
        bool improved = s_fit[0] > state.gbest_fit;
        if (improved) state.gbest_fit = s_fit[0];
        else state.k += 1u;
        state.iterations += 1u;
        state.best = best;
        state.stopped = (state.k >= step.stop_k || state.iterations >= params.max_iterations) ? 1u : 0u;
        s_improved = improved ? best + 1u : 0u;
    }
    // The decision is made before the new global best is copied.
    barrier();
    if (s_improved != 0u) {
        uint best = s_improved - 1u;
        for (uint k = lid; k < D; k += BEST_WG_SIZE) state.gbest[k] = pbest[best * D + k];
    }
}
