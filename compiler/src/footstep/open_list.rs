//! The search's OPEN list: a 4-ary min-heap of `(key, h, id)` entries.
//!
//! OPEN outgrows the caches on long searches (strips: ~10 M entries pushed in 200 k
//! expansions), and a binary heap's pop walks one random cache line per level. Four children
//! lie side by side (48 bytes), so a pop reads half as many lines; a push climbs half as many
//! levels. Entries compare as tuples, so the pop order is the multiset's sorted order whatever
//! the heap's layout: the search stays deterministic and plans exactly as with any other
//! correct priority queue.

/// `(key, h, id)`: the ARA* key, then `h` and the node id as tie-breakers.
pub type Entry = (u32, u32, u32);

const ARITY: usize = 4;

#[derive(Default)]
pub struct OpenList {
    heap: Vec<Entry>,
}

impl OpenList {
    pub fn len(&self) -> usize {
        self.heap.len()
    }

    pub fn is_empty(&self) -> bool {
        self.heap.is_empty()
    }

    /// The smallest entry.
    pub fn peek(&self) -> Option<&Entry> {
        self.heap.first()
    }

    /// Adds an entry, growing by a quarter rather than doubling: OPEN is the largest buffer of a
    /// long search, and a doubling leaves up to half of it unused (and both buffers alive while
    /// it moves).
    pub fn push(&mut self, entry: Entry) {
        if self.heap.len() == self.heap.capacity() {
            self.heap.reserve_exact(self.heap.len() / 4 + 1024);
        }
        let mut i = self.heap.len();
        self.heap.push(entry);
        while i > 0 {
            let parent = (i - 1) / ARITY;
            if self.heap[parent] <= entry {
                break;
            }
            self.heap[i] = self.heap[parent];
            i = parent;
        }
        self.heap[i] = entry;
    }

    /// Removes and returns the smallest entry.
    pub fn pop(&mut self) -> Option<Entry> {
        let last = self.heap.pop()?;
        let Some(&top) = self.heap.first() else {
            return Some(last);
        };
        let n = self.heap.len();
        let mut i = 0;
        loop {
            let first = ARITY * i + 1;
            if first >= n {
                break;
            }
            let mut child = first;
            for c in first + 1..(first + ARITY).min(n) {
                if self.heap[c] < self.heap[child] {
                    child = c;
                }
            }
            if last <= self.heap[child] {
                break;
            }
            self.heap[i] = self.heap[child];
            i = child;
        }
        self.heap[i] = last;
        Some(top)
    }

    /// Bytes held (the buffer's capacity).
    pub fn bytes(&self) -> usize {
        self.heap.capacity() * std::mem::size_of::<Entry>()
    }

    /// Every entry, in no particular order.
    pub fn iter(&self) -> impl Iterator<Item = &Entry> {
        self.heap.iter()
    }

    /// Removes every entry, in no particular order.
    pub fn drain(&mut self) -> impl Iterator<Item = Entry> + '_ {
        self.heap.drain(..)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::cmp::Reverse;
    use std::collections::BinaryHeap;

    /// Random pushes and pops, with many equal keys, against the standard library's heap.
    #[test]
    fn pops_in_the_order_of_a_binary_heap() {
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut next = |m: u64| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state % m) as u32
        };
        let (mut open, mut reference) = (OpenList::default(), BinaryHeap::new());
        for round in 0..20_000 {
            if next(3) > 0 || open.is_empty() {
                let e = (next(50), next(4), next(1000));
                open.push(e);
                reference.push(Reverse(e));
            } else {
                assert_eq!(open.pop(), reference.pop().map(|Reverse(e)| e), "round {round}");
            }
            assert_eq!(open.peek(), reference.peek().map(|Reverse(e)| e));
            assert_eq!(open.len(), reference.len());
        }
        while let Some(Reverse(e)) = reference.pop() {
            assert_eq!(open.pop(), Some(e));
        }
        assert_eq!(open.pop(), None);
    }

    #[test]
    fn drain_empties_it_and_yields_every_entry() {
        let mut open = OpenList::default();
        for e in [(3, 1, 7), (1, 0, 2), (3, 1, 7), (2, 5, 1)] {
            open.push(e);
        }
        let mut all: Vec<Entry> = open.drain().collect();
        all.sort();
        assert_eq!(all, vec![(1, 0, 2), (2, 5, 1), (3, 1, 7), (3, 1, 7)]);
        assert!(open.is_empty() && open.peek().is_none());
    }
}
