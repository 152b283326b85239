//! Random streams: one MT19937 per (particle, DOF) and step, seeded from the run's seed, the frame,
//! the step, the particle and the DOF. Each stream is independent of every other, so the GPU can give
//! each invocation its own generator and reproduce the CPU's draws exactly.

use rand_mt::Mt19937GenRand32;

/// SplitMix64's finaliser: a well-mixed 64-bit hash of a 64-bit value.
fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58476d1ce4e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d049bb133111eb);
    z ^ (z >> 31)
}

/// The MT19937 seed of one stream.
pub fn stream_seed(seed: u32, frame: u32, step: u32, particle: u32, dof: u32) -> u32 {
    let mut h = mix64(seed as u64);
    for x in [frame, step, particle, dof] {
        h = mix64(h ^ x as u64);
    }
    (h >> 32) as u32
}

/// A new generator for one stream.
pub fn stream(seed: u32, frame: u32, step: u32, particle: u32, dof: u32) -> Mt19937GenRand32 {
    Mt19937GenRand32::new(stream_seed(seed, frame, step, particle, dof))
}

/// A uniform number in [0, 1) from the top 24 bits of a draw (exact in `f32` on both backends).
pub fn unit(r: &mut Mt19937GenRand32) -> f32 {
    (r.next_u32() >> 8) as f32 * (1.0 / (1u32 << 24) as f32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mt19937_reference_output() {
        // init_genrand(5489): the first output of the reference implementation.
        assert_eq!(Mt19937GenRand32::new(5489).next_u32(), 3499211612);
    }

    #[test]
    fn streams_differ_and_repeat() {
        let a: Vec<u32> = (0..4).map(|d| stream_seed(1, 0, 0, 0, d)).collect();
        let mut b = a.clone();
        b.dedup();
        assert_eq!(a.len(), b.len());
        assert_eq!(stream(9, 1, 2, 3, 4).next_u32(), stream(9, 1, 2, 3, 4).next_u32());
        let mut r = stream(1, 0, 0, 0, 0);
        assert!((0..1000).map(|_| unit(&mut r)).all(|u| (0.0..1.0).contains(&u)));
    }
}
