#version 450
// subdivide: the tessellation-free subdivision kernel, building the cage from the pose itself
// (CPU twin: `cpu::subdivide`). One workgroup per particle: forward kinematics (pose.glsl), rigid
// skinning of the cage into shared memory, then the stencil table, each refined vertex a fixed
// weighted sum of cage vertices. With the joints at hand it also scores them against each view's
// 2-D keypoints (CPU twin: `cpu::keypoints`), one invocation per view, into `kp_terms` for fitness.
#include "common.glsl"
#include "trig.glsl"
#include "project.glsl"
layout(local_size_x = SUBDIVIDE_WG_SIZE) in;

#include "rotation.glsl"
#include "carry.glsl"
#include "pose.glsl"
#include "keypoints.glsl"

shared vec3 s_cage[MAX_CAGE_VERTICES];

void main() {
    if (swarm_stopped()) return;
    uint p = gl_WorkGroupID.x;
    uint lid = gl_LocalInvocationID.x;
    posed_joints(p, lid);
    uint n = params.n_cage;
    for (uint v = lid; v < n; v += SUBDIVIDE_WG_SIZE) {
        uint j = cage_joint[v];
        vec3 c = g_rot[j] * cage_local[v].xyz + g_pos[j];
        s_cage[v] = c;
        // The posed cage itself only for the parity tests.
        if (params.write_intermediates != 0u) cage[p * n + v] = vec4(c, 0.0);
    }
    // Only views with keypoints: fitness reads no other view's term.
    for (uint v = lid; v < params.n_views; v += SUBDIVIDE_WG_SIZE) {
        if (cameras[v].n_kp != 0u) kp_terms[p * params.n_views + v] = keypoint_term(v);
    }
    // The whole cage is posed before the stencils read it.
    barrier();
    uint nr = params.n_refined;
    for (uint r = lid; r < nr; r += SUBDIVIDE_WG_SIZE) {
        vec3 acc = vec3(0.0);
        for (uint e = stencil_offsets[r]; e < stencil_offsets[r + 1u]; e++) {
            uvec2 ent = stencil_entries[e];
            acc += s_cage[ent.x] * uintBitsToFloat(ent.y);
        }
        refined[p * nr + r] = vec4(acc, 0.0);
    }
}
