#version 450
// raster_project: projects one particle's refined vertices into one view and snaps them to fixed
// point (CPU twin: `cpu::raster::project`), into `snapped`. Only where the model's vertices do
// not fit raster's shared memory (Dims::raster_projects false); otherwise raster projects its own.
// One workgroup per (view, particle).
#include "common.glsl"
#include "project.glsl"
layout(local_size_x = PROJECT_WG_SIZE) in;

void main() {
    if (swarm_stopped()) return;
    uint v = gl_WorkGroupID.x;
    uint p = gl_WorkGroupID.y;
    CameraGpu c = cameras[v];
    // Read once: storage buffers may alias, so the compiler would reload them for every vertex.
    float near = params.near, guard = params.guard_px;
    uint n = params.n_refined;
    uint src = p * n;
    uint dst = (p * params.n_views + v) * n;
    for (uint r = gl_LocalInvocationID.x; r < n; r += PROJECT_WG_SIZE) snapped[dst + r] = project_snap(c, refined[src + r].xyz, near, guard);
}
