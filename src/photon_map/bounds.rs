//! Axis-aligned boxes for kd-tree cells (photon bounds, leaf cells for the seed's
//! Figure 1 debug picture).
use glam::Vec3;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    pub min: Vec3,
    pub max: Vec3,
}

impl Bounds {
    /// The empty box (min = +∞, max = −∞): the identity of [`Bounds::grow`].
    pub const EMPTY: Bounds = Bounds { min: Vec3::INFINITY, max: Vec3::NEG_INFINITY };

    pub fn new(min: Vec3, max: Vec3) -> Bounds {
        Bounds { min, max }
    }

    /// The bounds of a set of points.
    pub fn of_points(points: impl IntoIterator<Item = Vec3>) -> Bounds {
        points.into_iter().fold(Bounds::EMPTY, |b, p| b.grow(p))
    }

    #[inline]
    pub fn grow(self, p: Vec3) -> Bounds {
        Bounds { min: self.min.min(p), max: self.max.max(p) }
    }

    pub fn is_empty(&self) -> bool {
        self.min.cmpgt(self.max).any()
    }

    /// `max - min`, zero for an empty box.
    pub fn extent(&self) -> Vec3 {
        if self.is_empty() { Vec3::ZERO } else { self.max - self.min }
    }

    /// The axis of largest extent (0 = x on ties).
    pub fn longest_axis(&self) -> usize {
        let e = self.extent();
        if e.x >= e.y && e.x >= e.z {
            0
        } else if e.y >= e.z {
            1
        } else {
            2
        }
    }

    /// Squared distance from `q` to the box (0 inside).
    pub fn dist2(&self, q: Vec3) -> f32 {
        let d = (self.min - q).max(q - self.max).max(Vec3::ZERO);
        d.length_squared()
    }

    /// Splits at `split` on `axis` into the (≤ split, ≥ split) halves.
    pub fn split(&self, axis: usize, split: f32) -> (Bounds, Bounds) {
        let (mut lo, mut hi) = (*self, *self);
        lo.max[axis] = split;
        hi.min[axis] = split;
        (lo, hi)
    }
}
