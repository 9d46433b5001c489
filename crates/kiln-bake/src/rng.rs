//! Deterministic random numbers: every sample's numbers come from hashing (seed, texel,
//! sample, dimension), so a bake gives the same bytes whatever the thread count or order.

/// A 64-bit mix (splitmix64's finaliser): a good hash of a counter.
#[inline]
pub fn mix64(mut x: u64) -> u64 {
    x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    x ^ (x >> 31)
}

/// A small generator for one texel's work, seeded from the bake seed and the texel's key.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    /// The generator for `key` (a texel) in `stream` (a stage of the bake) under `seed`.
    pub fn new(seed: u64, stream: u64, key: u64) -> Self {
        Rng(mix64(seed ^ mix64(stream.wrapping_add(0x9e37_79b9_7f4a_7c15)) ^ mix64(key.wrapping_mul(0xd1b5_4a32_d192_ed03))))
    }

    /// The next 64 random bits.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        mix64(self.0)
    }

    /// Uniform in [0, 1).
    #[inline]
    pub fn next_f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 * (1.0 / (1u64 << 24) as f32)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_are_reproducible_and_distinct() {
        let a: Vec<f32> = (0..8)
            .map({
                let mut r = Rng::new(7, 1, 42);
                move |_| r.next_f32()
            })
            .collect();
        let b: Vec<f32> = (0..8)
            .map({
                let mut r = Rng::new(7, 1, 42);
                move |_| r.next_f32()
            })
            .collect();
        let c: Vec<f32> = (0..8)
            .map({
                let mut r = Rng::new(7, 1, 43);
                move |_| r.next_f32()
            })
            .collect();
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert!(a.iter().all(|v| (0.0..1.0).contains(v)));
        // Roughly uniform.
        let mut r = Rng::new(1, 2, 3);
        let mean: f32 = (0..10_000).map(|_| r.next_f32()).sum::<f32>() / 10_000.0;
        assert!((mean - 0.5).abs() < 0.01);
    }
}
