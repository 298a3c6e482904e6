//! Open lists of the grid search: a 4-ary heap, and for standard A* a
//! monotone bucket queue of small 4-ary heaps. Both pop in exact priority
//! order (smaller f, then larger g).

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

/// Bucket width of [`BucketQueue`] is 1 / `BUCKET_SCALE` cells of f.
const BUCKET_SCALE: f64 = 8.0;

/// A monotone two-level open list for standard A*: entries are grouped by
/// ⌊f·8⌋ into buckets, each a small [`QuadHeap`]. Every entry of a lower
/// bucket has a smaller f, and each bucket is ordered exactly, so entries
/// pop in the same order as from one heap, but each heap stays small (the
/// open list of a consistent-heuristic A* spans few f-levels).
#[derive(Debug, Default)]
pub(super) struct BucketQueue {
    buckets: Vec<QuadHeap>,
    /// No non-empty bucket lies below `cursor`.
    cursor: usize,
    /// Highest bucket used since the last clear.
    high: usize,
    len: usize,
}

impl BucketQueue {
    pub(super) fn clear(&mut self) {
        let top = (self.high + 1).min(self.buckets.len());
        for b in &mut self.buckets[..top] {
            b.clear();
        }
        self.cursor = 0;
        self.high = 0;
        self.len = 0;
    }

    #[inline]
    pub(super) fn push(&mut self, e: Entry) {
        let b = (e.f * BUCKET_SCALE) as usize;
        if b >= self.buckets.len() {
            self.buckets.resize_with(b + 1024, QuadHeap::default);
        }
        self.buckets[b].push(e);
        self.cursor = self.cursor.min(b);
        self.high = self.high.max(b);
        self.len += 1;
    }

    #[inline]
    pub(super) fn pop(&mut self) -> Option<Entry> {
        if self.len == 0 {
            return None;
        }
        while self.buckets[self.cursor].v.is_empty() {
            self.cursor += 1;
        }
        self.len -= 1;
        self.buckets[self.cursor].pop()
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
    fn bucket_queue_pops_in_priority_order() {
        let mut q = BucketQueue::default();
        for round in 0..2 {
            let mut x = 99u64 + round;
            let mut all = vec![];
            for k in 0..3000u32 {
                x = x.wrapping_mul(6364136223846793005).wrapping_add(1);
                let e = Entry {
                    f: ((x >> 33) % 100_000) as f64 / 997.0,
                    g: (k % 5) as f32,
                    state: k,
                };
                all.push(e);
                q.push(e);
            }
            all.sort_by(|a, b| a.f.total_cmp(&b.f).then(b.g.total_cmp(&a.g)));
            for want in all {
                let got = q.pop().unwrap();
                assert_eq!((got.f, got.g), (want.f, want.g));
            }
            assert!(q.pop().is_none());
            q.clear();
        }
    }
}
