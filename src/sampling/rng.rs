//! PCG32 (O'Neill 2014, "PCG: A Family of Simple Fast Space-Efficient Statistically Good
//! Algorithms for Random Number Generation"), seeded per work item by a SplitMix64 hash.

/// What a random stream belongs to. Streams with different keys are independent.
#[derive(Clone, Copy, Debug)]
pub enum StreamKey {
    /// Camera sample `sample` of pixel `index` (row-major).
    Pixel { index: u64, sample: u64 },
    /// Photon path `index` of photon pass `pass`, for photon map `map`.
    Photon { map: u64, pass: u64, index: u64 },
    /// Anything else: a purpose tag and an index.
    Other { purpose: u64, index: u64 },
}

/// SplitMix64's finaliser: a good 64-bit mixer (Steele et al. 2014).
#[inline]
pub fn mix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

#[derive(Clone, Debug)]
pub struct Rng {
    state: u64,
    inc: u64,
}

impl Rng {
    const MULT: u64 = 6364136223846793005;

    /// A generator for one work item of a run with the given seed.
    pub fn new(seed: u64, key: StreamKey) -> Rng {
        let (a, b, c) = match key {
            StreamKey::Pixel { index, sample } => (1, index, sample),
            StreamKey::Photon { map, pass, index } => (2 + map, pass, index),
            StreamKey::Other { purpose, index } => (1000 + purpose, index, 0),
        };
        let h1 = mix64(seed ^ mix64(a));
        let h2 = mix64(h1 ^ mix64(b.wrapping_add(0x1234_5678)));
        let h3 = mix64(h2 ^ mix64(c.wrapping_add(0x8765_4321)));
        Rng::from_state(h3, mix64(h3 ^ h1))
    }

    fn from_state(init: u64, seq: u64) -> Rng {
        let mut r = Rng { state: 0, inc: (seq << 1) | 1 };
        r.next_u32();
        r.state = r.state.wrapping_add(init);
        r.next_u32();
        r
    }

    #[inline]
    pub fn next_u32(&mut self) -> u32 {
        let old = self.state;
        self.state = old.wrapping_mul(Self::MULT).wrapping_add(self.inc);
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        let rot = (old >> 59) as u32;
        xorshifted.rotate_right(rot)
    }

    /// Uniform in [0, 1), never 1 (24 bits of mantissa).
    #[inline]
    pub fn f32(&mut self) -> f32 {
        (self.next_u32() >> 8) as f32 * (1.0 / 16_777_216.0)
    }

    #[inline]
    pub fn vec2(&mut self) -> glam::Vec2 {
        let x = self.f32();
        glam::Vec2::new(x, self.f32())
    }

    /// Uniform integer in 0..n (n > 0), Lemire's multiply-shift (bias < 2^-32 n).
    #[inline]
    pub fn below(&mut self, n: u32) -> u32 {
        ((self.next_u32() as u64 * n as u64) >> 32) as u32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_are_reproducible_and_distinct() {
        let mut a = Rng::new(7, StreamKey::Pixel { index: 3, sample: 0 });
        let mut b = Rng::new(7, StreamKey::Pixel { index: 3, sample: 0 });
        let mut c = Rng::new(7, StreamKey::Pixel { index: 3, sample: 1 });
        let va: Vec<u32> = (0..8).map(|_| a.next_u32()).collect();
        let vb: Vec<u32> = (0..8).map(|_| b.next_u32()).collect();
        let vc: Vec<u32> = (0..8).map(|_| c.next_u32()).collect();
        assert_eq!(va, vb);
        assert_ne!(va, vc);
    }

    #[test]
    fn uniform_mean_and_range() {
        let mut r = Rng::new(1, StreamKey::Other { purpose: 0, index: 0 });
        let n = 200_000;
        let mut sum = 0.0f64;
        for _ in 0..n {
            let x = r.f32();
            assert!((0.0..1.0).contains(&x));
            sum += x as f64;
        }
        let mean = sum / n as f64;
        // σ of the mean = 1/sqrt(12 n) ≈ 6.5e-4; 5σ bound.
        assert!((mean - 0.5).abs() < 3.3e-3, "mean {mean}");
    }
}
