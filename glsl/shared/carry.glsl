// carry: a torso step that carries the limbs (CPU twin: `body::carry`). The shoulders' and hips'
// angles are set so that each keeps the world rotation it has in the estimate while the trunk
// turns; of the two Euler solutions the one nearer the estimate's angles within the bounds is
// taken, then clamped. Needs rotation.glsl.

// Joint j's local rotation F E(alpha, beta, gamma) F^T for the pose p.
mat3 carry_local(uint j, float p[MAX_DOFS]) {
    vec3 abg = vec3(0.0);
    for (uint a = 0u; a < 3u; a++) {
        uint d = params.joint_dofs[3u * j + a];
        if (d != NO_DOF) abg[a] = p[d];
    }
    mat3 f = dof_frame(j);
    return f * euler(abg.x, abg.y, abg.z) * transpose(f);
}

// The world rotation of joint j of pose p, the root turned by basis: the chain from the root.
mat3 carry_world(uint j, float p[MAX_DOFS], mat3 basis) {
    mat3 r = carry_local(j, p);
    uint c = j;
    while (c != 0u) {
        c = params.joint_parent[c];
        r = carry_local(c, p) * r;
    }
    return basis * r;
}

float unwrap_near(float x, float near) {
    return x + 6.2831853071795865 * round((near - x) / 6.2831853071795865);
}

float carry_cost(vec3 v, vec3 est, uvec3 d) {
    float c = 0.0;
    for (uint k = 0u; k < 3u; k++) {
        float lo = params.dof_lo[d[k]], hi = params.dof_hi[d[k]];
        c += abs(v[k] - est[k]) + 10.0 * (max(lo - v[k], 0.0) + max(v[k] - hi, 0.0));
    }
    return c;
}

// The DOFs of carried joint c (alpha, beta, gamma).
uvec3 carried_dofs(uint c) {
    uint j = CARRIED[c];
    return uvec3(params.joint_dofs[3u * j], params.joint_dofs[3u * j + 1u], params.joint_dofs[3u * j + 2u]);
}

// The angles, clamped, that give carried joint c of p the world rotation it has in est. They
// read only the trunk's and the parents' angles, which no carried joint moves, so the joints can
// be set in any order or side by side.
vec3 carried_angles(uint c, float est[MAX_DOFS], float p[MAX_DOFS], mat3 basis) {
    uint j = CARRIED[c];
    mat3 held = carry_world(j, est, basis);
    mat3 parent = carry_world(params.joint_parent[j], p, basis);
    mat3 f = dof_frame(j);
    mat3 e = transpose(f) * (transpose(parent) * held) * f;
    // Row r, column c is e[c][r] (`skeleton::euler_angles`).
    float a = asin(clamp(e[1][2], -1.0, 1.0));
    float b = atan(-e[0][2], e[2][2]);
    float g = atan(-e[1][0], e[1][1]);
    uvec3 d = carried_dofs(c);
    vec3 ev = vec3(est[d.x], est[d.y], est[d.z]);
    vec3 v1 = vec3(a, unwrap_near(b, ev.y), unwrap_near(g, ev.z));
    float pi = 3.14159265358979324;
    vec3 v2 = vec3(a >= 0.0 ? pi - a : -pi - a, unwrap_near(b + pi, ev.y), unwrap_near(g + pi, ev.z));
    vec3 v = carry_cost(v2, ev, d) < carry_cost(v1, ev, d) ? v2 : v1;
    vec3 lo = vec3(params.dof_lo[d.x], params.dof_lo[d.y], params.dof_lo[d.z]);
    vec3 hi = vec3(params.dof_hi[d.x], params.dof_hi[d.y], params.dof_hi[d.z]);
    return clamp(v, lo, hi);
}

// Sets p's carried joints' angles so that each has the world rotation it has in est (one
// invocation; `posed_joints` spreads them over its workgroup).
void carry_pose(float est[MAX_DOFS], inout float p[MAX_DOFS], mat3 basis) {
    for (uint c = 0u; c < CARRIED.length(); c++) {
        vec3 v = carried_angles(c, est, p, basis);
        uvec3 d = carried_dofs(c);
        p[d.x] = v.x;
        p[d.y] = v.y;
        p[d.z] = v.z;
    }
}
