//! A fixed-length array of plain-old-data in its own anonymous memory mapping, with the kernel
//! asked to back it with transparent huge pages.
//!
//! Traversal of a large BVH touches nodes and leaves all over tens of megabytes: with 4 KiB
//! pages nearly every such load also misses the TLB and walks the page table, which a 2 MiB
//! page avoids. Linux hands out huge pages to anonymous memory only where asked
//! (`madvise(MADV_HUGEPAGE)`; `transparent_hugepage=madvise` is the common default), and
//! Embree asks for its BVH memory, so the native BVH has to as well for a fair comparison.
//! Where mapping fails (or on other systems) the array lives on the ordinary heap.

use bytemuck::Pod;
use memmap2::MmapMut;
use std::marker::PhantomData;

/// Arrays smaller than this stay on the heap: a mapping costs a system call and whole pages.
const MIN_MAPPED_BYTES: usize = 1 << 20;

pub(crate) struct PageBuffer<T: Pod> {
    storage: Storage<T>,
    len: usize,
    _marker: PhantomData<T>,
}

enum Storage<T> {
    Mapped(MmapMut),
    Heap(Vec<T>),
}

impl<T: Pod> PageBuffer<T> {
    /// `len` zeroed elements.
    pub fn zeroed(len: usize) -> Self {
        let bytes = len * std::mem::size_of::<T>();
        let storage = if bytes >= MIN_MAPPED_BYTES {
            match Self::map(bytes) {
                Some(map) => Storage::Mapped(map),
                None => Storage::Heap(vec![T::zeroed(); len]),
            }
        } else {
            Storage::Heap(vec![T::zeroed(); len])
        };
        PageBuffer {
            storage,
            len,
            _marker: PhantomData,
        }
    }

    fn map(bytes: usize) -> Option<MmapMut> {
        // A mapping is page aligned, which satisfies the alignment of any element type here
        // (`cast_slice` checks it).
        let map = MmapMut::map_anon(bytes).ok()?;
        #[cfg(target_os = "linux")]
        {
            // Only a hint: without huge pages the mapping works the same, just slower.
            let _ = map.advise(memmap2::Advice::HugePage);
        }
        Some(map)
    }

    /// Bytes held (the whole mapping or the heap allocation).
    pub fn memory_bytes(&self) -> usize {
        match &self.storage {
            Storage::Mapped(m) => m.len(),
            Storage::Heap(v) => v.capacity() * std::mem::size_of::<T>(),
        }
    }

    /// Whether the elements live in their own mapping (where huge pages are possible).
    #[cfg(test)]
    pub fn is_mapped(&self) -> bool {
        matches!(self.storage, Storage::Mapped(_))
    }
}

impl<T: Pod> std::ops::Deref for PageBuffer<T> {
    type Target = [T];
    #[inline(always)]
    fn deref(&self) -> &[T] {
        match &self.storage {
            Storage::Mapped(m) => bytemuck::cast_slice(&m[..self.len * std::mem::size_of::<T>()]),
            Storage::Heap(v) => v,
        }
    }
}

impl<T: Pod> std::ops::DerefMut for PageBuffer<T> {
    fn deref_mut(&mut self) -> &mut [T] {
        match &mut self.storage {
            Storage::Mapped(m) => bytemuck::cast_slice_mut(&mut m[..self.len * std::mem::size_of::<T>()]),
            Storage::Heap(v) => v,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_arrays_stay_on_the_heap_and_large_ones_are_mapped() {
        let small = PageBuffer::<[f32; 4]>::zeroed(16);
        assert!(!small.is_mapped());
        assert_eq!(small.len(), 16);
        let mut large = PageBuffer::<[f32; 4]>::zeroed(1 << 17);
        assert!(large.is_mapped());
        assert_eq!(large.len(), 1 << 17);
        assert!(large.iter().all(|x| *x == [0.0; 4]));
        large[12345] = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(large[12345], [1.0, 2.0, 3.0, 4.0]);
        assert!(large.memory_bytes() >= (1 << 17) * 16);
    }

    #[test]
    fn empty_arrays_work() {
        let empty = PageBuffer::<u32>::zeroed(0);
        assert!(empty.is_empty());
        assert_eq!(&empty[..], &[] as &[u32]);
    }
}
