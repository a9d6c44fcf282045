//! The binary's global allocator: the system allocator, except that blocks of at least
//! [`HUGE_MIN`] bytes are 2 MiB-aligned, rounded up to whole 2 MiB pages and advised
//! `MADV_HUGEPAGE` before anything touches them, so that the kernel backs them with
//! transparent huge pages on first touch (Linux, THP in `madvise` or `always` mode;
//! elsewhere, or when the kernel declines, they are ordinary pages).
//!
//! Why: a run's big arrays (250k pixel entities' component columns, the SPPM per-pixel
//! arrays, the photon maps and their build buffers, the film and its encodings) are
//! written once, fresh, and on this VM a fresh 4 KiB page costs ~3.6 µs to fault in:
//! ~0.9 ms per MB on one thread, ~8x the cost of writing the bytes (measured: 64 MB
//! touched in 46–63 ms on small pages, ~10 ms on huge pages; a 500x500 ring run touches
//! ~95 MB and spent ~17 % of its CPU time in the page-fault path, `perf record`). Embree
//! allocates its large buffers the same way (Wald et al. 2014, `os_malloc` with
//! `MADV_HUGEPAGE`). Small blocks, which the allocator recycles, are left alone.
//!
//! The cost: a big block's last huge page is whole, so resident memory can grow by up to
//! 2 MiB per live big block. Only the binary installs it (`src/main.rs`); the library and
//! its tests use whatever allocator the embedding program has.
use std::alloc::{GlobalAlloc, Layout, System};

/// Huge page size on x86_64 (the usual transparent huge page size on aarch64 too).
const HUGE_PAGE: usize = 2 << 20;
/// Blocks at least this big go on huge pages. Below a few MB the rounding to whole huge
/// pages would waste a large fraction.
pub const HUGE_MIN: usize = 1 << 20;

pub struct HugePageAlloc;

/// The layout a big block really has: 2 MiB-aligned, whole 2 MiB pages.
#[inline]
fn big_layout(l: Layout) -> Option<Layout> {
    if l.size() < HUGE_MIN {
        return None;
    }
    let size = l.size().checked_add(HUGE_PAGE - 1)? & !(HUGE_PAGE - 1);
    Layout::from_size_align(size, l.align().max(HUGE_PAGE)).ok()
}

#[cfg(target_os = "linux")]
#[inline]
fn advise(p: *mut u8, size: usize) {
    // SAFETY: `p..p + size` is a live allocation we own; MADV_HUGEPAGE only changes how the
    // kernel backs it (advice: failure leaves it on small pages).
    unsafe {
        libc::madvise(p.cast(), size, libc::MADV_HUGEPAGE);
    }
}

#[cfg(not(target_os = "linux"))]
#[inline]
fn advise(_p: *mut u8, _size: usize) {}

// SAFETY: every block is allocated and freed by `System` with one and the same layout
// (`big_layout(l)` for big blocks, `l` otherwise, decided by `l.size()` alone, which
// `dealloc` and `realloc` receive unchanged), so `System`'s contract holds.
unsafe impl GlobalAlloc for HugePageAlloc {
    #[inline]
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        match big_layout(l) {
            Some(b) => {
                // SAFETY: `b` has a non-zero size (≥ HUGE_MIN).
                let p = unsafe { System.alloc(b) };
                if !p.is_null() {
                    advise(p, b.size());
                }
                p
            }
            // SAFETY: the caller's layout, passed through.
            None => unsafe { System.alloc(l) },
        }
    }

    #[inline]
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        // SAFETY: `p` came from `alloc` with this `l`, hence from `System` with this layout.
        unsafe { System.dealloc(p, big_layout(l).unwrap_or(l)) }
    }

    #[inline]
    unsafe fn alloc_zeroed(&self, l: Layout) -> *mut u8 {
        match big_layout(l) {
            Some(_) => {
                // Advised first, then zeroed by us: the zeroing is the first touch, so the
                // pages come as huge pages.
                // SAFETY: as in `alloc`; the block holds at least `l.size()` bytes.
                let p = unsafe { self.alloc(l) };
                if !p.is_null() {
                    unsafe { std::ptr::write_bytes(p, 0, l.size()) };
                }
                p
            }
            // SAFETY: the caller's layout, passed through.
            None => unsafe { System.alloc_zeroed(l) },
        }
    }

    #[inline]
    unsafe fn realloc(&self, p: *mut u8, l: Layout, new_size: usize) -> *mut u8 {
        if l.size() < HUGE_MIN && new_size < HUGE_MIN {
            // SAFETY: small to small: `System` owns the block with layout `l`.
            return unsafe { System.realloc(p, l, new_size) };
        }
        // SAFETY: `new_size` with `l`'s alignment is a valid layout (the caller's contract).
        let nl = unsafe { Layout::from_size_align_unchecked(new_size, l.align()) };
        // SAFETY: a fresh block of the new layout, the old contents copied, the old block
        // freed with its own layout.
        unsafe {
            let q = self.alloc(nl);
            if !q.is_null() {
                std::ptr::copy_nonoverlapping(p, q, l.size().min(new_size));
                self.dealloc(p, l);
            }
            q
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Big blocks are 2 MiB-aligned and usable to their last byte, zeroed when asked,
    /// keep their contents through growth and shrinkage across the threshold; small
    /// blocks pass through.
    #[test]
    fn blocks_round_trip_across_the_threshold() {
        let a = HugePageAlloc;
        unsafe {
            for size in [16, HUGE_MIN - 1, HUGE_MIN, HUGE_MIN + 1, 3 * HUGE_MIN + 12345] {
                let l = Layout::from_size_align(size, 8).unwrap();
                let p = a.alloc_zeroed(l);
                assert!(!p.is_null());
                if size >= HUGE_MIN {
                    assert_eq!(p as usize % HUGE_PAGE, 0, "{size}");
                }
                let s = std::slice::from_raw_parts_mut(p, size);
                assert!(s.iter().all(|&b| b == 0), "{size}: not zeroed");
                s[size - 1] = 7;
                s[0] = 3;
                // Grow past (or further beyond) the threshold, then shrink below it.
                let q = a.realloc(p, l, size * 2 + HUGE_MIN);
                assert_eq!((*q, *q.add(size - 1)), (3, 7), "{size}: grow");
                let ql = Layout::from_size_align(size * 2 + HUGE_MIN, 8).unwrap();
                let r = a.realloc(q, ql, 8);
                assert_eq!(*r, 3, "{size}: shrink");
                a.dealloc(r, Layout::from_size_align(8, 8).unwrap());
            }
        }
    }
}
