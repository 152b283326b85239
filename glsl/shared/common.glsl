// Included first by every stage: the generated layout (structs, bindings, constants) and the
// helpers that several stages share.
#include "layout.glsl"

// -inf as a double: the fitness of a particle not yet evaluated (as on the CPU).
double neg_inf() {
    return packDouble2x32(uvec2(0u, 0xfff00000u));
}

// A swarm that has stopped does no work: every stage returns at once (the decision is uniform
// over each dispatch, so the early return never splits a workgroup before a barrier).
bool swarm_stopped() {
    return state.stopped != 0u;
}
