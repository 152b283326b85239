#version 450
// segment_label: 8-connected components of a plane, by union-find on the device (CPU twin:
// `segment::components::label`, a flood fill), one invocation per pixel of the region: the whole
// picture (`pc.arg` 0, the set pixels of plane `pc.src`), or the box whose holes are filled
// (`pc.arg` 1, the clear pixels of the box `seg.box_*`). Each component's label is its smallest
// pixel index, the twin's are in the order its fill found them: the same components, other
// names, so stages compare masks, never labels.
// - SEG_LABEL_INIT: every pixel its own label, SEG_NO_LABEL outside the plane.
// - SEG_LABEL_MERGE: each pixel joined to its neighbours before it (left, and the row above), by
//   atomicMin on roots: a label only ever falls, so every path ends at a root.
// - SEG_LABEL_ROOTS: every pixel points at its root; the root counts its area and whether the
//   component reaches into his area (SEG_NEAR) or, in the box, the box's edge (SEG_OPEN).
// Integer only: exact.
#include "segment_common.glsl"
layout(local_size_x = SEG_WG_SIZE) in;

bool in_box() {
    return pc.arg != 0u;
}

uvec4 region() {
    return in_box() ? uvec4(seg.box_x0, seg.box_y0, seg.box_w, seg.box_h) : uvec4(0u, 0u, seg.width, seg.height);
}

bool inside(uvec4 r, uint rx, uint ry) {
    return plane_bit(pc.src, r.x + rx, r.y + ry) != in_box();
}

uint find(uint x) {
    uint p = labels[x];
    while (p != x) {
        x = p;
        p = labels[x];
    }
    return x;
}

void unite(uint a, uint b) {
    for (;;) {
        a = find(a);
        b = find(b);
        if (a == b) return;
        uint hi = max(a, b), lo = min(a, b);
        uint old = atomicMin(labels[hi], lo);
        // hi was a root and now hangs under lo: done. Otherwise another invocation moved it on
        // first; hi now hangs under lo or under old, and old's tree is still to be joined.
        if (old == hi) return;
        a = old;
        b = lo;
    }
}

void main() {
    uvec4 r = region();
    uint i = element();
    if (i >= r.z * r.w) return;
    uint rx = i % r.z, ry = i / r.z;
    bool in_ = inside(r, rx, ry);
    if (pc.mode == SEG_LABEL_INIT) {
        labels[i] = in_ ? i : SEG_NO_LABEL;
        return;
    }
    if (!in_) return;
    if (pc.mode == SEG_LABEL_MERGE) {
        if (rx > 0u && inside(r, rx - 1u, ry)) unite(i, i - 1u);
        if (ry > 0u) {
            uint up = i - r.z;
            if (rx > 0u && inside(r, rx - 1u, ry - 1u)) unite(i, up - 1u);
            if (inside(r, rx, ry - 1u)) unite(i, up);
            if (rx + 1u < r.z && inside(r, rx + 1u, ry - 1u)) unite(i, up + 1u);
        }
        return;
    }
    uint root = find(i);
    labels[i] = root;
    if (in_box()) {
        if (rx == 0u || ry == 0u || rx + 1u == r.z || ry + 1u == r.w) atomicOr(root_flags[root], SEG_OPEN);
    } else {
        atomicAdd(areas[root], 1u);
        if (seg.has_person != 0u && plane_bit(PLANE_HIS, rx, ry)) atomicOr(root_flags[root], SEG_NEAR);
    }
}
