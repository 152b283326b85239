// Included first by every segmentation stage: the generated layout (segment_layout.glsl) and the
// helpers they share: which element an invocation has, and reading the bit planes.
#include "segment_layout.glsl"

// The invocation's element (a word of 32 pixels, or one pixel): workgroups are laid out along x,
// then y, as a large image needs more than a dispatch's 65,535 along x.
uint element() {
    return (gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x) * SEG_WG_SIZE + gl_LocalInvocationID.x;
}

uint plane_word(uint p, uint w) {
    return planes[p * seg.plane_words + w];
}

bool plane_bit(uint p, uint x, uint y) {
    return ((plane_word(p, y * seg.stride + (x >> 5u)) >> (x & 31u)) & 1u) != 0u;
}
