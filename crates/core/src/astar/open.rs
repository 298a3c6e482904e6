//! Open lists of the grid search: a 4-ary heap (smaller f, then larger g),
//! for the improved search, whose f is not monotone; and for standard A*,
//! whose f never decreases along the expansions, a monotone ring of fine
//! buckets over the exact f64 keys (smaller f first; among equal f, the
//! last pushed).

/// An open-list entry: 16 bytes. `g` is only the tie-breaker (rounded to
/// f32); exact g-scores live in the state array.
#[derive(Debug, Clone, Copy)]
pub(super) struct Entry {
    pub(super) f: f64,
    pub(super) g: f32,
    pub(super) state: u32,
}

impl Entry {
    /// Priority order: smaller f first, ties broken towards larger g (deeper).
    /// f and g are always finite.
    #[inline]
    fn before(&self, other: &Entry) -> bool {
        self.f < other.f || (self.f == other.f && self.g > other.g)
    }
}

/// A 4-ary min-heap of entries: half the depth of a binary heap, and the four
/// children of a node are adjacent in memory (one or two cache lines).
#[derive(Debug, Default)]
pub(super) struct QuadHeap {
    v: Vec<Entry>,
}

impl QuadHeap {
    pub(super) fn clear(&mut self) {
        self.v.clear();
    }

    #[inline]
    pub(super) fn push(&mut self, e: Entry) {
        let mut i = self.v.len();
        self.v.push(e);
        while i > 0 {
            let p = (i - 1) / 4;
            if e.before(&self.v[p]) {
                self.v[i] = self.v[p];
                i = p;
            } else {
                break;
            }
        }
        self.v[i] = e;
    }

    #[inline]
    pub(super) fn pop(&mut self) -> Option<Entry> {
        let last = self.v.pop()?;
        let n = self.v.len();
        if n == 0 {
            return Some(last);
        }
        let top = self.v[0];
        let mut i = 0;
        loop {
            let c = 4 * i + 1;
            if c >= n {
                break;
            }
            let end = (c + 4).min(n);
            let mut m = c;
            for k in c + 1..end {
                if self.v[k].before(&self.v[m]) {
                    m = k;
                }
            }
            if self.v[m].before(&last) {
                self.v[i] = self.v[m];
                i = m;
            } else {
                break;
            }
        }
        self.v[i] = last;
        Some(top)
    }
}

/// Bucket width of [`RingQueue`]: 2^-16 cells of f.
const RING_SCALE: f64 = 65536.0;
/// Buckets in the ring: a span of 4 cells of f, more than the 2√2 by which
/// a successor's f can exceed its parent's under the octile heuristic.
const RING: usize = 1 << 18;
const NIL: u32 = u32::MAX;
const UNSET: u64 = u64::MAX;

/// A pooled list node of [`RingQueue`]. `key` is the bit pattern of a
/// non-negative f64, which orders like the number itself.
#[derive(Debug, Clone, Copy)]
struct Link {
    key: u64,
    state: u32,
    next: u32,
}

/// A monotone circular bucket queue (Dial 1969) over exact f64 priorities,
/// for consistent-heuristic A*, where no pushed f is below the last popped
/// one (by more than rounding, treated as equal) or more than 2√2 above it.
///
/// A ring of buckets 2^-16 cells wide holds the open f-range without
/// aliasing. Each bucket is a singly linked list of pooled nodes, sorted by
/// key, with the most recently pushed first among equal keys, so pops are
/// in exact priority order and plateaus of equal f are explored depth-first
/// (like a larger-g tie-break). Distinct f = a + b√2 values are rarely
/// closer than a bucket width on real maps, so the sorted insertion almost
/// always lands at the head: push and pop are O(1), plus a two-level bitmap
/// scan to the next non-empty bucket.
#[derive(Debug)]
pub(super) struct RingQueue {
    head: Vec<u32>,
    /// Bit per bucket: non-empty.
    words: Vec<u64>,
    /// Bit per word of `words`: non-zero.
    summary: Vec<u64>,
    pool: Vec<Link>,
    free: u32,
    /// Absolute bucket number (⌊f · RING_SCALE⌋) of the last popped entry,
    /// at or below every entry; `UNSET` before the first push.
    cur: u64,
    len: usize,
}

impl Default for RingQueue {
    fn default() -> Self {
        // The ring (1 MB) is allocated by the first push.
        RingQueue {
            head: Vec::new(),
            words: Vec::new(),
            summary: Vec::new(),
            pool: Vec::new(),
            free: NIL,
            cur: UNSET,
            len: 0,
        }
    }
}

impl RingQueue {
    pub(super) fn clear(&mut self) {
        for (sw, summary) in self.summary.iter_mut().enumerate() {
            while *summary != 0 {
                let w = sw * 64 + summary.trailing_zeros() as usize;
                let word = &mut self.words[w];
                while *word != 0 {
                    self.head[w * 64 + word.trailing_zeros() as usize] = NIL;
                    *word &= *word - 1;
                }
                *summary &= *summary - 1;
            }
        }
        self.pool.clear();
        self.free = NIL;
        self.cur = UNSET;
        self.len = 0;
    }

    fn alloc(&mut self, link: Link) -> u32 {
        if self.free != NIL {
            let i = self.free;
            self.free = self.pool[i as usize].next;
            self.pool[i as usize] = link;
            i
        } else {
            self.pool.push(link);
            (self.pool.len() - 1) as u32
        }
    }

    /// Pushes `state` with priority `f` (finite, ≥ 0).
    #[inline]
    pub(super) fn push(&mut self, f: f64, state: u32) {
        if self.head.is_empty() {
            self.head = vec![NIL; RING];
            self.words = vec![0; RING / 64];
            self.summary = vec![0; RING / 64 / 64];
        }
        let key = f.to_bits();
        let mut b = (f * RING_SCALE) as u64;
        if self.cur == UNSET {
            self.cur = b;
        } else {
            b = b.max(self.cur);
        }
        debug_assert!(b - self.cur < RING as u64, "f beyond the ring");
        let slot = b as usize % RING;
        let h = self.head[slot];
        let at = self.alloc(Link {
            key,
            state,
            next: h,
        });
        if h == NIL {
            self.head[slot] = at;
            self.words[slot / 64] |= 1 << (slot % 64);
            self.summary[slot / 4096] |= 1 << (slot / 64 % 64);
        } else if key <= self.pool[h as usize].key {
            self.head[slot] = at;
        } else {
            // Rare: a distinct key within 2^-16 of another. Insert before
            // the first node with a key ≥ `key`.
            let mut p = h as usize;
            loop {
                let n = self.pool[p].next;
                if n == NIL || self.pool[n as usize].key >= key {
                    break;
                }
                p = n as usize;
            }
            self.pool[at as usize].next = self.pool[p].next;
            self.pool[p].next = at;
        }
        self.len += 1;
    }

    /// Pops a state of least priority.
    #[inline]
    pub(super) fn pop(&mut self) -> Option<u32> {
        if self.len == 0 {
            return None;
        }
        let mut slot = self.cur as usize % RING;
        if self.head[slot] == NIL {
            let next = self.next_nonempty(slot);
            self.cur += ((next + RING - slot) % RING) as u64;
            slot = next;
        }
        let at = self.head[slot];
        let Link { state, next, .. } = self.pool[at as usize];
        self.head[slot] = next;
        if next == NIL {
            self.words[slot / 64] &= !(1 << (slot % 64));
            if self.words[slot / 64] == 0 {
                self.summary[slot / 4096] &= !(1 << (slot / 64 % 64));
            }
        }
        self.pool[at as usize].next = self.free;
        self.free = at;
        self.len -= 1;
        Some(state)
    }

    /// The first non-empty bucket at or after `slot`, going round the ring.
    fn next_nonempty(&self, slot: usize) -> usize {
        let w0 = slot / 64;
        let rest = self.words[w0] & (!0u64 << (slot % 64));
        if rest != 0 {
            return w0 * 64 + rest.trailing_zeros() as usize;
        }
        // The next non-zero word after w0, by the summary, going round.
        let nsum = self.summary.len();
        let (s0, bit) = (w0 / 64, w0 % 64);
        let mut word = None;
        let first = if bit == 63 {
            0
        } else {
            self.summary[s0] & (!0u64 << (bit + 1))
        };
        if first != 0 {
            word = Some(s0 * 64 + first.trailing_zeros() as usize);
        } else {
            for k in 1..=nsum {
                let s = (s0 + k) % nsum;
                if self.summary[s] != 0 {
                    word = Some(s * 64 + self.summary[s].trailing_zeros() as usize);
                    break;
                }
            }
        }
        let w = word.expect("len > 0 but no bucket is non-empty");
        w * 64 + self.words[w].trailing_zeros() as usize
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quad_heap_pops_in_priority_order() {
        let mut h = QuadHeap::default();
        let mut x = 12345u64;
        let mut all = vec![];
        for k in 0..1000u32 {
            x = x.wrapping_mul(6364136223846793005).wrapping_add(1);
            let e = Entry {
                f: ((x >> 40) % 97) as f64,
                g: (k % 7) as f32,
                state: k,
            };
            all.push(e);
            h.push(e);
        }
        all.sort_by(|a, b| a.f.total_cmp(&b.f).then(b.g.total_cmp(&a.g)));
        for want in all {
            let got = h.pop().unwrap();
            assert_eq!((got.f, got.g), (want.f, want.g));
        }
        assert!(h.pop().is_none());
    }

    #[test]
    fn ring_queue_pops_in_priority_order_and_lifo_among_equals() {
        let mut q = RingQueue::default();
        for round in 0..2u64 {
            let mut x = 99u64 + round;
            let mut popped = vec![];
            let mut last = 0.0f64;
            let mut pending: Vec<(f64, u32)> = vec![];
            // Interleave pushes (never below the last pop) and pops.
            for k in 0..6000u32 {
                x = x.wrapping_mul(6364136223846793005).wrapping_add(1);
                if k % 3 == 2 {
                    let s = q.pop().unwrap();
                    let (f, _) = pending.iter().copied().find(|p| p.1 == s).unwrap();
                    assert!(f >= last, "popped {f} after {last}");
                    let least = pending.iter().map(|p| p.0).fold(f64::INFINITY, f64::min);
                    assert_eq!(f, least);
                    pending.retain(|p| p.1 != s);
                    last = f;
                    popped.push(s);
                } else {
                    // Within the 2√2 span; every fourth key a hair (below the bucket
                    // width) above a multiple of 1/7, so buckets mix keys.
                    let hair = if k % 4 == 0 {
                        1e-7 * ((x >> 20) % 5) as f64
                    } else {
                        0.0
                    };
                    let f = last + ((x >> 33) % 20) as f64 / 7.0 + hair;
                    pending.push((f, k));
                    q.push(f, k);
                }
            }
            q.clear();
            assert!(q.pop().is_none());
        }
        // Emptied by a pop, then a push above and one equal to the popped
        // priority (a successor on a plateau): the equal one first.
        q.clear();
        q.push(37.9, 1);
        assert_eq!(q.pop(), Some(1));
        q.push(38.5, 2);
        q.push(37.9, 3);
        // Each in its own bucket (not clamped into 38.5's, a sorted list).
        let slot = |f: f64| (f * RING_SCALE) as usize % RING;
        assert_eq!(q.pool[q.head[slot(37.9)] as usize].state, 3);
        assert_eq!(q.pool[q.head[slot(38.5)] as usize].state, 2);
        assert_eq!(q.pop(), Some(3));
        assert_eq!(q.pop(), Some(2));
        assert_eq!(q.pop(), None);
        // Equal priorities: the most recent first.
        for s in 0..4 {
            q.push(2.5, s);
        }
        assert_eq!(q.pop(), Some(3));
        assert_eq!(q.pop(), Some(2));
    }
}
