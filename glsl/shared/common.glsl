// Included first by every stage: the generated layout (structs, bindings, constants) and the
// helpers that several stages share.
#include "layout.glsl"

// -inf as a double: the fitness of a particle not yet evaluated (as on the CPU).
double neg_inf() {
    return packDouble2x32(uvec2(0u, 0xfff00000u));
}

// The step being run: the frame's table holds every step, `state.slot` says which (best_update
// moves it on between two iterations, never within one).
#define step (steps[state.slot])

// A swarm that has stopped does no work: every stage returns at once (the decision is uniform
// over each dispatch, so the early return never splits a workgroup before a barrier).
bool swarm_stopped() {
    return state.stopped != 0u;
}

// Inertia weight of the current step after k iterations without improvement: each step of the
// table has its own row of the inertia table (its x0 differs), max_iterations + 1 entries long.
float inertia_w(uint k) {
    return w_tables[state.slot * (params.max_iterations + 1u) + k];
}
