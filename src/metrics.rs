//! Prometheus metrics in the text exposition format (version 0.0.4): HTTP
//! requests and latency histograms per route, plans by algorithm and outcome,
//! map preprocessing by outcome, cache hits and misses, jobs in flight,
//! `/plan/local` sessions (open, limit, opened) and their global replans by
//! trigger and outcome.
//!
//! Routes are labelled by their template (`/maps/{id}`), never by the raw
//! path, so label cardinality stays bounded.

use axum::extract::{MatchedPath, Request, State};
use axum::middleware::Next;
use axum::response::Response;
use std::collections::BTreeMap;
use std::fmt::Write;
use std::sync::atomic::{AtomicI64, AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::Instant;

/// Latency histogram bucket bounds, seconds.
pub const LATENCY_BUCKETS: [f64; 14] = [
    0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5, 5.0, 10.0,
];

#[derive(Debug, Clone, Default)]
struct Histogram {
    /// Non-cumulative counts per bucket, plus the +Inf bucket last.
    counts: [u64; LATENCY_BUCKETS.len() + 1],
    sum: f64,
    count: u64,
}

impl Histogram {
    fn observe(&mut self, v: f64) {
        let k = LATENCY_BUCKETS
            .iter()
            .position(|&b| v <= b)
            .unwrap_or(LATENCY_BUCKETS.len());
        self.counts[k] += 1;
        self.sum += v;
        self.count += 1;
    }
}

#[derive(Debug, Default)]
struct Inner {
    /// (method, route, status) → count
    requests: BTreeMap<(String, String, u16), u64>,
    /// (method, route) → latency
    latency: BTreeMap<(String, String), Histogram>,
    /// (algorithm, outcome) → count
    plans: BTreeMap<(String, String), u64>,
    /// outcome → count
    preprocess: BTreeMap<String, u64>,
    /// (trigger, outcome) → count
    replans: BTreeMap<(&'static str, String), u64>,
}

/// What `/metrics` reads off the rest of the server at render time.
#[derive(Debug, Clone, Copy, Default)]
pub struct Live {
    pub cache_maps: usize,
    pub cache_cells: u64,
    pub sessions_open: usize,
    pub sessions_limit: usize,
    pub sessions_opened: u64,
}

/// All counters of one server.
#[derive(Debug, Default)]
pub struct Metrics {
    inner: Mutex<Inner>,
    cache_hits: AtomicU64,
    cache_misses: AtomicU64,
    jobs_in_flight: AtomicI64,
}

fn method_label(m: &axum::http::Method) -> &'static str {
    use axum::http::Method;
    match *m {
        Method::GET => "GET",
        Method::POST => "POST",
        Method::PUT => "PUT",
        Method::DELETE => "DELETE",
        Method::PATCH => "PATCH",
        Method::HEAD => "HEAD",
        Method::OPTIONS => "OPTIONS",
        _ => "other",
    }
}

fn escape(v: &str) -> String {
    v.replace('\\', "\\\\")
        .replace('"', "\\\"")
        .replace('\n', "\\n")
}

impl Metrics {
    fn lock(&self) -> std::sync::MutexGuard<'_, Inner> {
        self.inner.lock().unwrap_or_else(|p| p.into_inner())
    }

    pub fn record_request(&self, method: &str, route: &str, status: u16, seconds: f64) {
        let mut inner = self.lock();
        *inner
            .requests
            .entry((method.to_string(), route.to_string(), status))
            .or_default() += 1;
        inner
            .latency
            .entry((method.to_string(), route.to_string()))
            .or_default()
            .observe(seconds);
    }

    /// One global plan finished with `outcome` (`ok` or a problem code).
    pub fn record_plan(&self, algorithm: &str, outcome: &str) {
        *self
            .lock()
            .plans
            .entry((algorithm.to_string(), outcome.to_string()))
            .or_default() += 1;
    }

    /// One map preprocessing finished with `outcome` (`ok` or a problem code).
    pub fn record_preprocess(&self, outcome: &str) {
        *self
            .lock()
            .preprocess
            .entry(outcome.to_string())
            .or_default() += 1;
    }

    /// One `/plan/local` global replan (`trigger`: `automatic` or
    /// `requested`) finished with `outcome` (`ok` or a problem code).
    pub fn record_replan(&self, trigger: &'static str, outcome: &str) {
        *self
            .lock()
            .replans
            .entry((trigger, outcome.to_string()))
            .or_default() += 1;
    }

    pub fn cache_hit(&self) {
        self.cache_hits.fetch_add(1, Ordering::Relaxed);
    }
    pub fn cache_miss(&self) {
        self.cache_misses.fetch_add(1, Ordering::Relaxed);
    }
    pub fn job_started(&self) {
        self.jobs_in_flight.fetch_add(1, Ordering::Relaxed);
    }
    pub fn job_finished(&self) {
        self.jobs_in_flight.fetch_sub(1, Ordering::Relaxed);
    }

    /// The exposition text, with the gauges of `live`.
    pub fn render(&self, live: Live) -> String {
        let inner = self.lock();
        let mut out = String::new();
        let w = &mut out;

        let _ = writeln!(w, "# HELP skyplan_http_requests_total HTTP requests by method, route template and status.");
        let _ = writeln!(w, "# TYPE skyplan_http_requests_total counter");
        for ((m, r, s), n) in &inner.requests {
            let _ = writeln!(
                w,
                "skyplan_http_requests_total{{method=\"{m}\",route=\"{}\",status=\"{s}\"}} {n}",
                escape(r)
            );
        }

        let _ = writeln!(w, "# HELP skyplan_http_request_duration_seconds HTTP request latency by method and route template.");
        let _ = writeln!(w, "# TYPE skyplan_http_request_duration_seconds histogram");
        for ((m, r), h) in &inner.latency {
            let r = escape(r);
            let mut cum = 0;
            for (k, b) in LATENCY_BUCKETS.iter().enumerate() {
                cum += h.counts[k];
                let _ = writeln!(
                    w,
                    "skyplan_http_request_duration_seconds_bucket{{method=\"{m}\",route=\"{r}\",le=\"{b}\"}} {cum}"
                );
            }
            cum += h.counts[LATENCY_BUCKETS.len()];
            let _ = writeln!(
                w,
                "skyplan_http_request_duration_seconds_bucket{{method=\"{m}\",route=\"{r}\",le=\"+Inf\"}} {cum}"
            );
            let _ = writeln!(
                w,
                "skyplan_http_request_duration_seconds_sum{{method=\"{m}\",route=\"{r}\"}} {}",
                h.sum
            );
            let _ = writeln!(
                w,
                "skyplan_http_request_duration_seconds_count{{method=\"{m}\",route=\"{r}\"}} {}",
                h.count
            );
        }

        let _ = writeln!(w, "# HELP skyplan_plans_total Global plans by algorithm and outcome (ok or the problem code).");
        let _ = writeln!(w, "# TYPE skyplan_plans_total counter");
        for ((a, o), n) in &inner.plans {
            let _ = writeln!(
                w,
                "skyplan_plans_total{{algorithm=\"{}\",outcome=\"{}\"}} {n}",
                escape(a),
                escape(o)
            );
        }

        let _ = writeln!(w, "# HELP skyplan_preprocess_total Map preprocessing runs by outcome (ok or the problem code).");
        let _ = writeln!(w, "# TYPE skyplan_preprocess_total counter");
        for (o, n) in &inner.preprocess {
            let _ = writeln!(
                w,
                "skyplan_preprocess_total{{outcome=\"{}\"}} {n}",
                escape(o)
            );
        }

        let _ = writeln!(w, "# HELP skyplan_ws_replans_total Global replans of /plan/local sessions by trigger (automatic or requested) and outcome (ok or the problem code).");
        let _ = writeln!(w, "# TYPE skyplan_ws_replans_total counter");
        for ((t, o), n) in &inner.replans {
            let _ = writeln!(
                w,
                "skyplan_ws_replans_total{{trigger=\"{t}\",outcome=\"{}\"}} {n}",
                escape(o)
            );
        }
        drop(inner);

        let counters = [
            (
                "skyplan_map_cache_hits_total",
                "Processed-map lookups served from the cache.",
                self.cache_hits.load(Ordering::Relaxed),
            ),
            (
                "skyplan_map_cache_misses_total",
                "Processed-map lookups that rebuilt the map from the database.",
                self.cache_misses.load(Ordering::Relaxed),
            ),
            (
                "skyplan_ws_sessions_opened_total",
                "/plan/local sessions opened since the server started.",
                live.sessions_opened,
            ),
        ];
        for (name, help, v) in counters {
            let _ = writeln!(w, "# HELP {name} {help}\n# TYPE {name} counter\n{name} {v}");
        }
        let gauges = [
            (
                "skyplan_map_cache_maps",
                "Processed maps in the cache.",
                live.cache_maps as i64,
            ),
            (
                "skyplan_map_cache_cells",
                "Grid cells of the processed maps in the cache.",
                live.cache_cells as i64,
            ),
            (
                "skyplan_ws_sessions_open",
                "/plan/local sessions open now.",
                live.sessions_open as i64,
            ),
            (
                "skyplan_ws_sessions_limit",
                "Most /plan/local sessions open at once (SKYPLAN_WS_MAX_SESSIONS).",
                live.sessions_limit as i64,
            ),
            (
                "skyplan_jobs_in_flight",
                "Preprocessing and planning jobs running or waiting for a worker.",
                self.jobs_in_flight.load(Ordering::Relaxed),
            ),
        ];
        for (name, help, v) in gauges {
            let _ = writeln!(w, "# HELP {name} {help}\n# TYPE {name} gauge\n{name} {v}");
        }
        out
    }
}

/// Middleware: counts every request and its latency by route template.
pub async fn track(
    State(metrics): State<std::sync::Arc<Metrics>>,
    req: Request,
    next: Next,
) -> Response {
    let started = Instant::now();
    let method = method_label(req.method());
    let route = req
        .extensions()
        .get::<MatchedPath>()
        .map(|p| p.as_str().to_string())
        .unwrap_or_else(|| "unmatched".to_string());
    let res = next.run(req).await;
    metrics.record_request(
        method,
        &route,
        res.status().as_u16(),
        started.elapsed().as_secs_f64(),
    );
    res
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn histogram_buckets_are_cumulative_and_end_at_the_count() {
        let m = Metrics::default();
        m.record_request("GET", "/maps/{id}", 200, 0.0007);
        m.record_request("GET", "/maps/{id}", 404, 0.3);
        m.record_request("GET", "/maps/{id}", 200, 42.0);
        let text = m.render(Live::default());
        assert!(text.contains(
            "skyplan_http_request_duration_seconds_bucket{method=\"GET\",route=\"/maps/{id}\",le=\"0.001\"} 1"
        ));
        assert!(text.contains(
            "skyplan_http_request_duration_seconds_bucket{method=\"GET\",route=\"/maps/{id}\",le=\"0.5\"} 2"
        ));
        assert!(text.contains(
            "skyplan_http_request_duration_seconds_bucket{method=\"GET\",route=\"/maps/{id}\",le=\"+Inf\"} 3"
        ));
        assert!(text.contains(
            "skyplan_http_requests_total{method=\"GET\",route=\"/maps/{id}\",status=\"404\"} 1"
        ));
    }

    #[test]
    fn plans_are_counted_by_outcome() {
        let m = Metrics::default();
        m.record_plan("improved", "ok");
        m.record_plan("improved", "ok");
        m.record_plan("standard", "unreachable");
        let text = m.render(Live {
            cache_maps: 1,
            cache_cells: 2500,
            ..Live::default()
        });
        assert!(text.contains("skyplan_plans_total{algorithm=\"improved\",outcome=\"ok\"} 2"));
        assert!(
            text.contains("skyplan_plans_total{algorithm=\"standard\",outcome=\"unreachable\"} 1")
        );
        assert!(text.contains("skyplan_map_cache_cells 2500"));
    }

    #[test]
    fn sessions_and_replans_are_exposed() {
        let m = Metrics::default();
        m.record_replan("automatic", "ok");
        m.record_replan("automatic", "blocked");
        m.record_replan("automatic", "blocked");
        m.record_replan("requested", "ok");
        let text = m.render(Live {
            sessions_open: 3,
            sessions_limit: 1024,
            sessions_opened: 7,
            ..Live::default()
        });
        for line in [
            "skyplan_ws_replans_total{trigger=\"automatic\",outcome=\"blocked\"} 2",
            "skyplan_ws_replans_total{trigger=\"automatic\",outcome=\"ok\"} 1",
            "skyplan_ws_replans_total{trigger=\"requested\",outcome=\"ok\"} 1",
            "skyplan_ws_sessions_open 3",
            "skyplan_ws_sessions_limit 1024",
            "skyplan_ws_sessions_opened_total 7",
        ] {
            assert!(text.lines().any(|l| l == line), "{line} missing in\n{text}");
        }
    }
}
