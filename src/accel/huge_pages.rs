//! Arrays of the acceleration structure, on transparent huge pages
//! where the OS offers them.
//!
//! A ray through a large mesh reads nodes, triangle packs and hit records
//! spread over megabytes, in no order a prefetcher follows. With 4 KB pages
//! nearly every such read also misses the TLB and waits for a page walk;
//! one 2 MB page covers 512 of them. Linux hands out huge pages only to
//! memory that asks for them (`madvise(MADV_HUGEPAGE)`, the default
//! `transparent_hugepage=madvise` of most distributions) and only when it is
//! first touched, so arrays of at least [`MAPPED_FROM`] bytes are copied into
//! a fresh anonymous mapping that asks before anything is written: 1.2x the
//! samples/s on a 122,882-triangle scene (see the README). Embree does the
//! same for its BVHs. Smaller arrays, and other systems, keep a `Vec`.

use std::ops::{Deref, DerefMut};

/// The huge page size of x86-64 and of most aarch64 kernels.
const HUGE_PAGE: usize = 2 << 20;

/// Arrays from this size on get a mapping of their own (rounded up to whole
/// huge pages: less than 2 MB unused per array).
const MAPPED_FROM: usize = HUGE_PAGE / 4;

pub(crate) struct HugeArray<T> {
    ptr: *mut T,
    len: usize,
    #[allow(dead_code, reason = "owned for its memory, read through `ptr`")]
    storage: Storage<T>,
}

/// What `ptr` points into, kept alive (and freed) with the array.
#[allow(dead_code, reason = "owned for its memory, read through `ptr`")]
enum Storage<T> {
    Heap(Vec<T>),
    #[cfg(target_os = "linux")]
    Mapped(memmap2::MmapMut),
}

// SAFETY: a HugeArray is an owned [T]; the raw pointer only stands for the
// storage it owns.
unsafe impl<T: Send> Send for HugeArray<T> {}
unsafe impl<T: Sync> Sync for HugeArray<T> {}

impl<T: Copy> From<Vec<T>> for HugeArray<T> {
    fn from(items: Vec<T>) -> Self {
        #[cfg(target_os = "linux")]
        if size_of_val(items.as_slice()) >= MAPPED_FROM
            && let Some(mapped) = Self::mapped(&items)
        {
            return mapped;
        }
        let mut items = items;
        Self {
            ptr: items.as_mut_ptr(),
            len: items.len(),
            storage: Storage::Heap(items),
        }
    }
}

impl<T: Copy> HugeArray<T> {
    /// A copy of `items` in an anonymous mapping advised to use huge pages
    /// (None if the mapping fails: the caller keeps the heap copy).
    #[cfg(target_os = "linux")]
    fn mapped(items: &[T]) -> Option<Self> {
        // a page-aligned mapping is aligned for any T the BVH stores
        const { assert!(align_of::<T>() <= 4096) };
        let bytes = size_of_val(items);
        // Whole huge pages, so the kernel can back all of it with them
        // (Linux 6.7 and later align anonymous mappings of 2 MB and more to
        // 2 MB; older kernels may leave the first and last page small).
        let mut map = memmap2::MmapMut::map_anon(bytes.next_multiple_of(HUGE_PAGE)).ok()?;
        // Best effort: without THP the array simply stays on 4 KB pages.
        let _ = map.advise(memmap2::Advice::HugePage);
        let dst = map.as_mut_ptr().cast::<T>();
        // SAFETY: the mapping is at least `bytes` long, page aligned (so
        // aligned for T) and does not overlap `items`; T is Copy.
        unsafe { std::ptr::copy_nonoverlapping(items.as_ptr(), dst, items.len()) };
        Some(Self {
            ptr: dst,
            len: items.len(),
            storage: Storage::Mapped(map),
        })
    }

    /// True if the array lives in its own huge-page mapping.
    #[cfg(test)]
    fn is_mapped(&self) -> bool {
        match self.storage {
            Storage::Heap(_) => false,
            #[cfg(target_os = "linux")]
            Storage::Mapped(..) => true,
        }
    }
}

impl<T> Deref for HugeArray<T> {
    type Target = [T];

    #[inline(always)]
    fn deref(&self) -> &[T] {
        // SAFETY: `ptr` points to `len` initialized T owned by `storage`.
        unsafe { std::slice::from_raw_parts(self.ptr, self.len) }
    }
}

impl<T> DerefMut for HugeArray<T> {
    #[inline(always)]
    fn deref_mut(&mut self) -> &mut [T] {
        // SAFETY: as for `deref`, and `&mut self` makes the borrow unique.
        unsafe { std::slice::from_raw_parts_mut(self.ptr, self.len) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_and_large_arrays_keep_their_contents() {
        for n in [
            0usize,
            3,
            1000,
            MAPPED_FROM / 4 - 1,
            MAPPED_FROM / 4,
            HUGE_PAGE / 4 + 17,
        ] {
            let v: Vec<u32> = (0..n as u32)
                .map(|i| i.wrapping_mul(2_654_435_761))
                .collect();
            let a = HugeArray::from(v.clone());
            assert_eq!(&*a, v.as_slice());
            if cfg!(target_os = "linux") {
                assert_eq!(a.is_mapped(), n * 4 >= MAPPED_FROM, "{n} items");
            }
        }
    }
}
