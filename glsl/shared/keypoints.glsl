// The keypoint term of one view (CPU twin: `cpu::keypoints`, the same operations in the same
// order): per keypoint s2 / (s2 + d2) weighted by its confidence, a left/right pair scored both
// ways and the better kept, over the weights' sum. Reads the joints from `g_pos`, which the
// including stage (subdivide, through pose.glsl) has filled. Needs project.glsl.

float kp_similarity(CameraGpu c, vec3 target, KeypointGpu k, float s2) {
    vec2 uv;
    if (!project_px(c, target, params.near, uv)) return 0.0;
    precise float dx = uv.x - k.x;
    precise float dy = uv.y - k.y;
    precise float d2 = dx * dx + dy * dy;
    precise float sim = s2 / (s2 + d2);
    return sim;
}

vec3 kp_target(KeypointGpu k) {
    precise vec3 t = (g_pos[k.a] + g_pos[k.b]) * 0.5;
    return t;
}

float keypoint_term(uint v) {
    CameraGpu c = cameras[v];
    uint base = v * MAX_VIEW_KEYPOINTS;
    float s2 = c.kp_s2;
    precise float acc = 0.0;
    precise float total = 0.0;
    for (uint i = 0u; i < c.n_kp; i++) {
        KeypointGpu p = keypoints[base + i];
        total += p.w;
        uint m = p.mirror;
        if (m == i) {
            acc += p.w * kp_similarity(c, kp_target(p), p, s2);
        } else if (m > i) {
            KeypointGpu q = keypoints[base + m];
            precise float direct = p.w * kp_similarity(c, kp_target(p), p, s2) + q.w * kp_similarity(c, kp_target(q), q, s2);
            precise float swapped = p.w * kp_similarity(c, kp_target(q), p, s2) + q.w * kp_similarity(c, kp_target(p), q, s2);
            acc += max(direct, swapped);
        }
    }
    return total > 0.0 ? acc / total : 0.0;
}
