//! Arrays of plain-old-data in their own anonymous memory mappings, with the kernel asked to
//! back them with transparent huge pages (docs/ARCHITECTURE.md, "Memory").
//!
//! Linux hands out huge pages to anonymous memory only where asked (`madvise(MADV_HUGEPAGE)`;
//! `transparent_hugepage=madvise` is the common default), and the heap does not ask. Two kinds
//! of array gain from them:
//! - the BVH's nodes and leaves: traversal touches them all over tens of megabytes, and with
//!   4 KiB pages nearly every such load also misses the TLB and walks the page table, which a
//!   2 MiB page avoids (Embree's BVH here is in `malloc`ed memory on 4 KiB pages, and given huge
//!   pages traced no faster: docs/ARCHITECTURE.md, "Memory");
//! - a mesh's positions, normals, texture coordinates and indices: hundreds of megabytes written
//!   once as a file loads, where faulting them in 4 KiB at a time is a tenth of the load.
//!
//! Where mapping fails (or on other systems) the array lives on the ordinary heap, and arrays
//! handed over as `Vec`s stay where they are.

use bytemuck::Pod;
use memmap2::MmapMut;
use std::marker::PhantomData;
use yoke::Yoke;

/// Arrays smaller than this stay on the heap: a mapping costs a system call and whole pages.
const MIN_MAPPED_BYTES: usize = 1 << 20;

/// A growable array whose large instances live in a huge-page mapping (see the module notes).
pub struct PageBuffer<T: Pod> {
    storage: Storage<T>,
    /// Elements in use (of a mapping's capacity; a heap vector keeps its own length).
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
        Self::zeroed_with_room(len, 0)
    }

    /// `len` zeroed elements, with room for `spare` more before a push has to move them.
    pub fn zeroed_with_room(len: usize, spare: usize) -> Self {
        let capacity = len.checked_add(spare).expect("array length overflows");
        let bytes = capacity.checked_mul(size_of::<T>()).expect("array length overflows");
        let heap = || {
            let mut v = Vec::with_capacity(capacity);
            v.resize(len, T::zeroed());
            Storage::Heap(v)
        };
        let storage = if bytes >= MIN_MAPPED_BYTES {
            Self::map(bytes).map_or_else(heap, Storage::Mapped)
        } else {
            heap()
        };
        PageBuffer {
            storage,
            len,
            _marker: PhantomData,
        }
    }

    /// As [`PageBuffer::zeroed_with_room`], only in a mapping: `None` where mapping fails. The
    /// room is address space until used (a generous estimate of a size costs no memory).
    pub fn mapped_with_room(len: usize, spare: usize) -> Option<Self> {
        let bytes = len.checked_add(spare)?.checked_mul(size_of::<T>())?;
        Some(PageBuffer {
            storage: Storage::Mapped(Self::map(bytes.max(1))?),
            len,
            _marker: PhantomData,
        })
    }

    fn map(bytes: usize) -> Option<MmapMut> {
        // A mapping is page aligned, which satisfies the alignment of any element type here
        // (`cast_slice` checks it), and its pages read as zeros until written.
        let map = MmapMut::map_anon(bytes).ok()?;
        #[cfg(target_os = "linux")]
        {
            // Only a hint: without huge pages the mapping works the same, just slower.
            let _ = map.advise(memmap2::Advice::HugePage);
        }
        Some(map)
    }

    /// Elements that fit before a push has to move them.
    pub fn capacity(&self) -> usize {
        match &self.storage {
            Storage::Mapped(map) => map.len() / size_of::<T>(),
            Storage::Heap(v) => v.capacity(),
        }
    }

    /// Bytes held: the heap allocation, or the mapping's pages up to its length (the room past
    /// them is only address space until used).
    pub fn memory_bytes(&self) -> usize {
        match &self.storage {
            Storage::Mapped(map) => (self.len * size_of::<T>()).next_multiple_of(4096).min(map.len()),
            Storage::Heap(v) => v.capacity() * size_of::<T>(),
        }
    }

    /// Elements in use. (Inherent, not the slice's: making the slice checks the mapping's
    /// bounds and alignment.)
    #[inline(always)]
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether there are no elements (see [`PageBuffer::len`]).
    #[inline(always)]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Shortens the array to `len` elements (no effect if it is shorter).
    pub fn truncate(&mut self, len: usize) {
        if let Storage::Heap(v) = &mut self.storage {
            v.truncate(len);
        }
        self.len = self.len.min(len);
    }

    /// Appends `value`, moving the elements to a larger array when there is no room.
    pub fn push(&mut self, value: T) {
        if self.len == self.capacity() {
            self.reserve_exact(self.len.max(4));
        }
        match &mut self.storage {
            Storage::Heap(v) => v.push(value),
            Storage::Mapped(map) => {
                bytemuck::cast_slice_mut(&mut map[..(self.len + 1) * size_of::<T>()])[self.len] = value;
            }
        }
        self.len += 1;
    }

    /// Lengthens the array to `len` elements (no effect if it is longer), moving them when there
    /// is no room, for the caller to write. The new elements are zeros, or in a mapping the values
    /// they held if it was longer before a truncation; room never used is not touched.
    pub fn grow(&mut self, len: usize) {
        if len <= self.len {
            return;
        }
        self.reserve_exact(len - self.len);
        if let Storage::Heap(v) = &mut self.storage {
            v.resize(len, T::zeroed());
        }
        self.len = len;
    }

    /// Makes room for at least `additional` more elements (exactly that many when the
    /// elements have to move).
    pub fn reserve_exact(&mut self, additional: usize) {
        if self.capacity() - self.len >= additional {
            return;
        }
        match &mut self.storage {
            Storage::Heap(v) => v.reserve_exact(additional),
            Storage::Mapped(_) => *self = self.copy_with_room(additional),
        }
    }

    /// The elements in a new array, with room for `spare` more.
    fn copy_with_room(&self, spare: usize) -> Self {
        let mut copy = Self::zeroed_with_room(self.len, spare);
        copy.copy_from_slice(self);
        copy
    }

    /// Gives back the memory past the length, when that is more than a page of it.
    pub fn shrink_to_fit(&mut self) {
        match &mut self.storage {
            Storage::Heap(v) => v.shrink_to_fit(),
            Storage::Mapped(map) if map.len() - self.len * size_of::<T>() > 4096 => *self = self.copy_with_room(0),
            Storage::Mapped(_) => {}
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
            Storage::Mapped(map) => bytemuck::cast_slice(&map[..self.len * size_of::<T>()]),
            Storage::Heap(v) => v,
        }
    }
}

impl<T: Pod> std::ops::DerefMut for PageBuffer<T> {
    #[inline(always)]
    fn deref_mut(&mut self) -> &mut [T] {
        match &mut self.storage {
            Storage::Mapped(map) => bytemuck::cast_slice_mut(&mut map[..self.len * size_of::<T>()]),
            Storage::Heap(v) => v,
        }
    }
}

/// A [`PageBuffer`] that no longer changes, with its elements' slice made once. Queries
/// borrow a tree's arrays on every ray, and [`PageBuffer`]'s deref checks the mapping's bounds
/// and alignment and divides by the element size each time: about twenty instructions per
/// array per ray, counted by Callgrind (docs/ARCHITECTURE.md, "Traversal"). The slice borrows
/// from the boxed buffer it is kept beside, which `yoke` makes safe.
pub struct FrozenBuffer<T: Pod> {
    elements: Yoke<&'static [T], Box<PageBuffer<T>>>,
}

impl<T: Pod> FrozenBuffer<T> {
    /// Bytes held (see [`PageBuffer::memory_bytes`]).
    pub fn memory_bytes(&self) -> usize {
        self.elements.backing_cart().memory_bytes()
    }
}

impl<T: Pod> From<PageBuffer<T>> for FrozenBuffer<T> {
    fn from(buffer: PageBuffer<T>) -> Self {
        FrozenBuffer {
            elements: Yoke::attach_to_cart(Box::new(buffer), |b| &b[..]),
        }
    }
}

impl<T: Pod> std::ops::Deref for FrozenBuffer<T> {
    type Target = [T];
    #[inline(always)]
    fn deref(&self) -> &[T] {
        self.elements.get()
    }
}

/// A vector's elements, left where they are.
impl<T: Pod> From<Vec<T>> for PageBuffer<T> {
    fn from(v: Vec<T>) -> Self {
        PageBuffer {
            len: v.len(),
            storage: Storage::Heap(v),
            _marker: PhantomData,
        }
    }
}

impl<T: Pod> Default for PageBuffer<T> {
    fn default() -> Self {
        Vec::new().into()
    }
}

impl<T: Pod> Clone for PageBuffer<T> {
    fn clone(&self) -> Self {
        self.copy_with_room(self.capacity() - self.len)
    }
}

/// Equal when the elements are (as vectors compare).
impl<T: Pod + PartialEq> PartialEq for PageBuffer<T> {
    fn eq(&self, other: &Self) -> bool {
        self[..] == other[..]
    }
}

impl<T: Pod + PartialEq> PartialEq<Vec<T>> for PageBuffer<T> {
    fn eq(&self, other: &Vec<T>) -> bool {
        self[..] == other[..]
    }
}

impl<T: Pod + std::fmt::Debug> std::fmt::Debug for PageBuffer<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.iter()).finish()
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

    /// Room mapped with a reservation counts as memory only once in use, grown arrays read zeros
    /// where nothing was written, and growing past the room moves the elements.
    #[test]
    fn grown_arrays_are_zeroed_and_room_costs_only_address_space() {
        let mut a = PageBuffer::<u64>::mapped_with_room(10, 1 << 20).unwrap();
        assert_eq!(a.memory_bytes(), 4096);
        a.iter_mut().for_each(|x| *x = 7);
        a.grow(1 << 19);
        assert_eq!(&a[8..12], &[7, 7, 0, 0]);
        assert!(a[10..].iter().all(|&x| x == 0));
        assert_eq!(a.memory_bytes(), 8 << 19);
        a[100] = 5;
        a.grow(3 << 20);
        assert_eq!((a.len(), a[100], a[99]), (3 << 20, 5, 0));
        assert!(a[1 << 19..].iter().all(|&x| x == 0));
        let mut heap = PageBuffer::<u64>::zeroed(3);
        heap.grow(5);
        assert_eq!(&heap[..], &[0; 5]);
    }

    #[test]
    fn empty_arrays_work() {
        let empty = PageBuffer::<u32>::zeroed(0);
        assert!(empty.is_empty());
        assert_eq!(&empty[..], &[] as &[u32]);
    }

    /// Pushes, truncations, shrinking and clones keep the elements, mapped or not, with room
    /// or without.
    #[test]
    fn a_mapped_array_grows_shrinks_and_copies_as_a_vector_does() {
        let n = 1 << 18;
        for room in [0, 1, 1000] {
            let mut a = PageBuffer::<u32>::zeroed_with_room(n, room);
            assert!(a.is_mapped());
            let mut want = vec![0u32; n];
            for (i, (x, w)) in a.iter_mut().zip(&mut want).enumerate() {
                (*x, *w) = (i as u32, i as u32);
            }
            for i in 0..2000 {
                a.push(7 * i);
                want.push(7 * i);
                assert_eq!(a.len(), want.len());
            }
            assert_eq!(&a[..], &want[..]);
            assert!(a.capacity() >= a.len());
            let copy = a.clone();
            assert_eq!(&copy[..], &want[..]);
            a.truncate(n / 2);
            a.truncate(n);
            want.truncate(n / 2);
            assert_eq!(&a[..], &want[..]);
            a.shrink_to_fit();
            assert_eq!(&a[..], &want[..]);
            assert!(a.memory_bytes() < 4 * n / 2 + 8192);
        }
    }

    /// Freezing keeps the elements where they are, mapped or on the heap.
    #[test]
    fn a_frozen_array_is_the_array() {
        for n in [0, 3, 1 << 18] {
            let mut a = PageBuffer::<u32>::zeroed(n);
            for (i, x) in a.iter_mut().enumerate() {
                *x = 3 * i as u32;
            }
            let (ptr, bytes) = (a.as_ptr(), a.memory_bytes());
            let frozen = FrozenBuffer::from(a);
            assert_eq!(frozen.len(), n);
            assert!(frozen.iter().enumerate().all(|(i, x)| *x == 3 * i as u32));
            assert_eq!(frozen.as_ptr(), ptr);
            assert_eq!(frozen.memory_bytes(), bytes);
        }
    }

    #[test]
    fn a_vector_is_taken_as_it_is() {
        let v = vec![1.0f32, 2.0, 3.0];
        let ptr = v.as_ptr();
        let mut a = PageBuffer::from(v);
        assert_eq!(a.as_ptr(), ptr);
        a.push(4.0);
        assert_eq!(&a[..], &[1.0, 2.0, 3.0, 4.0]);
        assert_eq!(format!("{a:?}"), "[1.0, 2.0, 3.0, 4.0]");
        assert!(PageBuffer::<f32>::default().is_empty());
    }
}
