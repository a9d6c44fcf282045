//! Read-only arrays backed by 2 MiB pages, for the BVH's nodes, leaf blocks and primitives.
//!
//! Why: an incoherent ray touches ~13 unrelated cache lines spread over ~15 MB (wide nodes,
//! `Tri4` blocks, the winner's `Primitive`). With 4 KiB pages that is ~3700 pages, more than
//! the second-level TLB holds, so most of those accesses also miss the TLB, and in a virtual
//! machine each TLB miss is a two-dimensional page walk (guest and host tables). With 2 MiB
//! pages the same data is 8 pages. Embree allocates its BVH the same way (`os_malloc` with
//! `MADV_HUGEPAGE` / `MAP_HUGETLB`, Wald et al. 2014). The measured gain is in docs/bvh.md.
//!
//! Arrays of at least [`HUGE_MIN_BYTES`] are allocated 2 MiB-aligned with their size rounded
//! up to whole 2 MiB pages and advised with `madvise(MADV_HUGEPAGE)` before they are
//! written, so that the kernel (transparent huge pages in `madvise` or `always` mode) backs
//! them with huge pages on first touch. It is only advice: when the kernel refuses, the
//! array works as before, on small pages. Smaller arrays, and other systems, use an
//! ordinary allocation.
use std::alloc::{Layout, alloc, dealloc, handle_alloc_error};
use std::fmt;
use std::ops::Deref;
use std::ptr::NonNull;

/// Huge page size on x86_64 (and the usual transparent huge page size on aarch64).
pub const HUGE_PAGE: usize = 2 << 20;

/// Arrays smaller than this are not worth rounding up to a whole huge page.
pub const HUGE_MIN_BYTES: usize = 1 << 20;

/// A fixed-length array of `T`, possibly on huge pages. Dereferences to `[T]`.
pub struct PageBuf<T: Copy> {
    ptr: NonNull<T>,
    len: usize,
    /// The allocation's layout; size 0 when nothing was allocated.
    layout: Layout,
}

// SAFETY: `PageBuf` owns its elements like a `Box<[T]>` and never hands out aliasing `&mut`.
unsafe impl<T: Copy + Send> Send for PageBuf<T> {}
// SAFETY: as above; shared access is read-only.
unsafe impl<T: Copy + Sync> Sync for PageBuf<T> {}

impl<T: Copy> PageBuf<T> {
    /// A copy of `items`; on huge pages when `huge` and the array is large enough.
    pub fn new(items: &[T], huge: bool) -> PageBuf<T> {
        let bytes = std::mem::size_of_val(items);
        if bytes == 0 {
            return PageBuf { ptr: NonNull::dangling(), len: items.len(), layout: Layout::new::<()>() };
        }
        let big = huge && bytes >= HUGE_MIN_BYTES && cfg!(target_os = "linux");
        let (size, align) = if big { (bytes.div_ceil(HUGE_PAGE) * HUGE_PAGE, HUGE_PAGE) } else { (bytes, align_of::<T>()) };
        let layout = match Layout::from_size_align(size, align) {
            Ok(l) => l,
            // Only for sizes near isize::MAX, which a Vec of the same items could not hold.
            Err(e) => panic!("PageBuf of {bytes} bytes: {e}"),
        };
        // SAFETY: `layout` has a non-zero size.
        let raw = unsafe { alloc(layout) };
        let Some(ptr) = NonNull::new(raw.cast::<T>()) else { handle_alloc_error(layout) };
        if big {
            advise_huge(raw, size);
        }
        // SAFETY: the allocation holds `size ≥ bytes` bytes aligned for `T`, and does not
        // overlap `items`.
        unsafe { std::ptr::copy_nonoverlapping(items.as_ptr(), ptr.as_ptr(), items.len()) };
        PageBuf { ptr, len: items.len(), layout }
    }

    /// Whether the array was allocated for huge pages (the kernel may still have used small
    /// ones).
    pub fn huge(&self) -> bool {
        self.layout.align() == HUGE_PAGE
    }

    /// Bytes allocated.
    pub fn capacity_bytes(&self) -> usize {
        self.layout.size()
    }
}

#[cfg(target_os = "linux")]
fn advise_huge(p: *mut u8, size: usize) {
    // SAFETY: `[p, p + size)` is a fresh allocation owned by the caller; MADV_HUGEPAGE only
    // changes how the kernel backs it, never its contents. The result is advice, ignored on
    // failure (e.g. a kernel without transparent huge pages).
    unsafe {
        libc::madvise(p.cast(), size, libc::MADV_HUGEPAGE);
    }
}

#[cfg(not(target_os = "linux"))]
fn advise_huge(_: *mut u8, _: usize) {}

impl<T: Copy> Drop for PageBuf<T> {
    fn drop(&mut self) {
        if self.layout.size() > 0 {
            // SAFETY: allocated in `new` with exactly this layout.
            unsafe { dealloc(self.ptr.as_ptr().cast(), self.layout) };
        }
    }
}

impl<T: Copy> Deref for PageBuf<T> {
    type Target = [T];
    fn deref(&self) -> &[T] {
        // SAFETY: `ptr` holds `len` initialised elements (or is dangling with `len` zero-sized
        // or zero elements), alive as long as `self`.
        unsafe { std::slice::from_raw_parts(self.ptr.as_ptr(), self.len) }
    }
}

impl<T: Copy> Clone for PageBuf<T> {
    fn clone(&self) -> PageBuf<T> {
        PageBuf::new(self, self.huge())
    }
}

impl<T: Copy> Default for PageBuf<T> {
    fn default() -> PageBuf<T> {
        PageBuf::new(&[], false)
    }
}

impl<T: Copy + fmt::Debug> fmt::Debug for PageBuf<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_list().entries(self.iter()).finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn copies_small_large_and_empty_arrays() {
        let big: Vec<u64> = (0..(3 << 20) / 8 + 5).map(|i| i * 7 + 1).collect();
        for huge in [false, true] {
            let b = PageBuf::new(&big, huge);
            assert_eq!(&b[..], &big[..]);
            assert_eq!(b.huge(), huge && cfg!(target_os = "linux"));
            assert!(b.capacity_bytes() >= big.len() * 8);
            if b.huge() {
                assert_eq!(b.as_ptr() as usize % HUGE_PAGE, 0);
                assert_eq!(b.capacity_bytes() % HUGE_PAGE, 0);
            }
            let c = b.clone();
            assert_eq!((&c[..], c.huge()), (&big[..], b.huge()));
        }
        let small = PageBuf::new(&[1u8, 2, 3], true);
        assert_eq!((&small[..], small.huge()), (&[1u8, 2, 3][..], false));
        let empty: PageBuf<[f32; 4]> = PageBuf::default();
        assert!(empty.is_empty());
    }
}
