//! The traversal stack: uninitialized storage and unchecked pushes, made
//! sound by a bound that the tree's depth gives ([`StackBound`]) and that
//! every stack is checked against once, when it is made ([`Stack::new`]).

use std::mem::MaybeUninit;

/// A node still to visit, and its entry distance (closest-hit queries skip
/// it once a hit is nearer).
#[derive(Clone, Copy)]
pub(super) struct Entry {
    pub(super) node: u32,
    pub(super) t: f32,
}

/// The most entries one traversal of a tree can hold. Only the tree's depth
/// makes one ([`StackBound::of_tree`], called by the build), so the bound a
/// stack is checked against is the one its tree needs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct StackBound(usize);

impl StackBound {
    /// The bound of a tree of `width`-wide nodes whose deepest inner node is
    /// at depth `max_depth` (the root at 0). At an inner node a traversal
    /// pushes the hit children but the one it descends into, at most
    /// `width - 1`, and pops them before it leaves that node's subtree (the
    /// stack is LIFO); so the stack holds at most `width - 1` entries for
    /// each inner node on the current path, of which there are at most
    /// `max_depth + 1`; one entry more is spare.
    pub(super) fn of_tree(width: usize, max_depth: usize) -> Self {
        Self((width - 1) * (max_depth + 1) + 1)
    }

    pub(super) fn entries(self) -> usize {
        self.0
    }

    /// At least `entries` (a larger bound is always safe): for the tests, to
    /// force a tree onto the heap stack.
    #[cfg(test)]
    pub(super) fn widened(self, entries: usize) -> Self {
        Self(self.0.max(entries))
    }
}

/// Traversal stack entries kept on the call stack (2 KB, never initialized): a
/// BVH8 of up to 36 levels of inner nodes, a BVH4 of up to 85. A deeper tree
/// takes its stack from the heap, once per query.
pub(super) const INLINE_STACK: usize = 256;

/// A traversal stack over caller-provided uninitialized storage, so a ray does
/// not pay for zeroing it. It holds at least its tree's [`StackBound`]
/// entries, so [`Stack::push`] need not check.
pub(super) struct Stack<'a> {
    data: &'a mut [MaybeUninit<Entry>],
    len: usize,
}

impl<'a> Stack<'a> {
    /// An empty stack over `data`, which must hold `bound` entries. The one
    /// check per query, before the first push; the callers size `data` from
    /// the same bound, so the optimiser removes it.
    #[inline(always)]
    pub(super) fn new(data: &'a mut [MaybeUninit<Entry>], bound: StackBound) -> Self {
        assert!(
            data.len() >= bound.0,
            "a traversal stack of {} entries for a tree that needs {}",
            data.len(),
            bound.0
        );
        Self { data, len: 0 }
    }

    #[inline(always)]
    pub(super) fn push(&mut self, e: Entry) {
        debug_assert!(self.len < self.data.len());
        // SAFETY: `data` holds the tree's `StackBound` entries (checked in
        // `Stack::new`), as many as a traversal of it can hold at once
        // (`StackBound::of_tree`), so `len` is in bounds.
        unsafe { *self.data.get_unchecked_mut(self.len) = MaybeUninit::new(e) };
        self.len += 1;
    }

    #[inline(always)]
    pub(super) fn pop(&mut self) -> Option<Entry> {
        if self.len == 0 {
            return None;
        }
        self.len -= 1;
        // SAFETY: every slot below the old `len` was written by `push`.
        Some(unsafe { self.data.get_unchecked(self.len).assume_init() })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The inline buffer holds the depths its comment promises.
    #[test]
    fn the_inline_stack_holds_the_depths_it_claims() {
        assert!(StackBound::of_tree(8, 35).entries() <= INLINE_STACK);
        assert!(StackBound::of_tree(8, 36).entries() > INLINE_STACK);
        assert!(StackBound::of_tree(4, 84).entries() <= INLINE_STACK);
        assert!(StackBound::of_tree(4, 85).entries() > INLINE_STACK);
    }

    /// A buffer shorter than the tree's bound is refused before any push.
    #[test]
    #[should_panic(expected = "a traversal stack of 7 entries for a tree that needs 8")]
    fn a_stack_smaller_than_its_bound_is_refused() {
        let mut buf = [MaybeUninit::uninit(); 7];
        Stack::new(&mut buf, StackBound::of_tree(8, 0));
    }
}
