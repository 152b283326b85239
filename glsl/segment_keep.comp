#version 450
// segment_keep: what the components leave of the mask (CPU twins: `components::fill_holes`,
// `keep_large` and `keep_large_near`, where the twin's labels are segment_label's).
// - SEG_KEEP_FILL (a word each): plane `pc.src` with the holes of his area filled into `pc.dst`:
//   his pixels of a background component of the box that does not reach its edge.
// - SEG_KEEP_LARGEST (a pixel each): every root's area into the largest, of all and of those
//   reaching into his area.
// - SEG_KEEP_KEEP (a word each): the components of `pc.src` at least `min_component` of the
//   largest candidate (those reaching into his area, where any does), compared in double as the
//   twin does; cut to or joined with his mask (`combine`), into the OUT plane, with its count
//   and box.
// Integer only, and the twin's double comparison: exact.
#include "segment_common.glsl"
layout(local_size_x = SEG_WG_SIZE) in;

void fill(uint w) {
    uint y = w / seg.stride, x0 = (w % seg.stride) * 32u;
    uint bits = plane_word(pc.src, w);
    if (seg.box_w != 0u && y >= seg.box_y0 && y < seg.box_y0 + seg.box_h) {
        for (uint b = 0u; b < 32u && x0 + b < seg.width; b++) {
            uint x = x0 + b;
            if (x < seg.box_x0 || x >= seg.box_x0 + seg.box_w || (bits >> b & 1u) != 0u || !plane_bit(PLANE_HIS, x, y)) continue;
            uint root = labels[(y - seg.box_y0) * seg.box_w + (x - seg.box_x0)];
            if ((root_flags[root] & SEG_OPEN) == 0u) bits |= 1u << b;
        }
    }
    planes[pc.dst * seg.plane_words + w] = bits;
}

void largest(uint i) {
    if (i >= seg.width * seg.height || labels[i] != i) return;
    uint a = areas[i];
    atomicMax(summary.largest_all, a);
    if ((root_flags[i] & SEG_NEAR) != 0u) {
        atomicMax(summary.largest_near, a);
        atomicOr(summary.any_near, 1u);
    }
}

void keep(uint w) {
    uint y = w / seg.stride, x0 = (w % seg.stride) * 32u;
    uint src = plane_word(pc.src, w), bits = 0u;
    bool near_only = seg.has_person != 0u && summary.any_near != 0u;
    double largest = double(near_only ? summary.largest_near : summary.largest_all);
    for (uint b = 0u; b < 32u && x0 + b < seg.width; b++) {
        if ((src >> b & 1u) == 0u) continue;
        uint root = labels[y * seg.width + x0 + b];
        bool candidate = !near_only || (root_flags[root] & SEG_NEAR) != 0u;
        if (candidate && double(areas[root]) >= double(seg.min_component) * largest) bits |= 1u << b;
    }
    uint mask = plane_word(PLANE_PERSON_MASK, w);
    if (seg.combine == SEG_COMBINE_WITHIN) bits &= mask;
    if (seg.combine == SEG_COMBINE_UNION) bits |= mask;
    planes[PLANE_OUT * seg.plane_words + w] = bits;
    if (bits == 0u) return;
    atomicAdd(summary.count, bitCount(bits));
    atomicOr(summary.any, 1u);
    atomicMax(summary.x0_flipped, seg.width - 1u - (x0 + uint(findLSB(bits))));
    atomicMax(summary.x1, x0 + uint(findMSB(bits)));
    atomicMax(summary.y0_flipped, seg.height - 1u - y);
    atomicMax(summary.y1, y);
}

void main() {
    uint e = element();
    if (pc.mode == SEG_KEEP_LARGEST) {
        largest(e);
        return;
    }
    if (e >= seg.stride * seg.height) return;
    if (pc.mode == SEG_KEEP_FILL) fill(e);
    else keep(e);
}
