//! The test binary's allocator: the system's, counting what three kinds of test measure.
//!
//! - The largest single allocation made on a thread ([`largest_allocation`]): a corrupt length
//!   read from a file must size none (`hostile`).
//! - The bytes a thread holds, allocated less freed ([`held_bytes`]): a live session for months
//!   must hold a flat amount (`soak`).
//! - The heap in use over every thread, and its peak ([`peak_heap`]): a read's budget must not
//!   grow with the cores (`hostile_scale`). This one counts every test running in the process, so
//!   a test that reads it runs [`alone`](super::alone) in a process of its own.
//!
//! One binary has one global allocator, so the three live here together; the bookkeeping is a few
//! atomics and const-initialised thread-local cells, which neither allocate nor unwind.

// An allocator is unsafe code by its trait's contract.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static IN_USE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    static LARGEST: Cell<usize> = const { Cell::new(0) };
    static HELD: Cell<i64> = const { Cell::new(0) };
}

fn grew(by: usize) {
    let now = IN_USE.fetch_add(by, Ordering::Relaxed) + by;
    PEAK.fetch_max(now, Ordering::Relaxed);
}

// SAFETY: every call is passed straight to the system allocator; the bookkeeping is two atomics
// and two const-initialised thread-local `Cell`s, which neither allocate nor unwind.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: the caller's contract is passed on unchanged.
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            grew(layout.size());
            let _ = LARGEST.try_with(|l| l.set(l.get().max(layout.size())));
            let _ = HELD.try_with(|h| h.set(h.get() + layout.size() as i64));
        }
        p
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: as above.
        unsafe { System.dealloc(ptr, layout) };
        IN_USE.fetch_sub(layout.size(), Ordering::Relaxed);
        let _ = HELD.try_with(|h| h.set(h.get() - layout.size() as i64));
    }
    // A large block grows in place (glibc moves its pages with mremap, it does not copy them),
    // so a realloc counts as its growth only in the heap in use.
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: as above.
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if !p.is_null() {
            if new_size >= layout.size() {
                grew(new_size - layout.size());
            } else {
                IN_USE.fetch_sub(layout.size() - new_size, Ordering::Relaxed);
            }
            let _ = LARGEST.try_with(|l| l.set(l.get().max(new_size)));
            let _ = HELD.try_with(|h| h.set(h.get() + new_size as i64 - layout.size() as i64));
        }
        p
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// Runs `f` and returns its result with the largest single allocation it made on this thread.
pub fn largest_allocation<T>(f: impl FnOnce() -> T) -> (T, usize) {
    LARGEST.with(|l| l.set(0));
    let out = f();
    (out, LARGEST.with(Cell::get))
}

/// The bytes this thread has allocated and not freed since it began.
pub fn held_bytes() -> i64 {
    HELD.with(Cell::get)
}

/// Runs `f` and gives its result with the peak heap, over every thread of the process, that it
/// added over what was in use before. Meaningful only in a test that runs
/// [`alone`](super::alone).
pub fn peak_heap<T>(f: impl FnOnce() -> T) -> (T, usize) {
    let base = IN_USE.load(Ordering::Relaxed);
    PEAK.store(base, Ordering::Relaxed);
    let out = f();
    (out, PEAK.load(Ordering::Relaxed).saturating_sub(base))
}
