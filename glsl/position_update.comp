#version 450
// position_update: the PSO velocity and position update (CPU twin: `cpu::position_update`).
// One invocation per (particle, DOF); `precise` keeps the CPU's order of operations, no fused
// multiply-adds, so both backends compute the same bits from the same inputs.
#include "common.glsl"
#include "mt19937.glsl"
layout(local_size_x = WG_SIZE) in;

void main() {
    // An iteration that starts a step evaluates swarm_init's scatter instead of moving it.
    if (swarm_stopped() || state.init_pending != 0u) return;
    uint D = step.n_dofs;
    uint G = params.n_particles * D;
    uint i = gl_GlobalInvocationID.x;
    if (i >= G) return;
    uint k = i % D;
    float w = inertia_w(state.k);
    float r1 = mt_unit(i, G);
    float r2 = mt_unit(i, G);
    float x = pos[i];
    float vmax = step.spread[k];
    precise float v = w * vel[i] + params.c1 * r1 * (pbest[i] - x) + params.c2 * r2 * (state.gbest[k] - x);
    v = clamp(v, -vmax, vmax);
    uint dof = step.dof_index[k];
    precise float nx = x + v;
    if (nx < params.dof_lo[dof] || nx > params.dof_hi[dof]) {
        pos[i] = clamp(nx, params.dof_lo[dof], params.dof_hi[dof]);
        vel[i] = 0.0;
    } else {
        pos[i] = nx;
        vel[i] = v;
    }
}
