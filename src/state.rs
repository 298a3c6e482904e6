//! Shared server state, and the one way to get a processed map:
//! [`AppState::load_map`] (cache first, else rebuilt from the database).

use crate::auth::{ApiKeys, Owner};
use crate::cache::{CachedMap, MapCache};
use crate::config::Config;
use crate::db::Db;
use crate::error::ApiError;
use crate::jobs::Jobs;
use crate::metrics::Metrics;
use skyplan_core::map::{MapLimits, MapSpec};
use skyplan_core::preprocess::{preprocess, ProcessedMap};
use std::collections::HashMap;
use std::sync::{Arc, Mutex};

/// Everything handlers share (cheap to clone).
#[derive(Clone)]
pub struct AppState {
    pub config: Arc<Config>,
    pub db: Db,
    pub cache: Arc<MapCache>,
    pub metrics: Arc<Metrics>,
    pub jobs: Jobs,
    pub keys: Arc<ApiKeys>,
    /// Open `/plan/local` sessions and their limit.
    pub sessions: Arc<crate::local::Registry>,
    /// Per-map locks so concurrent cache misses rebuild a map only once.
    loading: Arc<Mutex<HashMap<String, Arc<tokio::sync::Mutex<()>>>>>,
}

impl AppState {
    pub fn new(config: Config, db: Db, keys: ApiKeys) -> Self {
        let metrics = Arc::new(Metrics::default());
        AppState {
            cache: Arc::new(MapCache::new(
                usize::try_from(config.cache_maps).unwrap_or(usize::MAX),
                config.cache_max_cells,
            )),
            jobs: Jobs::new(config.job_slots(), metrics.clone()),
            metrics,
            sessions: Arc::new(crate::local::Registry::new(
                config.local.ws_max_sessions as usize,
            )),
            keys: Arc::new(keys),
            db,
            config: Arc::new(config),
            loading: Arc::default(),
        }
    }

    /// The gauges `/metrics` reads off the cache and the session registry.
    pub fn live(&self) -> crate::metrics::Live {
        let (cache_maps, cache_cells) = self.cache.usage();
        crate::metrics::Live {
            cache_maps,
            cache_cells,
            sessions_open: self.sessions.open(),
            sessions_limit: self.sessions.limit(),
            sessions_opened: self.sessions.opened(),
        }
    }

    /// The map limits uploads are validated against.
    pub fn map_limits(&self) -> MapLimits {
        MapLimits {
            max_cells: self.config.max_cells,
        }
    }

    /// Preprocesses an uploaded `spec` on the job pool within the
    /// preprocessing budget, validating it against the configured limits.
    pub async fn preprocess(&self, spec: MapSpec) -> Result<ProcessedMap, ApiError> {
        self.preprocess_with(spec, self.map_limits()).await
    }

    async fn preprocess_with(
        &self,
        spec: MapSpec,
        limits: MapLimits,
    ) -> Result<ProcessedMap, ApiError> {
        let deadline = tokio::time::Instant::now() + self.config.preprocess_budget();
        let result = self
            .jobs
            .run("preprocessing", deadline, move || {
                preprocess(&spec, &limits)
            })
            .await;
        let result = match result {
            Ok(Ok(map)) => Ok(map),
            Ok(Err(e)) => Err(ApiError::InvalidMap(e)),
            Err(e) => Err(e),
        };
        self.metrics.record_preprocess(match &result {
            Ok(_) => "ok",
            Err(e) => e.code(),
        });
        result
    }

    /// The processed map `id` of `owner`: from the cache, else rebuilt from
    /// the stored JSON (once, however many requests ask at the same time).
    /// Another owner's map is [`ApiError::MapNotFound`], exactly like a missing one.
    pub async fn load_map(&self, owner: &Owner, id: &str) -> Result<Arc<CachedMap>, ApiError> {
        if let Some(m) = self.cache.get(owner.as_str(), id) {
            self.metrics.cache_hit();
            return Ok(m);
        }
        self.with_map_lock(id, self.load_map_uncached(owner, id))
            .await
    }

    /// Drops map `id` from the cache after any rebuild of it in flight has
    /// finished (so a rebuild racing a DELETE cannot leave it cached).
    pub async fn forget_map(&self, id: &str) {
        self.with_map_lock(id, async { self.cache.remove(id) })
            .await
    }

    /// Runs `f` holding the per-map lock of `id`.
    async fn with_map_lock<T>(&self, id: &str, f: impl std::future::Future<Output = T>) -> T {
        let lock = {
            let mut loading = self.loading.lock().unwrap_or_else(|p| p.into_inner());
            loading.entry(id.to_string()).or_default().clone()
        };
        let result = {
            let _guard = lock.lock().await;
            f.await
        };
        {
            let mut loading = self.loading.lock().unwrap_or_else(|p| p.into_inner());
            // Drop the entry once nobody else waits on it.
            if Arc::strong_count(&lock) <= 2 {
                loading.remove(id);
            }
        }
        result
    }

    async fn load_map_uncached(&self, owner: &Owner, id: &str) -> Result<Arc<CachedMap>, ApiError> {
        // Someone may have rebuilt it while we waited for the lock.
        if let Some(m) = self.cache.get(owner.as_str(), id) {
            self.metrics.cache_hit();
            return Ok(m);
        }
        let not_found = || ApiError::MapNotFound { id: id.to_string() };
        let record = self
            .db
            .get_map(owner.as_str(), id)
            .await?
            .ok_or_else(not_found)?;
        self.metrics.cache_miss();
        let spec: MapSpec = serde_json::from_str(&record.spec)
            .map_err(|e| ApiError::Internal(format!("stored map {id} is not a valid map: {e}")))?;
        // The stored spec passed validation when it was uploaded; a cell limit
        // lowered since then does not make a stored map disappear (it was
        // accepted; the cache bounds memory). Any other rejection means the
        // validation rules changed under stored data: a server-side problem.
        let limits = MapLimits {
            max_cells: u64::MAX,
        };
        let map = match self.preprocess_with(spec, limits).await {
            Err(ApiError::InvalidMap(e)) => {
                return Err(ApiError::Internal(format!(
                    "stored map {id} no longer passes validation: {e}"
                )))
            }
            other => other?,
        };
        let cached = Arc::new(CachedMap::new(record.id, record.owner, map));
        self.cache.insert(cached.clone());
        Ok(cached)
    }
}
