#version 450
// subdivide: the tessellation-free subdivision kernel, the stencil table applied to one
// particle's posed cage (CPU twin: `cpu::subdivide`). One invocation per (refined vertex,
// particle); each refined vertex is a fixed weighted sum of cage vertices.
#include "common.glsl"
layout(local_size_x = WG_SIZE) in;

void main() {
    if (swarm_stopped()) return;
    uint r = gl_GlobalInvocationID.x;
    uint p = gl_WorkGroupID.y;
    if (r >= params.n_refined) return;
    uint base = p * params.n_cage;
    vec3 acc = vec3(0.0);
    for (uint e = stencil_offsets[r]; e < stencil_offsets[r + 1u]; e++) {
        uvec2 ent = stencil_entries[e];
        acc += cage[base + ent.x].xyz * uintBitsToFloat(ent.y);
    }
    refined[p * params.n_refined + r] = vec4(acc, 0.0);
}
