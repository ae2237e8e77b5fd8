//! A global allocator that counts heap allocations made by the current thread.
//!
//! The real-time paths of this project (the 800 Hz WBC tick, the dynamics algorithms, the HAL
//! codecs) must not touch the heap after start-up. Tests and benchmarks prove it by installing
//! [`CountingAllocator`] as the global allocator of their binary and wrapping the code under test
//! in [`count_allocations`]:
//!
//! ```
//! use alloc_counter::{CountingAllocator, count_allocations};
//!
//! #[global_allocator]
//! static ALLOCATOR: CountingAllocator = CountingAllocator;
//!
//! let (sum, allocations) = count_allocations(|| (1..=10u32).sum::<u32>());
//! assert_eq!(sum, 55);
//! assert_eq!(allocations, 0);
//! let (_v, allocations) = count_allocations(|| vec![1u8; 16]);
//! assert_eq!(allocations, 1);
//! ```
//!
//! Counting is per thread, so a test harness running other tests in parallel threads does not
//! pollute the count. Reallocations count as allocations; frees are not counted.
#![warn(missing_docs)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

/// The system allocator, counting each `alloc`, `alloc_zeroed` and `realloc` of the calling
/// thread. Install it with `#[global_allocator]` in the test or benchmark binary.
pub struct CountingAllocator;

fn bump() {
    // `try_with` because the allocator can be called while thread-locals are being torn down.
    let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
}

// SAFETY: every method forwards to `System` unchanged; the counter is a thread-local `Cell`
// with const initialisation, which itself never allocates.
// A global allocator is an `unsafe` trait by definition; every method forwards to `System`.
#[allow(unsafe_code)]
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        bump();
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        bump();
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        bump();
        unsafe { System.realloc(ptr, layout, new_size) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

/// Heap allocations made so far by the calling thread (only meaningful when
/// [`CountingAllocator`] is the global allocator).
pub fn allocations_so_far() -> u64 {
    ALLOCATIONS.with(Cell::get)
}

/// Runs `f` and returns its result with the number of heap allocations it made on this thread.
pub fn count_allocations<R>(f: impl FnOnce() -> R) -> (R, u64) {
    let before = allocations_so_far();
    let result = f();
    (result, allocations_so_far() - before)
}
