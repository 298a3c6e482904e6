//! Settings of the local-planning sessions and the per-server registry that
//! enforces the concurrent-session limit and hands out session ids.

use clap::Args;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Duration;
use tokio::sync::{OwnedSemaphorePermit, Semaphore};

/// Settings of `/plan/local` sessions and `POST /plan/simulate` (flags of
/// `skyplan serve`, each also a `SKYPLAN_*` environment variable).
#[derive(Debug, Clone, Args)]
pub struct LocalConfig {
    /// Most `/plan/local` WebSocket sessions open at once; further upgrade
    /// requests get 503 (problem `overloaded`) with Retry-After.
    #[arg(long, env = "SKYPLAN_WS_MAX_SESSIONS", default_value_t = 1024, value_parser = clap::value_parser!(u32).range(1..))]
    pub ws_max_sessions: u32,

    /// A session that receives no frame for this long is closed (1001, "idle timeout").
    #[arg(long, env = "SKYPLAN_WS_IDLE_TIMEOUT_MS", default_value_t = 30_000, value_parser = clap::value_parser!(u64).range(1..))]
    pub ws_idle_timeout_ms: u64,

    /// The server pings every session this often; a session whose peer has
    /// not answered the previous ping by the next one is closed (1001).
    #[arg(long, env = "SKYPLAN_WS_PING_INTERVAL_MS", default_value_t = 10_000, value_parser = clap::value_parser!(u64).range(1..))]
    pub ws_ping_interval_ms: u64,

    /// Largest text frame accepted, in bytes: larger ones get an error frame
    /// (`frame_too_large`); frames over 16× this close the session (1009).
    #[arg(long, env = "SKYPLAN_WS_MAX_FRAME_BYTES", default_value_t = 256 * 1024, value_parser = clap::value_parser!(u64).range(64..=(64 << 20)))]
    pub ws_max_frame_bytes: u64,

    /// Consecutive refused frames after which the session is closed (1008).
    #[arg(long, env = "SKYPLAN_WS_MAX_CONSECUTIVE_ERRORS", default_value_t = 100, value_parser = clap::value_parser!(u32).range(1..))]
    pub ws_max_consecutive_errors: u32,

    /// Largest DWA step a session may ask for, in trajectory points
    /// evaluated per tick (n_v × n_omega × horizon/dt); larger `start`s are refused.
    #[arg(long, env = "SKYPLAN_WS_MAX_TICK_WORK", default_value_t = 2_000_000, value_parser = clap::value_parser!(u64).range(1..))]
    pub ws_max_tick_work: u64,

    /// Ticks costing more than this many trajectory points run on the
    /// blocking pool instead of the session's task.
    #[arg(long, env = "SKYPLAN_WS_INLINE_TICK_WORK", default_value_t = 100_000)]
    pub ws_inline_tick_work: u64,

    /// Time budget of one `POST /plan/simulate` in milliseconds (global plan
    /// and flight, including the wait for a worker); past it: 503 with Retry-After.
    #[arg(long, env = "SKYPLAN_SIMULATE_BUDGET_MS", default_value_t = 20_000, value_parser = clap::value_parser!(u64).range(1..))]
    pub simulate_budget_ms: u64,

    /// Step budget of one simulation: a request whose `max_steps` is above it
    /// is refused (422, like the planner's node-expansion budget), and the
    /// default `max_steps` is this budget.
    #[arg(long, env = "SKYPLAN_SIMULATE_MAX_STEPS", default_value_t = 20_000, value_parser = clap::value_parser!(u64).range(1..))]
    pub simulate_max_steps: u64,
}

impl LocalConfig {
    pub fn idle_timeout(&self) -> Duration {
        Duration::from_millis(self.ws_idle_timeout_ms)
    }
    pub fn ping_interval(&self) -> Duration {
        Duration::from_millis(self.ws_ping_interval_ms)
    }
    pub fn max_frame_bytes(&self) -> usize {
        usize::try_from(self.ws_max_frame_bytes).unwrap_or(usize::MAX)
    }
    /// Frames past this are a protocol violation that closes the session.
    pub fn hard_frame_bytes(&self) -> usize {
        self.max_frame_bytes().saturating_mul(16)
    }
    pub fn simulate_budget(&self) -> Duration {
        Duration::from_millis(self.simulate_budget_ms)
    }
}

impl Default for LocalConfig {
    /// The documented defaults (environment not read).
    fn default() -> Self {
        crate::config::Config::defaults().local
    }
}

/// The open sessions of one server.
#[derive(Debug)]
pub struct Registry {
    slots: Arc<Semaphore>,
    max: usize,
    next: AtomicU64,
    /// Random per-server prefix, so session ids are unique across restarts.
    prefix: String,
}

/// A held session slot; dropping it frees the slot.
#[derive(Debug)]
pub struct SessionSlot {
    pub id: String,
    _permit: OwnedSemaphorePermit,
}

impl Registry {
    pub fn new(max_sessions: usize) -> Self {
        let max = max_sessions.max(1);
        Registry {
            slots: Arc::new(Semaphore::new(max)),
            max,
            next: AtomicU64::new(1),
            prefix: uuid::Uuid::new_v4().simple().to_string()[..8].to_string(),
        }
    }

    /// A slot for a new session, or `None` when the limit is reached.
    pub fn try_open(&self) -> Option<SessionSlot> {
        let permit = self.slots.clone().try_acquire_owned().ok()?;
        let n = self.next.fetch_add(1, Ordering::Relaxed);
        Some(SessionSlot {
            id: format!("{}-{n}", self.prefix),
            _permit: permit,
        })
    }

    /// Sessions open now.
    pub fn open(&self) -> usize {
        self.max - self.slots.available_permits()
    }

    pub fn limit(&self) -> usize {
        self.max
    }

    /// Sessions opened since the registry was made.
    pub fn opened(&self) -> u64 {
        self.next.load(Ordering::Relaxed) - 1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_limit_holds_and_a_closed_session_frees_its_slot() {
        let r = Registry::new(2);
        let a = r.try_open().unwrap();
        let b = r.try_open().unwrap();
        assert_ne!(a.id, b.id);
        assert!(r.try_open().is_none());
        assert_eq!(r.open(), 2);
        drop(a);
        assert!(r.try_open().is_some());
        assert_eq!(r.opened(), 3);
    }

    #[test]
    fn defaults_are_the_documented_ones() {
        let c = LocalConfig::default();
        assert_eq!(c.ws_max_sessions, 1024);
        assert_eq!(c.idle_timeout(), Duration::from_secs(30));
        assert_eq!(c.hard_frame_bytes(), 16 * 256 * 1024);
    }
}
