//! The bounded LRU of processed maps (grid + clearance field), so a plan never
//! reruns preprocessing. Bounded both by the number of maps and by their total
//! number of cells (≈ 10 bytes each: occupancy, move mask, squared clearance, nearest
//! index); the most recently inserted map is always kept.

use lru::LruCache;
use skyplan_core::preprocess::{ProcessedMap, ProcessedMapView};
use std::num::NonZeroUsize;
use std::sync::{Arc, Mutex, OnceLock};

/// One cached map.
#[derive(Debug)]
pub struct CachedMap {
    pub id: String,
    /// Owner hash, checked on every lookup.
    pub owner: String,
    pub map: ProcessedMap,
    view: OnceLock<Arc<ProcessedMapView>>,
}

impl CachedMap {
    pub fn new(id: String, owner: String, map: ProcessedMap) -> Self {
        CachedMap {
            id,
            owner,
            map,
            view: OnceLock::new(),
        }
    }

    /// The processed view (with the run-length grid), computed once.
    pub fn view(&self) -> Arc<ProcessedMapView> {
        self.view.get_or_init(|| Arc::new(self.map.view())).clone()
    }

    fn cells(&self) -> u64 {
        (self.map.width() as u64) * (self.map.height() as u64)
    }
}

struct Inner {
    lru: LruCache<String, Arc<CachedMap>>,
    cells: u64,
}

/// Thread-safe bounded LRU keyed by map id.
pub struct MapCache {
    inner: Mutex<Inner>,
    max_cells: u64,
}

impl MapCache {
    pub fn new(max_maps: usize, max_cells: u64) -> Self {
        MapCache {
            inner: Mutex::new(Inner {
                lru: LruCache::new(NonZeroUsize::new(max_maps.max(1)).expect("max(1)")),
                cells: 0,
            }),
            max_cells,
        }
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Inner> {
        // A panic while holding the lock cannot leave the LRU inconsistent
        // (all updates are single calls), so recover from poisoning.
        self.inner.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// The map `id` if cached and owned by `owner` (marks it most recently used).
    pub fn get(&self, owner: &str, id: &str) -> Option<Arc<CachedMap>> {
        let mut inner = self.lock();
        inner.lru.get(id).filter(|m| m.owner == owner).cloned()
    }

    /// Inserts (or replaces) a map, evicting least recently used ones past the bounds.
    pub fn insert(&self, map: Arc<CachedMap>) {
        let mut inner = self.lock();
        let cells = map.cells();
        if let Some((_, old)) = inner.lru.push(map.id.clone(), map) {
            inner.cells -= old.cells();
        }
        inner.cells += cells;
        while inner.cells > self.max_cells && inner.lru.len() > 1 {
            match inner.lru.pop_lru() {
                Some((_, old)) => inner.cells -= old.cells(),
                None => break,
            }
        }
    }

    pub fn remove(&self, id: &str) {
        let mut inner = self.lock();
        if let Some(old) = inner.lru.pop(id) {
            inner.cells -= old.cells();
        }
    }

    /// `(maps, cells)` currently cached.
    pub fn usage(&self) -> (usize, u64) {
        let inner = self.lock();
        (inner.lru.len(), inner.cells)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use skyplan_core::grid::OccupancyGrid;

    fn map(id: &str, side: usize) -> Arc<CachedMap> {
        let grid = OccupancyGrid::from_fn(side, side, |i, j| i == j);
        Arc::new(CachedMap::new(
            id.into(),
            "owner".into(),
            ProcessedMap::from_grid(id, grid),
        ))
    }

    #[test]
    fn evicts_least_recently_used_past_the_map_count() {
        let c = MapCache::new(2, u64::MAX);
        c.insert(map("a", 2));
        c.insert(map("b", 2));
        assert!(c.get("owner", "a").is_some()); // a is now most recent
        c.insert(map("c", 2));
        assert!(c.get("owner", "b").is_none());
        assert!(c.get("owner", "a").is_some());
        assert_eq!(c.usage(), (2, 8));
    }

    #[test]
    fn evicts_past_the_cell_budget_but_keeps_the_newest() {
        let c = MapCache::new(10, 100);
        c.insert(map("a", 8)); // 64 cells
        c.insert(map("b", 6)); // 36 cells: 100 total, fits
        assert_eq!(c.usage(), (2, 100));
        c.insert(map("big", 20)); // 400 cells alone
        assert_eq!(c.usage(), (1, 400));
        assert!(c.get("owner", "big").is_some());
    }

    #[test]
    fn other_owners_do_not_see_a_cached_map() {
        let c = MapCache::new(2, u64::MAX);
        c.insert(map("a", 2));
        assert!(c.get("someone-else", "a").is_none());
        c.remove("a");
        assert_eq!(c.usage(), (0, 0));
    }
}
