// MT19937, one generator per invocation, the same streams as `rand_mt::Mt19937GenRand32`.
// The state of generator g of G is interleaved (word i at rng[i * G + g]) so that neighbouring
// invocations touch neighbouring words; its index is at rng[MT_STATE_WORDS * G + g]. The twist is
// done one word per draw, which yields exactly the reference's block twist (each word is replaced using
// the words after it, the already replaced ones where the index wraps).

void mt_seed(uint g, uint G, uint seed) {
    uint x = seed;
    rng[g] = x;
    for (uint i = 1u; i < MT_STATE_WORDS; i++) {
        x = 1812433253u * (x ^ (x >> 30)) + i;
        rng[i * G + g] = x;
    }
    rng[MT_STATE_WORDS * G + g] = 0u;
}

uint mt_next(uint g, uint G) {
    uint i = rng[MT_STATE_WORDS * G + g];
    uint j = i + 1u == MT_STATE_WORDS ? 0u : i + 1u;
    uint m = i + 397u >= MT_STATE_WORDS ? i + 397u - MT_STATE_WORDS : i + 397u;
    uint y = (rng[i * G + g] & 0x80000000u) | (rng[j * G + g] & 0x7fffffffu);
    uint v = rng[m * G + g] ^ (y >> 1) ^ ((y & 1u) * 0x9908b0dfu);
    rng[i * G + g] = v;
    rng[MT_STATE_WORDS * G + g] = j;
    v ^= v >> 11;
    v ^= (v << 7) & 0x9d2c5680u;
    v ^= (v << 15) & 0xefc60000u;
    v ^= v >> 18;
    return v;
}

// `pso::rng::unit`: the top 24 bits, exact in float.
float mt_unit(uint g, uint G) {
    return float(mt_next(g, G) >> 8) * (1.0 / 16777216.0);
}

// `pso::rng::stream_seed`: SplitMix64's finaliser over (seed, frame, step, particle, dof).
uint64_t mix64(uint64_t z) {
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9UL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebUL;
    return z ^ (z >> 31);
}

uint stream_seed(uint seed, uint frame, uint step_, uint particle, uint dof) {
    uint64_t h = mix64(uint64_t(seed));
    h = mix64(h ^ uint64_t(frame));
    h = mix64(h ^ uint64_t(step_));
    h = mix64(h ^ uint64_t(particle));
    h = mix64(h ^ uint64_t(dof));
    return uint(h >> 32);
}
