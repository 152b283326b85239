// Joint rotations as the skeleton builds them (CPU twin: `body::skeleton`). Needs trig.glsl.

mat3 dof_frame(uint j) {
    uint b = 9u * j;
    return mat3(params.joint_frame[b], params.joint_frame[b + 1u], params.joint_frame[b + 2u],
                params.joint_frame[b + 3u], params.joint_frame[b + 4u], params.joint_frame[b + 5u],
                params.joint_frame[b + 6u], params.joint_frame[b + 7u], params.joint_frame[b + 8u]);
}

// `skeleton::euler`: Rz(gamma) Rx(alpha) Ry(beta), the matrices as glam builds them.
mat3 euler(float a, float b, float g) {
    float sa, ca, sb, cb, sg, cg;
    sin_cos(a, sa, ca);
    sin_cos(b, sb, cb);
    sin_cos(g, sg, cg);
    mat3 rx = mat3(1.0, 0.0, 0.0, 0.0, ca, sa, 0.0, -sa, ca);
    mat3 ry = mat3(cb, 0.0, -sb, 0.0, 1.0, 0.0, sb, 0.0, cb);
    mat3 rz = mat3(cg, sg, 0.0, -sg, cg, 0.0, 0.0, 0.0, 1.0);
    return rz * rx * ry;
}

// Step s's root basis (`body::basis`), column-major.
mat3 step_basis_of(uint s) {
    float b[BASIS_FLOATS] = steps[s].basis;
    return mat3(b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7], b[8]);
}

// The current step's root basis.
mat3 step_basis() {
    return step_basis_of(state.slot);
}
