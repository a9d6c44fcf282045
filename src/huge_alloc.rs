//! The binary's global allocator: the system allocator, except that blocks of at least
//! [`HUGE_MIN`] bytes are their own anonymous mappings, advised `MADV_HUGEPAGE` before
//! anything touches them, so that the kernel backs them with transparent huge pages on
//! first touch (Linux, THP in `madvise` or `always` mode; elsewhere, or when the kernel
//! declines, they are ordinary pages), and grown or shrunk by `mremap`, which moves page
//! tables instead of copying bytes.
//!
//! Why: a run's big arrays (250k pixel entities' component columns, the SPPM per-pixel
//! arrays, the photon maps and their build buffers, the film and its encodings) are
//! written once, fresh, and on this VM a fresh 4 KiB page costs ~3.6 µs to fault in:
//! ~0.9 ms per MB on one thread, ~8x the cost of writing the bytes (measured: 64 MB
//! touched in 46–63 ms on small pages, ~10 ms on huge pages; a 500x500 ring run touched
//! ~95 MB and spent ~17 % of its CPU time in the page-fault path, `perf record`). Embree
//! allocates its large buffers the same way (Wald et al. 2014, `os_malloc` with
//! `MADV_HUGEPAGE`). Growth by `mremap` matters as much: a growing `Vec` (photon stores,
//! bevy tables) would otherwise copy itself into fresh, freshly zeroed huge pages at
//! every doubling (glibc's own `realloc` of large blocks also uses `mremap`). Small
//! blocks, which the allocator recycles, are left to it.
//!
//! Mappings are rounded up to whole 2 MiB pages, which Linux (≥ 6.7) starts on a 2 MiB
//! boundary, so whole blocks are covered (on older kernels the unaligned head and tail
//! stay on small pages). The cost: resident memory can grow by up to 2 MiB per live big
//! block (the Cornell box at the seed's settings peaks at ~142 MB instead of ~118 MB).
//! Only the binary installs this allocator (`src/main.rs`); the library and its tests use
//! whatever allocator the embedding program has.
use std::alloc::{GlobalAlloc, Layout, System};

/// Blocks at least this big get their own huge-page mapping.
pub const HUGE_MIN: usize = 1 << 20;
/// mmap's alignment (blocks needing more alignment stay with `System`).
const PAGE: usize = 4096;
/// Mappings are whole huge pages long: the kernel then starts them on a 2 MiB boundary
/// (Linux ≥ 6.7 aligns anonymous mappings whose length is a multiple of it), so the
/// whole block can be huge pages; an unaligned 1–4 MiB block would hold none.
const HUGE_PAGE: usize = 2 << 20;

pub struct HugePageAlloc;

/// Whether a block of this layout is a mapping of its own.
#[inline]
fn is_big(size: usize, align: usize) -> bool {
    cfg!(target_os = "linux") && size >= HUGE_MIN && align <= PAGE
}

#[inline]
fn map_len(size: usize) -> usize {
    size.div_ceil(HUGE_PAGE) * HUGE_PAGE
}

#[cfg(target_os = "linux")]
mod os {
    use std::ptr::null_mut;
    /// A fresh zero-filled mapping of `len` bytes, advised onto huge pages; null on failure.
    pub fn map(len: usize) -> *mut u8 {
        // SAFETY: an anonymous private mapping at an address of the kernel's choosing
        // touches no existing memory.
        unsafe {
            let p = libc::mmap(null_mut(), len, libc::PROT_READ | libc::PROT_WRITE, libc::MAP_PRIVATE | libc::MAP_ANONYMOUS, -1, 0);
            if p == libc::MAP_FAILED {
                return null_mut();
            }
            libc::madvise(p, len, libc::MADV_HUGEPAGE);
            p.cast()
        }
    }
    /// # Safety
    /// `p..p + len` must be a mapping made by [`map`] or [`remap`], not used afterwards.
    pub unsafe fn unmap(p: *mut u8, len: usize) {
        unsafe { libc::munmap(p.cast(), len) };
    }
    /// # Safety
    /// As [`unmap`] for `p..p + old`; on success the old range must not be used again.
    pub unsafe fn remap(p: *mut u8, old: usize, new: usize) -> *mut u8 {
        unsafe {
            let q = libc::mremap(p.cast(), old, new, libc::MREMAP_MAYMOVE);
            if q == libc::MAP_FAILED {
                return null_mut();
            }
            libc::madvise(q, new, libc::MADV_HUGEPAGE);
            q.cast()
        }
    }
}

#[cfg(not(target_os = "linux"))]
mod os {
    // Never called: `is_big` is false off Linux.
    pub fn map(_len: usize) -> *mut u8 {
        std::ptr::null_mut()
    }
    pub unsafe fn unmap(_p: *mut u8, _len: usize) {}
    pub unsafe fn remap(_p: *mut u8, _old: usize, _new: usize) -> *mut u8 {
        std::ptr::null_mut()
    }
}

// SAFETY: a block is a mapping of its own exactly when `is_big(size, align)` of its layout
// holds, which `dealloc` and `realloc` receive unchanged, so every block is freed or
// resized by the same party (the kernel or `System`) that made it, with its own length.
// Mappings are page-aligned (≥ the layout's alignment, which `is_big` bounds by a page),
// zero-filled (so `alloc_zeroed` needs no pass of its own), and `mremap` keeps contents.
unsafe impl GlobalAlloc for HugePageAlloc {
    #[inline]
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        if is_big(l.size(), l.align()) {
            return os::map(map_len(l.size()));
        }
        // SAFETY: the caller's layout, passed through.
        unsafe { System.alloc(l) }
    }

    #[inline]
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        if is_big(l.size(), l.align()) {
            // SAFETY: `p` is the mapping `alloc` made for this layout.
            return unsafe { os::unmap(p, map_len(l.size())) };
        }
        // SAFETY: `p` came from `System` with this layout.
        unsafe { System.dealloc(p, l) }
    }

    #[inline]
    unsafe fn alloc_zeroed(&self, l: Layout) -> *mut u8 {
        if is_big(l.size(), l.align()) {
            // SAFETY: the caller's layout; a fresh mapping is already zero-filled.
            return unsafe { self.alloc(l) };
        }
        // SAFETY: the caller's layout, passed through.
        unsafe { System.alloc_zeroed(l) }
    }

    #[inline]
    unsafe fn realloc(&self, p: *mut u8, l: Layout, new_size: usize) -> *mut u8 {
        let (old_big, new_big) = (is_big(l.size(), l.align()), is_big(new_size, l.align()));
        // SAFETY (all arms): `p` is a live block of layout `l` made as `old_big` says; the
        // new block has `new_size` bytes with `l`'s alignment (the caller's contract), the
        // first `min(old, new)` bytes are kept, and the old block is released only once
        // the new one exists.
        unsafe {
            match (old_big, new_big) {
                (false, false) => System.realloc(p, l, new_size),
                (true, true) => os::remap(p, map_len(l.size()), map_len(new_size)),
                (false, true) => {
                    let q = os::map(map_len(new_size));
                    if !q.is_null() {
                        std::ptr::copy_nonoverlapping(p, q, l.size());
                        System.dealloc(p, l);
                    }
                    q
                }
                (true, false) => {
                    let q = System.alloc(Layout::from_size_align_unchecked(new_size, l.align()));
                    if !q.is_null() {
                        std::ptr::copy_nonoverlapping(p, q, new_size);
                        os::unmap(p, map_len(l.size()));
                    }
                    q
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Big blocks are page-aligned and usable to their last byte, zeroed when asked,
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
                    assert_eq!(p as usize % PAGE, 0, "{size}");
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
            // Big to big, shrinking (mremap both ways), and a big block that needs more
            // alignment than a page (left to `System`).
            let l = Layout::from_size_align(5 * HUGE_MIN, 8).unwrap();
            let p = a.alloc(l);
            *p.add(2 * HUGE_MIN - 1) = 9;
            let q = a.realloc(p, l, 2 * HUGE_MIN);
            assert_eq!(*q.add(2 * HUGE_MIN - 1), 9);
            a.dealloc(q, Layout::from_size_align(2 * HUGE_MIN, 8).unwrap());
            let l = Layout::from_size_align(2 * HUGE_MIN, 2 << 20).unwrap();
            let p = a.alloc(l);
            assert_eq!(p as usize % (2 << 20), 0);
            *p.add(2 * HUGE_MIN - 1) = 1;
            a.dealloc(p, l);
        }
    }
}
