//! 8-bit sRGB encoding by table: `(linear_to_srgb(c) · 255 + 0.5) as u8` without a `powf`
//! per channel.
//!
//! Why: writing a 500x500 PNG spent ~750k `powf` calls in the encoding loop, a visible
//! part of a sub-second run's output time. The result is bit-for-bit the formula's: the
//! table holds, for each code v, the smallest linear value that the formula maps to v or
//! more (found by bisection over f32 bit patterns, which order like the values for
//! positive floats), and an encoding counts the thresholds at or below its input. The
//! count at the start of the input's bucket comes from a second table indexed by the
//! input's top 18 bits (exponent and 9 mantissa bits): buckets are then a constant 0.2 %
//! of their value wide, narrower than a code everywhere on the curve (the steep linear toe
//! included), so at most one threshold falls inside a bucket and an encoding is a load
//! and a compare. (Buckets of equal width, 4096 over [0, 1], held several codes each in
//! the dark values and cost a loop with a mispredicted exit: ~8 ns per channel.)
use super::linear_to_srgb;
use std::sync::OnceLock;

/// The formula the table reproduces, for `c` in [0, 1].
#[inline]
fn formula(c: f32) -> u8 {
    (linear_to_srgb(c) * 255.0 + 0.5) as u8
}

/// Buckets are the inputs' f32 bit patterns shifted right by this much.
const SHIFT: u32 = 14;
/// Buckets over [0, 1] (1.0's bucket included).
const BUCKETS: usize = (1.0f32.to_bits() >> SHIFT) as usize + 1;

struct Table {
    /// `threshold[v]`: the smallest c in [0, 1] with `formula(c) >= v` (v = 1..=255;
    /// index 0 unused), +∞ if none.
    threshold: [f32; 256],
    /// `start[b]`: `formula` of the smallest input in bucket `b`.
    start: Vec<u8>,
}

fn table() -> &'static Table {
    static TABLE: OnceLock<Table> = OnceLock::new();
    TABLE.get_or_init(|| {
        let mut threshold = [f32::INFINITY; 256];
        for (v, t) in threshold.iter_mut().enumerate().skip(1) {
            if formula(1.0) < v as u8 {
                continue;
            }
            // Smallest bit pattern in [0, 1.0] whose value encodes to ≥ v.
            let (mut lo, mut hi) = (0u32, 1.0f32.to_bits());
            while lo < hi {
                let mid = lo + (hi - lo) / 2;
                if formula(f32::from_bits(mid)) >= v as u8 { hi = mid } else { lo = mid + 1 }
            }
            *t = f32::from_bits(lo);
        }
        // Each bucket's start value, encoded by counting the thresholds at or below it
        // (both ascend, so one merge-like pass; no `powf`).
        let mut start = vec![0u8; BUCKETS];
        let mut v = 0usize;
        for (b, s) in start.iter_mut().enumerate() {
            let x = f32::from_bits((b as u32) << SHIFT);
            while v < 255 && threshold[v + 1] <= x {
                v += 1;
            }
            *s = v as u8;
        }
        Table { threshold, start }
    })
}

/// `(linear_to_srgb(c) · 255 + 0.5) as u8` for `c` clamped to [0, 1] (NaN gives 0).
#[inline]
pub fn linear_to_srgb8(c: f32) -> u8 {
    let t = table();
    let c = if c >= 0.0 { c.min(1.0) } else { 0.0 };
    let mut v = t.start[(c.to_bits() >> SHIFT) as usize];
    // At most one step (see the module notes); a loop keeps it exact regardless.
    while v < 255 && c >= t.threshold[v as usize + 1] {
        v += 1;
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equals_the_formula_at_every_threshold_and_between() {
        let t = table();
        let mut checked = 0;
        for v in 1..=255usize {
            let th = t.threshold[v];
            if !th.is_finite() {
                continue;
            }
            // The threshold itself and its float neighbours on both sides.
            for d in -3i64..=3 {
                let c = f32::from_bits((th.to_bits() as i64 + d).clamp(0, 1.0f32.to_bits() as i64) as u32);
                assert_eq!(linear_to_srgb8(c), formula(c), "at {c:e} (threshold of {v})");
                checked += 1;
            }
        }
        for i in 0..=200_000 {
            let c = i as f32 / 200_000.0;
            assert_eq!(linear_to_srgb8(c), formula(c), "at {c}");
        }
        // Every 97th f32 bit pattern in [0, 1], and every bucket's first and last value.
        for bits in (0..=1.0f32.to_bits()).step_by(97).chain((0..BUCKETS as u32).flat_map(|b| [b << SHIFT, ((b + 1) << SHIFT) - 1])) {
            let c = f32::from_bits(bits.min(1.0f32.to_bits()));
            assert_eq!(linear_to_srgb8(c), formula(c), "at {c:e}");
        }
        // At most one threshold inside any bucket: an encoding takes at most one step.
        let t = table();
        for b in 0..BUCKETS - 1 {
            let end = f32::from_bits(((b as u32 + 1) << SHIFT) - 1);
            let v = t.start[b] as usize;
            assert!(v + 2 > 255 || t.threshold[v + 2] > end, "bucket {b} holds two thresholds");
        }
        assert!(checked > 1500);
        assert_eq!(linear_to_srgb8(-1.0), 0);
        assert_eq!(linear_to_srgb8(f32::NAN), 0);
        assert_eq!(linear_to_srgb8(7.0), 255);
        assert_eq!(linear_to_srgb8(1.0), 255);
    }
}
