// Forward kinematics of one particle's pose into shared memory (`g_rot`, `g_pos`: each joint's
// world rotation and position), for the workgroup that holds the particle; the CPU twin is
// `Skeleton::forward_in`. Needs rotation.glsl and carry.glsl; the including stage's workgroup is
// POSE_WG wide.

shared mat3 g_rot[NUM_JOINTS];
shared vec3 g_pos[NUM_JOINTS];
shared mat3 local_rot[NUM_JOINTS];
shared float pose[MAX_DOFS];

// Particle p's joints into g_rot and g_pos; every invocation of the workgroup calls it (it holds
// barriers), and on return every joint is in place for all of them.
void posed_joints(uint p, uint lid) {
    // The particle's full pose: the estimate with the step's DOFs replaced.
    if (lid < MAX_DOFS) pose[lid] = state.estimate[lid];
    // The estimate is in place before the step's DOFs overwrite part of it.
    barrier();
    uint D = step.n_dofs;
    if (lid < D) pose[step.dof_index[lid]] = pos[p * D + lid];
    // The pose is complete before the joints read it (and before a carried step's limbs are set
    // from it).
    barrier();
    if (step.carry != 0u) {
        // One invocation per carried joint: the four chains side by side, not one after another.
        vec3 v = vec3(0.0);
        if (lid < CARRIED.length()) {
            float p_now[MAX_DOFS] = pose;
            v = carried_angles(lid, state.estimate, p_now, step_basis());
        }
        // Every carried joint has read the pose before any of them writes into it.
        barrier();
        if (lid < CARRIED.length()) {
            uvec3 d = carried_dofs(lid);
            pose[d.x] = v.x;
            pose[d.y] = v.y;
            pose[d.z] = v.z;
        }
        // The carried angles are in before the joints read them.
        barrier();
    }
    // Each joint's local rotation in parallel: F E(alpha, beta, gamma) F^T.
    if (lid < NUM_JOINTS) {
        vec3 abg = vec3(0.0);
        for (uint a = 0u; a < 3u; a++) {
            uint d = params.joint_dofs[3u * lid + a];
            if (d != NO_DOF) abg[a] = pose[d];
        }
        mat3 f = dof_frame(lid);
        local_rot[lid] = f * euler(abg.x, abg.y, abg.z) * transpose(f);
    }
    // All local rotations are in before the chain from the root composes them.
    barrier();
    // The chain level by level (a joint's depth below the root): the joints of one level in
    // parallel, each from its parent of the level before. Five levels, not twenty serial steps.
    uint depth = lid < NUM_JOINTS ? params.joint_depth[lid] : 0u;
    if (lid == 0u) {
        // The root turned by the step's basis (`body::basis`).
        g_rot[0] = step_basis() * local_rot[0];
        g_pos[0] = vec3(pose[0], pose[1], pose[2]);
    }
    for (uint level = 1u; level <= MAX_JOINT_DEPTH; level++) {
        // The level above is complete before this level reads it.
        barrier();
        if (lid < NUM_JOINTS && depth == level) {
            uint par = params.joint_parent[lid];
            vec3 off = vec3(params.joint_offset[3u * lid], params.joint_offset[3u * lid + 1u], params.joint_offset[3u * lid + 2u]);
            g_rot[lid] = g_rot[par] * local_rot[lid];
            g_pos[lid] = g_rot[par] * off + g_pos[par];
        }
    }
    // Every joint's transform is in before anything reads them.
    barrier();
}
