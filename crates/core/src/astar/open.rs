//! Open lists of the grid search: a 4-ary heap (smaller f, then larger g),
//! for the improved search, whose f is not monotone; and for standard A*,
//! whose f never decreases along the expansions, a monotone radix heap over
//! the exact f64 keys (smaller f first; among equal f, the last pushed).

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

/// An entry of [`RadixHeap`]: the key is the bit pattern of a non-negative
/// f64, which orders like the number itself.
#[derive(Debug, Clone, Copy)]
struct Keyed {
    key: u64,
    state: u32,
}

/// Buckets of [`RadixHeap`]: bucket 0 holds keys equal to `last`, bucket
/// b ≥ 1 the keys whose highest bit differing from `last` is bit b − 1.
const RADIX_BUCKETS: usize = 65;

/// A monotone priority queue (a radix heap, Ahuja et al. 1990) over exact
/// f64 priorities: no pushed priority may be below the last popped one.
///
/// Consistent-heuristic A* satisfies this: a successor's f is at least its
/// parent's. A successor whose f rounds below the parent's (by rounding
/// only) is treated as equal to it. Pops are in exact priority order; among
/// equal priorities the most recently pushed comes first, which on the
/// plateaus of the octile heuristic keeps going deeper like a larger-g
/// tie-break. Each entry moves down at most 64 buckets over its life, and a
/// push or a pop from bucket 0 costs O(1), with no comparisons between
/// entries except when a bucket is split.
#[derive(Debug)]
pub(super) struct RadixHeap {
    buckets: [Vec<Keyed>; RADIX_BUCKETS],
    /// Bit b − 1 set iff bucket b ≥ 1 is non-empty.
    nonempty: u64,
    last: u64,
}

impl Default for RadixHeap {
    fn default() -> Self {
        RadixHeap {
            buckets: std::array::from_fn(|_| Vec::new()),
            nonempty: 0,
            last: 0,
        }
    }
}

impl RadixHeap {
    pub(super) fn clear(&mut self) {
        self.buckets[0].clear();
        while self.nonempty != 0 {
            let b = self.nonempty.trailing_zeros() as usize + 1;
            self.buckets[b].clear();
            self.nonempty &= self.nonempty - 1;
        }
        self.last = 0;
    }

    #[inline]
    fn bucket(&self, key: u64) -> usize {
        (64 - (key ^ self.last).leading_zeros()) as usize
    }

    /// Pushes `state` with priority `f` (finite, ≥ 0; raised to the last
    /// popped priority if below it by rounding).
    #[inline]
    pub(super) fn push(&mut self, f: f64, state: u32) {
        let key = f.to_bits().max(self.last);
        let b = self.bucket(key);
        self.buckets[b].push(Keyed { key, state });
        if b > 0 {
            self.nonempty |= 1 << (b - 1);
        }
    }

    /// Pops a state of least priority.
    #[inline]
    pub(super) fn pop(&mut self) -> Option<u32> {
        if let Some(e) = self.buckets[0].pop() {
            return Some(e.state);
        }
        if self.nonempty == 0 {
            return None;
        }
        self.split();
        self.buckets[0].pop().map(|e| e.state)
    }

    /// Moves the lowest non-empty bucket down around its least key, which
    /// becomes `last`: every entry lands in a lower bucket, the least ones
    /// in bucket 0.
    #[cold]
    fn split(&mut self) {
        let b = self.nonempty.trailing_zeros() as usize + 1;
        self.nonempty &= !(1 << (b - 1));
        let mut v = std::mem::take(&mut self.buckets[b]);
        self.last = v.iter().map(|e| e.key).min().expect("non-empty bucket");
        for &e in &v {
            let nb = self.bucket(e.key);
            self.buckets[nb].push(e);
            if nb > 0 {
                self.nonempty |= 1 << (nb - 1);
            }
        }
        v.clear();
        self.buckets[b] = v;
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
    fn radix_heap_pops_in_priority_order_and_lifo_among_equals() {
        let mut q = RadixHeap::default();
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
                    let f = last + ((x >> 33) % 64) as f64 / 7.0;
                    pending.push((f, k));
                    q.push(f, k);
                }
            }
            q.clear();
            assert!(q.pop().is_none());
        }
        // Equal priorities: the most recent first.
        for s in 0..4 {
            q.push(2.5, s);
        }
        assert_eq!(q.pop(), Some(3));
        assert_eq!(q.pop(), Some(2));
    }
}
