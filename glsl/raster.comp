#version 450
// raster: the atomic-counting silhouette rasteriser, projecting its own vertices, fused with the
// per-view counts (CPU twins: `cpu::raster::raster`, which is `project` then `raster_snapped`, and
// `cpu::fitness::fitness_counts`). One workgroup per (view, particle). It projects and snaps the
// particle's refined vertices into shared memory with their box (where they do not fit,
// raster_project has put them in `snapped`), then fills the box a band of rows at a time: no model
// pixel lies outside the box, so only the box's words are cleared, filled and counted, and a band
// holds as many of its rows as shared memory takes (a person seen whole fits one band). Each
// invocation takes faces (the model's quads) in turn and fills each row of a front face with one
// span. The band's bits of the model bitmask are set in shared memory with atomicOr, one word per
// run of up to 32 pixels, then ANDed with the observed bitmask and counted; the workgroup writes
// the (particle, view) totals. No bitmask or snapped vertex goes to global memory unless
// `write_intermediates` asks for it (tests, rendering).
//
// The rule is the CPU's, so the pixels are identical: fixed-point vertices, exact integer edge
// functions, pixel centres at +0.5, a top-left fill rule, back faces culled. The CPU twin fills
// triangle by triangle; a quad's span is the union of its two triangles' (raster_polygon32).
#extension GL_KHR_shader_subgroup_basic : require
#extension GL_KHR_shader_subgroup_arithmetic : require
#extension GL_KHR_shader_subgroup_ballot : require
#include "common.glsl"
#include "project.glsl"
// The workgroup size is a specialization constant (EngineConfig::raster_wg).
layout(local_size_x_id = RASTER_WG_ID) in;
layout(constant_id = RASTER_WG_ID) const uint RASTER_WG = RASTER_WG_SIZE;

#define ONE int64_t(1 << SUBPIXEL_BITS)
#define HALF int64_t(1 << (SUBPIXEL_BITS - 1))

// The band's size is set at pipeline creation from the device's shared-memory limit.
layout(constant_id = RASTER_BAND_WORDS_ID) const uint BAND_WORDS = RASTER_BAND_WORDS;
shared uint band_mask[BAND_WORDS];
// The workgroup's two counts: (model AND observed, model).
shared uint band_counts[2];
// The snapped vertices' box.
shared ivec4 s_box;
// One (particle, view)'s snapped vertices in shared memory: VERTS = n_refined where raster
// projects its own (the engine's choice where they fit, Dims::raster_projects), else 1 and the
// faces read raster_project's `snapped`.
layout(constant_id = RASTER_VERTS_ID) const uint VERTS = 1u;
const bool OWN_VERTS = VERTS > 1u;
shared ivec2 s_verts[VERTS];

ivec2 vert(uint sbase, uint i) {
    return OWN_VERTS ? s_verts[i] : snapped[sbase + i];
}

// The faces that can draw anything (front-facing, or left to the triangle path's own culling),
// queued once per workgroup before the bands: QUEUE = n_faces where the engine asks for the queue
// (EngineConfig::front_queue), else 1 and every invocation walks all faces. Half the faces face
// away; without the queue their lanes idle while the others fill rows.
layout(constant_id = RASTER_QUEUE_ID) const uint QUEUE = 1u;
const bool QUEUED = QUEUE > 1u;
shared uint s_queue[QUEUE];
shared uint s_queued;

// Edge a -> b on pixel-centre row py: E(px) = c + s * px, inside when E >= m (0 on top-left edges).
void edge_on_row(i64vec2 a, i64vec2 b, int64_t py, out int64_t c, out int64_t s, out int64_t m) {
    int64_t sy = py * ONE + HALF;
    c = (b.x - a.x) * (sy - a.y) - (b.y - a.y) * (HALF - a.x);
    s = -(b.y - a.y) * ONE;
    int64_t dx = b.x - a.x, dy = b.y - a.y;
    m = (dy < 0 || (dy == 0 && dx > 0)) ? 0 : 1;
}

// Pixel centres lo..=hi within the fixed-point interval [a, b], clamped to 0..n-1.
ivec2 centres(int64_t a, int64_t b, int n) {
    int64_t lo = (a - HALF + ONE - 1) >> SUBPIXEL_BITS;
    int64_t hi = (b - HALF) >> SUBPIXEL_BITS;
    return ivec2(int(max(lo, int64_t(0))), int(min(hi, int64_t(n - 1))));
}

// Sets the bits of row py's pixels a..=b (a <= b), whole words at a time: one atomicOr per word.
void fill_span(int py, int row0, uint bw, uint word0, int a, int b) {
    uint row_base = uint(py - row0) * bw;
    for (int w = a >> 5; w <= (b >> 5); w++) {
        uint lo = uint(max(a, w * 32) & 31), hi = uint(min(b, w * 32 + 31) & 31);
        atomicOr(band_mask[row_base + uint(w) - word0], (0xffffffffu << lo) & (0xffffffffu >> (31u - hi)));
    }
}

// Every face's rows are filled a span at a time: the span's ends solve the edge inequalities.
// Under 1024 px (the 32-bit path) each bound comes from a float reciprocal of the edge's step,
// then one exact integer test makes it the exact one (span_edge32), so no pixel differs from the
// CPU's per-pixel rule (`cpu::raster::raster_snapped`). A float division vectorises where
// an integer one does not (llvmpipe scalarises integer division), and a span costs the same per
// row whatever its width, where a pixel loop runs as long as the widest triangle of the SIMD
// group. Over 1024 px (the 64-bit path) the bounds come from 64-bit floor divisions (SPAN_EDGE):
// a float quotient would not be within one of them there. Spans also keep the loop count per
// invocation low on large triangles: llvmpipe ends an invocation's loops after 65,535 iterations
// in all (LP_MAX_TGSI_LOOP_ITERATIONS), silently, and a pixel loop over close-up silhouettes
// reached it.

// Narrows the row's offsets lo..=hi (pixels from the box's first, n of them) to those k where
// v + s*k >= m; sg = sign(s), inv = 1 / s (0 where s is). With |v| < 2^30, |s| < 2^18 and k in
// -2..=n+1 (n <= 1024) no sum overflows, and the float quotient is within 2^-12 of the exact one
// where neither is clamped to -1..=n. Moved 1/64 outwards before rounding, the bound is then the
// exact one or one pixel outside it, so a single integer test makes it exact. Branch-free: on a
// SIMD CPU (llvmpipe) both sides of a branch that splits the lanes run.
void span_edge32(int v, int s, int m, int sg, float inv, int n, inout int lo, inout int hi) {
    float q = clamp(float(m - v) * inv, -1.0, float(n));
    // s > 0 bounds the span below by ceil(q), s < 0 above by floor(q) = -ceil(-q).
    int k = sg * int(ceil(float(sg) * q - 0.015625));
    // The bound moves one pixel in where its pixel fails the test.
    k += sg * int(v + s * k < m);
    // s == 0: every pixel or none.
    lo = max(lo, sg > 0 ? k : (sg == 0 && v < m ? n : 0));
    hi = min(hi, sg < 0 ? k : n - 1);
}

// floor(a / b) for b > 0 (GLSL's division truncates towards zero).
int64_t floor_div(int64_t a, int64_t b) {
    int64_t q = a / b;
    return (q * b > a) ? q - int64_t(1) : q;
}

// Narrows the row's span lo..=hi (pixels from xs.x) to where edge value v (at xs.x, stepping by s
// per pixel) is at least m; the offsets are clamped so that they fit an int.
#define SPAN_EDGE(T, v, s, m)                                                                   \
    if (s > T(0)) lo = max(lo, xs.x + int(clamp(floor_div(m - v + s - T(1), s), T(-1), T(xs.y - xs.x + 1)))); \
    else if (s < T(0)) hi = min(hi, xs.x + int(clamp(floor_div(v - m, -s), T(-1), T(xs.y - xs.x + 1)))); \
    else if (v < m) hi = lo - 1;

// Edge a -> b in 32 bits, for vertices relative to the polygon's box corner (raster_polygon32).
void edge_on_row32(ivec2 a, ivec2 b, int sy, int sx, out int c, out int s, out int m) {
    c = (b.x - a.x) * (sy - a.y) - (b.y - a.y) * (sx - a.x);
    s = -(b.y - a.y) * int(ONE);
    int dx = b.x - a.x, dy = b.y - a.y;
    m = (dy < 0 || (dy == 0 && dx > 0)) ? 0 : 1;
}

// A convex polygon q0 -> q1 -> q2 (-> q3) -> q0 in positive order (a front face reordered), under
// 1024 px across: a triangle (quad false, q3 unused) or a quad made of two triangles that share
// the edge q0-q2. Every directed edge is the one the triangle that owns it has, so each row's span
// is the union of the two triangles' pixels on that row (the top-left rule gives each pixel of the
// shared edge to exactly one of them).
void raster_polygon32(ivec2 q0, ivec2 q1, ivec2 q2, ivec2 q3, bool quad, int W, int row0, int row1, uint word0, uint bw) {
    if (!quad) q3 = q0;
    ivec2 lo = min(min(q0, q1), min(q2, q3)), hi = max(max(q0, q1), max(q2, q3));
    ivec2 xs = centres(int64_t(lo.x), int64_t(hi.x), W);
    ivec2 ys = centres(int64_t(lo.y), int64_t(hi.y), 1 << 30);
    int y_lo = max(ys.x, row0), y_hi = min(ys.y, row1);
    if (xs.x > xs.y || y_lo > y_hi) return;
    // Edge functions depend only on coordinate differences, so relative to the box corner they
    // take the same values, and under 1024 px these stay under 2^30 in 32 bits.
    ivec2 r0 = q0 - lo, r1 = q1 - lo, r2 = q2 - lo, r3 = q3 - lo;
    int sx = xs.x * int(ONE) + int(HALF) - lo.x;
    int n = xs.y - xs.x + 1;
    // Each edge's value at the row's first pixel, its step per pixel and per row, and its
    // threshold; the steps are the same on every row, so the values move by addition.
    int sy = y_lo * int(ONE) + int(HALF) - lo.y;
    int e0, st0, m0, e1, st1, m1, e2, st2, m2, e3, st3, m3;
    edge_on_row32(r0, r1, sy, sx, e0, st0, m0);
    edge_on_row32(r1, r2, sy, sx, e1, st1, m1);
    edge_on_row32(r2, r3, sy, sx, e2, st2, m2);
    edge_on_row32(r3, r0, sy, sx, e3, st3, m3);
    int dy0 = (r1.x - r0.x) * int(ONE), dy1 = (r2.x - r1.x) * int(ONE);
    int dy2 = (r3.x - r2.x) * int(ONE), dy3 = (r0.x - r3.x) * int(ONE);
    // A triangle's fourth edge q0 -> q0 is made one that every pixel passes.
    if (!quad) {
        e3 = 0;
        m3 = 0;
    }
    // A horizontal edge (step 0) gets inverse 0: span_edge32 does not use what it gives.
    float i0 = st0 == 0 ? 0.0 : 1.0 / float(st0);
    float i1 = st1 == 0 ? 0.0 : 1.0 / float(st1);
    float i2 = st2 == 0 ? 0.0 : 1.0 / float(st2);
    float i3 = st3 == 0 ? 0.0 : 1.0 / float(st3);
    int g0 = sign(st0), g1 = sign(st1), g2 = sign(st2), g3 = sign(st3);
    for (int py = y_lo; py <= y_hi; py++) {
        int k_lo = 0, k_hi = n - 1;
        span_edge32(e0, st0, m0, g0, i0, n, k_lo, k_hi);
        span_edge32(e1, st1, m1, g1, i1, n, k_lo, k_hi);
        span_edge32(e2, st2, m2, g2, i2, n, k_lo, k_hi);
        span_edge32(e3, st3, m3, g3, i3, n, k_lo, k_hi);
        if (k_lo <= k_hi) fill_span(py, row0, bw, word0, xs.x + k_lo, xs.x + k_hi);
        e0 += dy0;
        e1 += dy1;
        e2 += dy2;
        e3 += dy3;
    }
}

// Twice the signed area of triangle a b c (negative for a front face in y-down pixels), for
// vertices less than 16384 apart (so in 32 bits).
int area32(ivec2 a, ivec2 b, ivec2 c) {
    return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
}

// One triangle a b c, of any size (the 32-bit polygon path under 1024 px, 64-bit spans over).
void raster_triangle(ivec2 s0, ivec2 s1, ivec2 s2, int W, int row0, int row1, uint word0, uint bw) {
    if (s0.x == UNPROJECTED || s1.x == UNPROJECTED || s2.x == UNPROJECTED) return;
    i64vec2 a = i64vec2(s0), b = i64vec2(s1), c = i64vec2(s2);
    int64_t area = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
    // Front faces have negative area in y-down pixels; reorder them to positive area.
    if (area >= 0) return;
    i64vec2 t0 = a, t1 = c, t2 = b;
    i64vec2 lo = min(min(t0, t1), t2), hi = max(max(t0, t1), t2);
    if (hi.x - lo.x < 16384 && hi.y - lo.y < 16384) {
        raster_polygon32(s0, s2, s1, s0, false, W, row0, row1, word0, bw);
        return;
    }
    ivec2 xs = centres(lo.x, hi.x, W);
    ivec2 ys = centres(lo.y, hi.y, 1 << 30);
    int y_lo = max(ys.x, row0), y_hi = min(ys.y, row1);
    for (int py = y_lo; xs.x <= xs.y && py <= y_hi; py++) {
        int64_t c0, st0, m0, c1, st1, m1, c2, st2, m2;
        edge_on_row(t1, t2, int64_t(py), c0, st0, m0);
        edge_on_row(t2, t0, int64_t(py), c1, st1, m1);
        edge_on_row(t0, t1, int64_t(py), c2, st2, m2);
        int64_t px0 = int64_t(xs.x);
        int64_t e0 = c0 + st0 * px0, e1 = c1 + st1 * px0, e2 = c2 + st2 * px0;
        int lo = xs.x, hi = xs.y;
        SPAN_EDGE(int64_t, e0, st0, m0)
        SPAN_EDGE(int64_t, e1, st1, m1)
        SPAN_EDGE(int64_t, e2, st2, m2)
        if (lo <= hi) fill_span(py, row0, bw, word0, lo, hi);
    }
}

// Face f: the quad s0 s1 s2 s3 of triangles (s0 s1 s2) and (s0 s2 s3), as the CPU twin lists them.
// Where both are front faces and the quad is convex, one polygon (a span per row, not two);
// otherwise each front triangle alone; faces over 1024 px, or with a vertex not projected, go
// triangle by triangle.
void raster_face(uint f, uint sbase, int W, int row0, int row1, uint word0, uint bw) {
    uvec4 q = faces[f];
    ivec2 s0 = vert(sbase, q.x);
    ivec2 s1 = vert(sbase, q.y);
    ivec2 s2 = vert(sbase, q.z);
    ivec2 s3 = vert(sbase, q.w);
    // Faces wholly above or below the band need no setup (the same rows test as below, cheap).
    int band_lo = row0 << SUBPIXEL_BITS, band_hi = (row1 + 1) << SUBPIXEL_BITS;
    bool unprojected = s0.x == UNPROJECTED || s1.x == UNPROJECTED || s2.x == UNPROJECTED || s3.x == UNPROJECTED;
    if (!unprojected && (max(max(s0.y, s1.y), max(s2.y, s3.y)) < band_lo - int(ONE) ||
                         min(min(s0.y, s1.y), min(s2.y, s3.y)) > band_hi + int(ONE))) return;
    ivec2 lo = min(min(s0, s1), min(s2, s3)), hi = max(max(s0, s1), max(s2, s3));
    if (unprojected || hi.x - lo.x >= 16384 || hi.y - lo.y >= 16384) {
        raster_triangle(s0, s1, s2, W, row0, row1, word0, bw);
        raster_triangle(s0, s2, s3, W, row0, row1, word0, bw);
        return;
    }
    bool a = area32(s0, s1, s2) < 0, b = area32(s0, s2, s3) < 0;
    bool convex = a && b && area32(s1, s2, s3) < 0 && area32(s3, s0, s1) < 0;
    // One call site, so that the row loop is compiled once (a SIMD CPU runs every copy that any
    // lane takes): the quad s0 s3 s2 s1, or triangle a (s0 s2 s1) then triangle b (s0 s3 s2).
    int parts = convex ? 1 : int(a) + int(b);
    for (int k = 0; k < parts; k++) {
        bool tri_a = !convex && a && k == 0;
        raster_polygon32(s0, tri_a ? s2 : s3, tri_a ? s1 : s2, s1, convex, W, row0, row1, word0, bw);
    }
}

// Whether face f may set any pixel: raster_face's own tests, without the band.
bool face_draws(uint f, uint sbase) {
    uvec4 q = faces[f];
    ivec2 s0 = vert(sbase, q.x), s1 = vert(sbase, q.y), s2 = vert(sbase, q.z), s3 = vert(sbase, q.w);
    if (s0.x == UNPROJECTED || s1.x == UNPROJECTED || s2.x == UNPROJECTED || s3.x == UNPROJECTED) return true;
    ivec2 lo = min(min(s0, s1), min(s2, s3)), hi = max(max(s0, s1), max(s2, s3));
    if (hi.x - lo.x >= 16384 || hi.y - lo.y >= 16384) return true;
    return area32(s0, s1, s2) < 0 || area32(s0, s2, s3) < 0;
}

void main() {
    if (swarm_stopped()) return;
    uint v = gl_WorkGroupID.x;
    uint p = gl_WorkGroupID.y;
    uint lid = gl_LocalInvocationID.x;
    CameraGpu cam = cameras[v];
    int W = int(cam.width), H = int(cam.height);
    uint pv = p * params.n_views + v;
    uint n = params.n_refined;
    uint sbase = pv * n;
    if (lid == 0u) {
        s_box = ivec4(2147483647, 2147483647, -2147483647, -2147483647);
        band_counts[0] = 0u;
        band_counts[1] = 0u;
        s_queued = 0u;
    }
    // The box, the counts and the queue are reset before any invocation adds to them.
    barrier();
    // The vertices, projected here (or as raster_project or a test left them in `snapped`), and
    // their box: each invocation keeps its own, each subgroup reduces them, four shared atomics
    // per subgroup (all invocations of a workgroup on one shared word would queue).
    ivec4 mine = ivec4(2147483647, 2147483647, -2147483647, -2147483647);
    if (OWN_VERTS && params.raster_reads_snapped == 0u) {
        // Read once: storage buffers may alias, so the compiler would reload them for every vertex.
        float near = params.near, guard = params.guard_px;
        uint src = p * n;
        bool keep = params.write_intermediates != 0u;
        for (uint r = lid; r < n; r += RASTER_WG) {
            ivec2 s = project_snap(cam, refined[src + r].xyz, near, guard);
            s_verts[r] = s;
            if (keep) snapped[sbase + r] = s;
            if (s.x != UNPROJECTED) mine = ivec4(min(mine.xy, s), max(mine.zw, s));
        }
    } else {
        for (uint r = lid; r < n; r += RASTER_WG) {
            ivec2 s = snapped[sbase + r];
            if (OWN_VERTS) s_verts[r] = s;
            if (s.x != UNPROJECTED) mine = ivec4(min(mine.xy, s), max(mine.zw, s));
        }
    }
    mine = ivec4(subgroupMin(mine.xy), subgroupMax(mine.zw));
    if (subgroupElect()) {
        atomicMin(s_box.x, mine.x);
        atomicMin(s_box.y, mine.y);
        atomicMax(s_box.z, mine.z);
        atomicMax(s_box.w, mine.w);
    }
    // Every vertex is in place and in the box before the faces read them.
    barrier();
    if (QUEUED) {
        // Whole rounds of the workgroup, so that the subgroup operations see every invocation:
        // each subgroup takes its places in the queue with one atomic.
        for (uint f0 = 0u; f0 < params.n_faces; f0 += RASTER_WG) {
            uint f = f0 + lid;
            bool keep = f < params.n_faces && face_draws(f, sbase);
            uvec4 ballot = subgroupBallot(keep);
            uint base = 0u;
            if (subgroupElect()) base = atomicAdd(s_queued, subgroupBallotBitCount(ballot));
            base = subgroupBroadcastFirst(base);
            if (keep) s_queue[base + subgroupBallotExclusiveBitCount(ballot)] = f;
        }
        // The queue is complete before the bands read it.
        barrier();
    }
    uint n_draw = QUEUED ? s_queued : params.n_faces;
    ivec4 box = s_box;
    // The pixels whose centres the box holds: every covered pixel is among them (none where no
    // vertex was projected: an empty box).
    ivec2 cols = centres(int64_t(box.x), int64_t(box.z), W);
    ivec2 rows = centres(int64_t(box.y), int64_t(box.w), H);
    if (box.x > box.z || cols.x > cols.y || rows.x > rows.y) rows = ivec2(0, -1);
    uint word0 = uint(max(cols.x, 0)) >> 5;
    uint bw = (uint(max(cols.y, 0)) >> 5) - word0 + 1u;
    // bw <= the image's words per row <= BAND_WORDS (the engine checks), so at least one row.
    int band_rows = int(BAND_WORDS / bw);
    uint wpr = cam.words_per_row;
    uint n_and = 0u, n_model = 0u;
    // The box's rows a band at a time: as many rows as shared memory holds (a person seen whole
    // fits one band).
    for (int row0 = rows.x; row0 <= rows.y; row0 += band_rows) {
        int row1 = min(row0 + band_rows - 1, rows.y);
        uint words = uint(row1 - row0 + 1) * bw;
        for (uint i = lid; i < words; i += RASTER_WG) band_mask[i] = 0u;
        // The band is clear before any face sets bits in it.
        barrier();
        for (uint i = lid; i < n_draw; i += RASTER_WG) raster_face(QUEUED ? s_queue[i] : i, sbase, W, row0, row1, word0, bw);
        // Every face's bits are in before the band is counted.
        barrier();
        uint obase = cam.mask_offset + uint(row0) * wpr + word0;
        uint mbase = p * params.mask_words + obase;
        for (uint i = lid; i < words; i += RASTER_WG) {
            uint r = i / bw;
            uint g = r * wpr + (i - r * bw);
            uint m = band_mask[i];
            n_and += bitCount(m & observed[obase + g]);
            n_model += bitCount(m);
            if (params.write_intermediates != 0u) masks[mbase + g] = m;
        }
        // Every word is counted before the next band clears it.
        barrier();
    }
    n_and = subgroupAdd(n_and);
    n_model = subgroupAdd(n_model);
    if (subgroupElect()) {
        atomicAdd(band_counts[0], n_and);
        atomicAdd(band_counts[1], n_model);
    }
    // Every invocation's counts are in before they go out.
    barrier();
    if (lid == 0u) counts[pv] = uvec2(band_counts[0], band_counts[1]);
}
