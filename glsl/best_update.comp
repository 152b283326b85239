#version 450
// best_update: personal bests, the global best, the inertia counter and the stop decision, all
// on the GPU (CPU twin: `cpu::best_update`, same decisions: strict improvement, lowest index
// among equal bests). One workgroup for the whole swarm. When the step stops it also moves the
// frame's table on: its best goes into the running estimate, and the next iteration starts the
// next step (`pso::hierarchy`'s chaining, which the CPU backend does on the host).
#include "common.glsl"
#include "trig.glsl"
#include "rotation.glsl"
#include "carry.glsl"
layout(local_size_x = BEST_WG_SIZE) in;

shared double s_fit[BEST_WG_SIZE];
shared uint s_idx[BEST_WG_SIZE];
shared uint s_improved;
shared uint s_stop;

void main() {
    if (swarm_stopped()) return;
    uint lid = gl_LocalInvocationID.x;
    uint P = params.n_particles;
    // The step is read before anything below moves the slot on.
    uint slot = state.slot;
    uint D = steps[slot].n_dofs;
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
        state.init_pending = 0u;
        s_stop = (state.k >= steps[slot].stop_k || state.iterations >= params.max_iterations) ? 1u : 0u;
        s_improved = improved ? best + 1u : 0u;
    }
    // The decision is made before the new global best is copied.
    barrier();
    if (s_improved != 0u) {
        uint best = s_improved - 1u;
        for (uint k = lid; k < D; k += BEST_WG_SIZE) state.gbest[k] = pbest[best * D + k];
    }
    if (s_stop == 0u) return;
    // The global best is complete before the estimate takes it.
    barrier();
    if (steps[slot].carry != 0u) {
        // A carried step's best also sets the limbs it held (carry.glsl): one invocation, from
        // the estimate as the step found it.
        if (lid == 0u) {
            float p_best[MAX_DOFS] = state.estimate;
            for (uint k = 0u; k < D; k++) p_best[steps[slot].dof_index[k]] = state.gbest[k];
            carry_pose(state.estimate, p_best, step_basis_of(slot));
            state.estimate = p_best;
        }
    } else {
        for (uint k = lid; k < D; k += BEST_WG_SIZE) state.estimate[steps[slot].dof_index[k]] = state.gbest[k];
    }
    if (lid == 0u) {
        state.frame_iterations += state.iterations;
        state.slot = slot + 1u;
        if (slot + 1u >= state.n_slots) state.stopped = 1u;
        else state.init_pending = 1u;
    }
}
