//! The bounded max-heap of a k-nearest-neighbour search (Jensen 2001, §6.4: "a max-heap
//! of the photons found so far ... the largest distance is used to prune").
//!
//! The caller owns one heap per thread and reuses it for every query, so a query never
//! allocates. Until it holds k entries it is an unordered array (an O(1) push: the
//! first leaf of a search fills it without any sifting); when the k-th entry arrives it
//! is heapified once (Floyd, O(k)) and from then on a closer candidate replaces the
//! root and sifts down. [`KnnHeap::bound`] is the squared pruning radius: `max_r2`
//! while the heap is not full, else the k-th distance.

/// A photon found by a query: its index in the tree's `photons()` and its squared
/// distance to the query point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Neighbor {
    pub dist2: f32,
    pub index: u32,
}

#[derive(Clone, Debug, Default)]
pub struct KnnHeap {
    items: Vec<Neighbor>,
    k: usize,
    max_r2: f32,
    /// Current pruning radius², kept in a field so the hot loop reads one float.
    bound: f32,
}

impl KnnHeap {
    pub fn new() -> KnnHeap {
        KnnHeap::default()
    }

    /// Empties the heap for a new query of the `k` nearest within `max_r2`. Reserves `k`
    /// slots on first use only.
    pub fn reset(&mut self, k: usize, max_r2: f32) {
        self.items.clear();
        if self.items.capacity() < k {
            self.items.reserve(k);
        }
        self.k = k;
        self.max_r2 = max_r2;
        self.bound = if k == 0 { f32::NEG_INFINITY } else { max_r2 };
    }

    /// Squared pruning radius: a candidate is accepted iff `dist2 <= bound()` (and when
    /// the heap is full, `dist2 < bound()` — ties with the k-th distance keep the one
    /// already found).
    #[inline(always)]
    pub fn bound(&self) -> f32 {
        self.bound
    }

    pub fn is_full(&self) -> bool {
        self.items.len() >= self.k
    }

    pub fn len(&self) -> usize {
        self.items.len()
    }

    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }

    pub fn k(&self) -> usize {
        self.k
    }

    pub fn max_r2(&self) -> f32 {
        self.max_r2
    }

    /// The entries found, in heap order (not sorted).
    pub fn as_slice(&self) -> &[Neighbor] {
        &self.items
    }

    /// The largest squared distance held (−∞ when empty).
    pub fn max_dist2(&self) -> f32 {
        if self.is_full() {
            self.items.first().map_or(f32::NEG_INFINITY, |n| n.dist2)
        } else {
            self.items.iter().fold(f32::NEG_INFINITY, |m, n| m.max(n.dist2))
        }
    }

    /// Offers a candidate already known to satisfy `dist2 <= bound()`.
    #[inline(always)]
    pub fn push(&mut self, dist2: f32, index: u32) {
        let n = Neighbor { dist2, index };
        if self.items.len() < self.k {
            self.items.push(n);
            if self.items.len() == self.k {
                self.heapify();
                self.bound = self.items[0].dist2;
            }
        } else if dist2 < self.bound {
            self.items[0] = n;
            self.sift_down(0);
            self.bound = self.items[0].dist2;
        }
    }

    fn heapify(&mut self) {
        for i in (0..self.items.len() / 2).rev() {
            self.sift_down(i);
        }
    }

    #[inline(always)]
    fn sift_down(&mut self, mut i: usize) {
        let items = &mut self.items[..];
        let len = items.len();
        let x = items[i];
        loop {
            let l = 2 * i + 1;
            if l >= len {
                break;
            }
            let r = l + 1;
            let c = if r < len && items[r].dist2 > items[l].dist2 { r } else { l };
            if items[c].dist2 <= x.dist2 {
                break;
            }
            items[i] = items[c];
            i = c;
        }
        items[i] = x;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::photon_map::synthetic::Rng;

    #[test]
    fn keeps_the_k_smallest() {
        let mut rng = Rng::new(3);
        let mut heap = KnnHeap::new();
        for k in [1usize, 2, 5, 50, 200] {
            let values: Vec<f32> = (0..500).map(|_| rng.f32()).collect();
            heap.reset(k, 0.9);
            for (i, &v) in values.iter().enumerate() {
                if v <= heap.bound() {
                    heap.push(v, i as u32);
                }
            }
            let mut want: Vec<f32> = values.iter().copied().filter(|&v| v <= 0.9).collect();
            want.sort_by(f32::total_cmp);
            want.truncate(k);
            let mut got: Vec<f32> = heap.as_slice().iter().map(|n| n.dist2).collect();
            got.sort_by(f32::total_cmp);
            assert_eq!(got, want, "k={k}");
            assert_eq!(heap.max_dist2(), *want.last().unwrap());
            for n in heap.as_slice() {
                assert_eq!(values[n.index as usize], n.dist2);
            }
        }
    }

    #[test]
    fn k_zero_accepts_nothing() {
        let mut heap = KnnHeap::new();
        heap.reset(0, 1.0);
        assert!(!(0.0 <= heap.bound()));
        assert!(heap.is_empty());
    }
}
