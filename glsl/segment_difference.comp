#version 450
// segment_difference: the raw foreground of one frame (CPU twin: `segment::difference`), one
// invocation per word of 32 pixels, in the twin's arithmetic (`precise`: no fused multiply-adds,
// the twin has none). Two passes, as the twin's one loop and its tail:
// - SEG_DIFFERENCE_SURE: the pixels the threshold or the shadow rule calls foreground, into the
//   RAW plane, and the histogram of his sure colours (with its count, and the sum of the
//   histogram smoothed over neighbouring bins, which each pixel knows: its bin's neighbours);
// - SEG_DIFFERENCE_COLOURS: his unsure pixels that his colours explain (`colours::PersonColours`),
//   or'd into RAW, where he had enough sure ones.
// Exact to the twin where the arithmetic is IEEE (lavapipe), bar the colours pass, whose `exp`
// and `pow` are the driver's; elsewhere the division is within Vulkan's bounds, so the rare pixel
// at a threshold may differ (tests/segment_parity.rs says how much is allowed).
#include "segment_common.glsl"
layout(local_size_x = SEG_WG_SIZE) in;

const uint BACKGROUND = 0u, FOREGROUND = 1u, SURELY_HIS = 2u, UNSURE = 3u;

uint rgb_byte(uint i) {
    return (rgb[i >> 2u] >> ((i & 3u) * 8u)) & 255u;
}

// Squared distance of p from q scaled by s (`segment::dist2`).
float dist2(vec3 p, vec3 q, float s) {
    precise float a = p.x - s * q.x;
    precise float b = p.y - s * q.y;
    precise float c = p.z - s * q.z;
    precise float d = a * a + b * b + c * c;
    return d;
}

// What the twin's loop makes of pixel (x, y): background, foreground (surely his, where his
// area holds it) or unsure (with the background it is to be told from, and its noise).
uint classify(uint x, uint y, out vec3 p, out vec3 lit_out, out float sigma) {
    uint i = y * seg.width + x;
    p = vec3(float(rgb_byte(3u * i)), float(rgb_byte(3u * i + 1u)), float(rgb_byte(3u * i + 2u)));
    float g = seg.gain;
    precise vec3 lit = vec3(g * bg_mean[3u * i], g * bg_mean[3u * i + 1u], g * bg_mean[3u * i + 2u]);
    precise float t = max(seg.threshold, seg.sigmas * g * bg_spread[i]);
    bool person = seg.has_person != 0u;
    bool likely = person && plane_bit(PLANE_HIS, x, y);
    bool near = !likely && seg.person_colours > 0.0 && person && plane_bit(PLANE_NEAR, x, y);
    if (likely) t = seg.person_threshold * t;
    precise float tt = t * t;
    precise float noise = t * seg.noise_per_threshold;
    sigma = noise;
    lit_out = lit;
    if (dist2(p, lit, 1.0) <= tt) {
        return (near || (likely && seg.person_colours > 0.0)) ? UNSURE : BACKGROUND;
    }
    if (likely) return SURELY_HIS;
    // The dimming that best explains the pixel, and what is left once it is taken out.
    precise float ll = dist2(lit, vec3(0.0), 1.0);
    precise float dot_ = p.x * lit.x + p.y * lit.y + p.z * lit.z;
    precise float alpha = ll > 0.0 ? dot_ / ll : 1.0;
    if (alpha >= seg.shadow && alpha < 1.0 && dist2(p, lit, alpha) <= tt) {
        precise vec3 dimmed = vec3(alpha * lit.x, alpha * lit.y, alpha * lit.z);
        lit_out = dimmed;
        return near ? UNSURE : BACKGROUND;
    }
    return FOREGROUND;
}

uint bin_of(vec3 p) {
    uvec3 b = min(uvec3(p) >> 4u, uvec3(15u));
    return (b.x * 16u + b.y) * 16u + b.z;
}

// How many bins of the 3x3x3 box around bin b lie in the cube: how often the smoothing counts it.
uint neighbours(uint b) {
    uvec3 c = uvec3(b >> 8u, (b >> 4u) & 15u, b & 15u);
    uvec3 n = uvec3(3u) - uvec3(equal(c, uvec3(0u))) - uvec3(equal(c, uvec3(15u)));
    return n.x * n.y * n.z;
}

// The smoothed histogram at bin b (`PersonColours::new`'s density before its scale).
uint smoothed(uint b) {
    ivec3 c = ivec3(b >> 8u, (b >> 4u) & 15u, b & 15u);
    uint s = 0u;
    for (int r = max(c.x - 1, 0); r <= min(c.x + 1, 15); r++)
        for (int g = max(c.y - 1, 0); g <= min(c.y + 1, 15); g++)
            for (int k = max(c.z - 1, 0); k <= min(c.z + 1, 15); k++) s += hist[(r * 16 + g) * 16 + k];
    return s;
}

// `PersonColours::explains`.
bool explains(vec3 p, vec3 lit, float sigma) {
    precise float scale = 1.0 / (float(hist[SEG_HIST_TOTAL]) * 4096.0);
    precise float density = float(smoothed(bin_of(p))) * scale;
    precise float d2 = dist2(p, lit, 1.0);
    precise float s2 = sigma * sigma;
    precise float background = exp(-0.5 * d2 / s2) / pow(2.0 * 3.14159265358979 * s2, 1.5);
    return seg.person_colours * density > background;
}

void main() {
    uint w = element();
    if (w >= seg.stride * seg.height) return;
    uint y = w / seg.stride, x0 = (w % seg.stride) * 32u;
    bool colours = pc.mode == SEG_DIFFERENCE_COLOURS;
    if (colours && hist[SEG_HIST_SURE] < seg.min_sure) return;
    uint bits = colours ? planes[PLANE_RAW * seg.plane_words + w] : 0u;
    // His sure pixels of this word, and their weight in the smoothed sum: one atomic each per word.
    uint sure = 0u, total = 0u;
    for (uint b = 0u; b < 32u && x0 + b < seg.width; b++) {
        vec3 p, lit;
        float sigma;
        uint k = classify(x0 + b, y, p, lit, sigma);
        if (colours) {
            if (k == UNSURE && explains(p, lit, sigma)) bits |= 1u << b;
        } else if (k == FOREGROUND || k == SURELY_HIS) {
            bits |= 1u << b;
            if (k == SURELY_HIS) {
                uint bin = bin_of(p);
                atomicAdd(hist[bin], 1u);
                sure++;
                total += neighbours(bin);
            }
        }
    }
    if (sure != 0u) {
        atomicAdd(hist[SEG_HIST_SURE], sure);
        atomicAdd(hist[SEG_HIST_TOTAL], total);
    }
    planes[PLANE_RAW * seg.plane_words + w] = bits;
}
