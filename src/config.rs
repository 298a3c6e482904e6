//! Service configuration: one struct, every setting both a `--flag` and a
//! `SKYPLAN_*` environment variable (the flag wins).

use clap::{Args, ValueEnum};
use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;

/// How log lines are written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
pub enum LogFormat {
    /// Human-readable, one line per event.
    #[default]
    Text,
    /// One JSON object per line, for log shippers.
    Json,
}

/// Configuration of `skyplan serve`.
#[derive(Debug, Clone, Args)]
pub struct Config {
    /// Address to listen on (port 0: any free port).
    #[arg(long, env = "SKYPLAN_ADDR", default_value = "127.0.0.1:8080")]
    pub addr: SocketAddr,

    /// sqlx database URL. A SQLite file (and its directory) is created on first start.
    #[arg(
        long,
        env = "SKYPLAN_DATABASE_URL",
        default_value = "sqlite://./data/skyplan.db"
    )]
    pub database_url: String,

    /// Comma-separated API keys; when set (or --api-keys-file is), every route
    /// except health, readiness, metrics and docs requires `Authorization: Bearer KEY`.
    #[arg(long, env = "SKYPLAN_API_KEYS", hide_env_values = true)]
    pub api_keys: Option<String>,

    /// File with one API key per line (blank lines and `#` comments ignored).
    #[arg(long, env = "SKYPLAN_API_KEYS_FILE")]
    pub api_keys_file: Option<PathBuf>,

    /// Log format.
    #[arg(long, env = "SKYPLAN_LOG_FORMAT", value_enum, default_value_t = LogFormat::Text)]
    pub log_format: LogFormat,

    /// Log filter (tracing-subscriber EnvFilter syntax, e.g. `info,skyplan=debug`).
    #[arg(long, env = "SKYPLAN_LOG", default_value = "info")]
    pub log_filter: String,

    /// Most processed maps kept in the in-memory cache.
    #[arg(long, env = "SKYPLAN_CACHE_MAPS", default_value_t = 64, value_parser = clap::value_parser!(u64).range(1..))]
    pub cache_maps: u64,

    /// Most grid cells (summed over cached maps) kept in the cache; about 10 bytes each.
    /// The most recently used map is always kept, whatever its size.
    #[arg(long, env = "SKYPLAN_CACHE_MAX_CELLS", default_value_t = 50_000_000)]
    pub cache_max_cells: u64,

    /// Largest map accepted, in grid cells (width × height); at most
    /// 477 218 588 (`skyplan_core::map::MAX_CELLS`). A search on a map of n
    /// cells reserves 81·n bytes per worker (9 per (cell, heading) state);
    /// only the pages it touches become resident.
    #[arg(long, env = "SKYPLAN_MAX_CELLS", default_value_t = skyplan_core::map::DEFAULT_MAX_CELLS, value_parser = clap::value_parser!(u64).range(1..=skyplan_core::map::MAX_CELLS))]
    pub max_cells: u64,

    /// Largest request body accepted, in bytes (larger: 413).
    #[arg(long, env = "SKYPLAN_BODY_LIMIT", default_value_t = 8 * 1024 * 1024)]
    pub body_limit: usize,

    /// Time budget of one global plan in milliseconds, including the wait for a
    /// worker; past it the request gets 503 with Retry-After.
    #[arg(long, env = "SKYPLAN_PLAN_BUDGET_MS", default_value_t = 10_000, value_parser = clap::value_parser!(u64).range(1..))]
    pub plan_budget_ms: u64,

    /// Time budget of preprocessing one uploaded (or reloaded) map in milliseconds.
    #[arg(long, env = "SKYPLAN_PREPROCESS_BUDGET_MS", default_value_t = 30_000, value_parser = clap::value_parser!(u64).range(1..))]
    pub preprocess_budget_ms: u64,

    /// Node-expansion budget of one global plan (larger searches: 422 budget_exceeded).
    #[arg(long, env = "SKYPLAN_PLAN_MAX_EXPANSIONS", default_value_t = skyplan_core::plan::DEFAULT_MAX_EXPANSIONS)]
    pub plan_max_expansions: usize,

    /// Most CPU-heavy jobs (preprocessing, planning) running at once; 0: the number of CPUs.
    #[arg(long, env = "SKYPLAN_MAX_CONCURRENT_JOBS", default_value_t = 0)]
    pub max_concurrent_jobs: usize,

    /// Seconds a client should wait before retrying after a 503 (Retry-After).
    #[arg(long, env = "SKYPLAN_RETRY_AFTER_SECS", default_value_t = 1)]
    pub retry_after_secs: u64,

    /// Overall timeout of one HTTP request in seconds (past it: 503).
    #[arg(long, env = "SKYPLAN_REQUEST_TIMEOUT_SECS", default_value_t = 60, value_parser = clap::value_parser!(u64).range(1..))]
    pub request_timeout_secs: u64,

    /// Comma-separated origins allowed by CORS (`*`: any). Empty: no CORS headers.
    #[arg(long, env = "SKYPLAN_CORS_ORIGINS", default_value = "")]
    pub cors_origins: String,

    /// Largest page size of GET /maps.
    #[arg(long, env = "SKYPLAN_MAX_PAGE_SIZE", default_value_t = 100, value_parser = clap::value_parser!(u32).range(1..))]
    pub max_page_size: u32,

    /// `/plan/local` sessions and `/plan/simulate` (owned by `crate::local`).
    #[command(flatten)]
    pub local: crate::local::LocalConfig,
}

impl Config {
    /// The defaults, as `skyplan serve` with no flags and no environment would use
    /// (environment variables are NOT read).
    pub fn defaults() -> Self {
        Self::from_args_without_env(&[]).expect("defaults parse")
    }

    /// `args` (flags only) parsed with the environment masked: clap reads
    /// `env` values at parse time, so this goes through `Command` with env
    /// disabled.
    pub fn from_args_without_env(args: &[&str]) -> Result<Self, clap::Error> {
        #[derive(clap::Parser)]
        struct Wrapper {
            #[command(flatten)]
            config: Config,
        }
        let mut cmd = <Wrapper as clap::CommandFactory>::command();
        cmd = cmd.mut_args(|a| a.env(None::<&str>));
        let matches =
            cmd.try_get_matches_from(std::iter::once("skyplan").chain(args.iter().copied()))?;
        <Config as clap::FromArgMatches>::from_arg_matches(&matches)
    }

    pub fn plan_budget(&self) -> Duration {
        Duration::from_millis(self.plan_budget_ms)
    }
    pub fn preprocess_budget(&self) -> Duration {
        Duration::from_millis(self.preprocess_budget_ms)
    }
    pub fn request_timeout(&self) -> Duration {
        Duration::from_secs(self.request_timeout_secs)
    }
    /// The effective job concurrency (0 resolved to the CPU count).
    pub fn job_slots(&self) -> usize {
        if self.max_concurrent_jobs > 0 {
            self.max_concurrent_jobs
        } else {
            std::thread::available_parallelism().map_or(2, |n| n.get())
        }
    }
    /// The CORS origins, trimmed, empty entries dropped.
    pub fn cors_origin_list(&self) -> Vec<String> {
        split_list(&self.cors_origins)
    }

    /// The API keys from `api_keys` and `api_keys_file` together. Empty: open service.
    pub fn load_api_keys(&self) -> anyhow::Result<Vec<String>> {
        let mut keys: Vec<String> = self.api_keys.as_deref().map(split_list).unwrap_or_default();
        if let Some(path) = &self.api_keys_file {
            let text = std::fs::read_to_string(path).map_err(|e| {
                anyhow::anyhow!("--api-keys-file {}: cannot read: {e}", path.display())
            })?;
            keys.extend(
                text.lines()
                    .map(str::trim)
                    .filter(|l| !l.is_empty() && !l.starts_with('#'))
                    .map(String::from),
            );
        }
        if let Some(bad) = keys.iter().find(|k| k.chars().any(|c| c.is_whitespace())) {
            anyhow::bail!(
                "API keys must not contain whitespace (key starting {:?})",
                bad.chars().take(4).collect::<String>()
            );
        }
        Ok(keys)
    }
}

fn split_list(s: &str) -> Vec<String> {
    s.split(',')
        .map(str::trim)
        .filter(|x| !x.is_empty())
        .map(String::from)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_match_the_documented_values() {
        let c = Config::defaults();
        assert_eq!(c.addr.to_string(), "127.0.0.1:8080");
        assert_eq!(c.database_url, "sqlite://./data/skyplan.db");
        assert_eq!(c.max_cells, 25_000_000);
        assert!(c.api_keys.is_none());
        assert_eq!(c.log_format, LogFormat::Text);
    }

    #[test]
    fn rejects_max_cells_beyond_what_a_search_can_index() {
        let parse = |v: u64| Config::from_args_without_env(&["--max-cells", &v.to_string()]);
        let ceiling = skyplan_core::map::MAX_CELLS;
        assert_eq!(parse(ceiling).unwrap().max_cells, ceiling);
        let err = parse(ceiling + 1).unwrap_err().to_string();
        assert!(err.contains("--max-cells"), "{err}");
    }

    #[test]
    fn api_keys_combine_env_list_and_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("keys");
        std::fs::write(&path, "# ops\nkey-b\n\n  key-c  \n").unwrap();
        let mut c = Config::defaults();
        c.api_keys = Some(" key-a , ,".into());
        c.api_keys_file = Some(path);
        assert_eq!(c.load_api_keys().unwrap(), ["key-a", "key-b", "key-c"]);
    }

    #[test]
    fn rejects_unreadable_api_keys_file() {
        let mut c = Config::defaults();
        c.api_keys_file = Some("/nonexistent/skyplan-keys".into());
        let e = c.load_api_keys().unwrap_err().to_string();
        assert!(e.contains("--api-keys-file"), "{e}");
    }
}
