#version 450
// segment_morph: one pass of a binary erosion or dilation with a square of radius `pc.arg`
// (CPU twin: `segment::morph::erode` and `dilate`, whose two passes these are), one invocation per
// word: SEG_MORPH_ROWS along the row (32 pixels at a time, shifted), SEG_MORPH_COLUMNS down the
// column; SEG_MORPH_ALL for erosion. Pixels outside the image are neutral, as in the twin.
// Integer only: exact.
#include "segment_common.glsl"
layout(local_size_x = SEG_WG_SIZE) in;

void main() {
    uint w = element();
    if (w >= seg.stride * seg.height) return;
    bool all_ = (pc.mode & SEG_MORPH_ALL) != 0u;
    uint neutral = all_ ? 0xffffffffu : 0u;
    uint last = (seg.width % 32u) == 0u ? 0xffffffffu : (1u << (seg.width % 32u)) - 1u;
    uint stride = seg.stride, y = w / stride, i = w % stride, r = pc.arg;
    uint src = pc.src * seg.plane_words;
    uint acc;
    if ((pc.mode & 1u) == SEG_MORPH_ROWS) {
        // The row's words i - 1, i, i + 1, the last one's bits past the width neutral.
        uint row = src + y * stride;
        uint here = planes[row + i];
        if (i == stride - 1u) here = (here & last) | (neutral & ~last);
        uint right = neutral, left = neutral;
        if (i + 1u < stride) {
            right = planes[row + i + 1u];
            if (i + 1u == stride - 1u) right = (right & last) | (neutral & ~last);
        }
        if (i > 0u) left = planes[row + i - 1u];
        acc = here;
        for (uint s = 1u; s <= r; s++) {
            // Bit x of a word is pixel x: `>> s` brings pixel x + s to x, `<< s` pixel x - s.
            uint a = (here >> s) | (right << (32u - s));
            uint b = (here << s) | (left >> (32u - s));
            acc = all_ ? (acc & a & b) : (acc | a | b);
        }
    } else {
        uint y0 = y >= r ? y - r : 0u, y1 = min(y + r, seg.height - 1u);
        acc = neutral;
        for (uint yy = y0; yy <= y1; yy++) {
            uint v = planes[src + yy * stride + i];
            acc = all_ ? (acc & v) : (acc | v);
        }
        if (i == stride - 1u) acc &= last;
    }
    planes[pc.dst * seg.plane_words + w] = acc;
}
