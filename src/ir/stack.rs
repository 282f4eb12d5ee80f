//! Stack room for the walks over expression trees, so the library runs on any thread.
//!
//! Owns [`deep`] and [`with_room`]. A tree can be thousands of levels deep (a long
//! generated sum is a left-deep chain; `?:` and `^` chains nest to the right), and every
//! function that recurses once per level of one calls [`deep`]: syntax conversion, macro
//! arithmetic, lowering, derivatives, folding, instruction emission, printing, and the
//! tree's own clone, comparison and drop. When less than [`RED_ZONE`] bytes of the stack are
//! left, the walk goes on in a fresh [`SEGMENT`] on the heap (the `stacker` crate), so a
//! 2 MB test thread and the 8 MB main thread handle any depth; nothing changes while there
//! is room. [`with_room`] gives the parser the room its own recursion needs.
//!
//! A step with room costs one comparison: the lowest address that still has [`RED_ZONE`]
//! below it is measured once per thread and per segment and kept in a thread-local (stacks
//! grow downwards on every target tensile is built for).

use std::cell::Cell;

/// Room every recursion step may use before the next [`deep`] (its frames and what it calls).
pub const RED_ZONE: usize = 256 * 1024;

/// Size of each stack segment allocated when a walk runs out of room (mapped lazily, so only
/// the pages used cost memory).
pub const SEGMENT: usize = 8 * 1024 * 1024;

thread_local! {
    /// Stack addresses above this one have at least [`RED_ZONE`] below them on the stack in
    /// use; `usize::MAX` until measured there.
    static FLOOR: Cell<usize> = const { Cell::new(usize::MAX) };
}

/// Runs `f`, one recursion step of a tree walk, on a stack with at least [`RED_ZONE`] bytes
/// free.
#[inline(always)]
pub fn deep<R>(f: impl FnOnce() -> R) -> R {
    if here() > FLOOR.get() {
        f()
    } else {
        measured(f)
    }
}

/// Runs `f` on a stack with at least `bytes` free (on the current one when it has them).
pub fn with_room<R>(bytes: usize, f: impl FnOnce() -> R) -> R {
    match stacker::remaining_stack() {
        Some(left) if left >= bytes => f(),
        _ => on_segment(bytes.max(SEGMENT), f),
    }
}

/// An address in the current stack frame.
#[inline(always)]
fn here() -> usize {
    let marker = 0u8;
    std::hint::black_box(&marker) as *const u8 as usize
}

/// The slow path of [`deep`]: measures the room left, and moves to a new segment when short.
#[cold]
fn measured<R>(f: impl FnOnce() -> R) -> R {
    match stacker::remaining_stack() {
        Some(left) if left >= RED_ZONE => {
            FLOOR.set(here().saturating_sub(left).saturating_add(RED_ZONE));
            f()
        }
        _ => on_segment(SEGMENT, f),
    }
}

/// Runs `f` on a new stack segment of `size` bytes, with the floor measured there afresh and
/// restored afterwards (also when `f` panics).
fn on_segment<R>(size: usize, f: impl FnOnce() -> R) -> R {
    struct Restore(usize);
    impl Drop for Restore {
        fn drop(&mut self) {
            FLOOR.set(self.0);
        }
    }
    stacker::grow(size, || {
        let _restore = Restore(FLOOR.replace(usize::MAX));
        f()
    })
}
