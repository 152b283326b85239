#version 450
// raster_project: the first half of the raster stage (CPU twin: `cpu::raster::project`). Projects
// one particle's refined vertices into one view and snaps them to fixed point; also the bounding
// box of the snapped vertices, so that raster skips the bands the silhouette cannot reach.
// One workgroup per (view, particle). `precise` keeps the CPU's order of operations.
#include "common.glsl"
#include "project.glsl"
layout(local_size_x = PROJECT_WG_SIZE) in;

shared int bb[4];

// `Projector::project` then `raster::snap`.
ivec2 project_snap(CameraGpu c, vec3 p, float near, float guard) {
    vec2 uv;
    if (!project_px(c, p, near, uv)) return ivec2(UNPROJECTED);
    precise float u = uv.x;
    precise float v = uv.y;
    if (!(abs(u) < guard && abs(v) < guard)) return ivec2(UNPROJECTED);
    precise float su = u * float(1 << SUBPIXEL_BITS) + 0.5;
    precise float sv = v * float(1 << SUBPIXEL_BITS) + 0.5;
    return ivec2(int(floor(su)), int(floor(sv)));
}

void main() {
    if (swarm_stopped()) return;
    uint v = gl_WorkGroupID.x;
    uint p = gl_WorkGroupID.y;
    uint lid = gl_LocalInvocationID.x;
    if (lid == 0u) {
        bb[0] = 2147483647;
        bb[1] = 2147483647;
        bb[2] = -2147483647;
        bb[3] = -2147483647;
    }
    // The box is reset before any invocation widens it.
    barrier();
    CameraGpu c = cameras[v];
    // Read once: storage buffers may alias, so the compiler would reload them for every vertex.
    float near = params.near, guard = params.guard_px;
    uint n = params.n_refined;
    uint src = p * n;
    uint dst = (p * params.n_views + v) * n;
    // Each invocation keeps its own box; four shared atomics per invocation, not per vertex.
    ivec4 mine = ivec4(2147483647, 2147483647, -2147483647, -2147483647);
    for (uint r = lid; r < n; r += PROJECT_WG_SIZE) {
        ivec2 s = project_snap(c, refined[src + r].xyz, near, guard);
        snapped[dst + r] = s;
        if (s.x != UNPROJECTED) mine = ivec4(min(mine.xy, s), max(mine.zw, s));
    }
    atomicMin(bb[0], mine.x);
    atomicMin(bb[1], mine.y);
    atomicMax(bb[2], mine.z);
    atomicMax(bb[3], mine.w);
    // All vertices are in the box before it is written out.
    barrier();
    if (lid == 0u) bbox[p * params.n_views + v] = ivec4(bb[0], bb[1], bb[2], bb[3]);
}
