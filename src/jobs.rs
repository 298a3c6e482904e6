//! CPU-heavy work (preprocessing, planning) off the async runtime: on tokio's
//! blocking pool, at most N at once (a semaphore), each bounded by a deadline
//! that includes the wait for a free slot. Past the deadline the request gets
//! 503 (with Retry-After) while the runtime keeps serving everything else.

use crate::error::ApiError;
use crate::metrics::Metrics;
use std::sync::Arc;
use std::time::Duration;
use tokio::sync::Semaphore;
use tokio::time::Instant;

/// Extra time granted past a job's deadline before the request gives up on
/// it: the planner checks its own deadline only every few thousand expansions.
pub const DEADLINE_GRACE: Duration = Duration::from_millis(250);

/// The job pool.
#[derive(Debug, Clone)]
pub struct Jobs {
    slots: Arc<Semaphore>,
    metrics: Arc<Metrics>,
}

impl Jobs {
    pub fn new(slots: usize, metrics: Arc<Metrics>) -> Self {
        Jobs {
            slots: Arc::new(Semaphore::new(slots.max(1))),
            metrics,
        }
    }

    /// Runs `f` on the blocking pool once a slot is free, giving up with 503
    /// when `deadline` (+ [`DEADLINE_GRACE`] once running) passes first. The
    /// slot stays taken until `f` really returns, so abandoned work still
    /// counts against the limit. A panic in `f` becomes a 500.
    pub async fn run<T, F>(
        &self,
        what: &'static str,
        deadline: Instant,
        f: F,
    ) -> Result<T, ApiError>
    where
        T: Send + 'static,
        F: FnOnce() -> T + Send + 'static,
    {
        self.metrics.job_started();
        let _in_flight = InFlight(&self.metrics);
        let permit =
            match tokio::time::timeout_at(deadline, self.slots.clone().acquire_owned()).await {
                Ok(Ok(p)) => p,
                Ok(Err(_)) => return Err(ApiError::Internal("job pool closed".into())),
                Err(_) => {
                    return Err(ApiError::Overloaded(format!(
                        "no worker became free for {what} within its time budget; retry later"
                    )))
                }
            };
        let task = tokio::task::spawn_blocking(move || {
            let _permit = permit;
            f()
        });
        match tokio::time::timeout_at(deadline + DEADLINE_GRACE, task).await {
            Ok(Ok(v)) => Ok(v),
            Ok(Err(e)) if e.is_panic() => {
                tracing::error!(job = what, "job panicked");
                Err(ApiError::Internal(format!("{what} failed unexpectedly")))
            }
            Ok(Err(_)) => Err(ApiError::Internal(format!("{what} was cancelled"))),
            Err(_) => Err(ApiError::Overloaded(format!(
                "{what} ran past its time budget; retry later or with a smaller problem"
            ))),
        }
    }
}

struct InFlight<'a>(&'a Metrics);

impl Drop for InFlight<'_> {
    fn drop(&mut self) {
        self.0.job_finished();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[tokio::test]
    async fn a_job_past_its_deadline_is_answered_503_and_frees_nothing_early() {
        let jobs = Jobs::new(1, Arc::new(Metrics::default()));
        let (tx, rx) = std::sync::mpsc::channel::<()>();
        let slow = jobs.run(
            "planning",
            Instant::now() + Duration::from_millis(10),
            move || {
                let _ = rx.recv(); // held until the test releases it
            },
        );
        let e = slow.await.unwrap_err();
        assert_eq!(e.status(), axum::http::StatusCode::SERVICE_UNAVAILABLE);
        // The slot is still taken by the abandoned job: a second job waits and times out.
        let e = jobs
            .run(
                "planning",
                Instant::now() + Duration::from_millis(10),
                || (),
            )
            .await
            .unwrap_err();
        assert!(e.to_string().contains("no worker became free"), "{e}");
        tx.send(()).unwrap();
        let v = jobs
            .run("planning", Instant::now() + Duration::from_secs(30), || 7)
            .await
            .unwrap();
        assert_eq!(v, 7);
    }

    #[tokio::test]
    async fn a_panicking_job_is_a_500() {
        let jobs = Jobs::new(1, Arc::new(Metrics::default()));
        let e = jobs
            .run(
                "planning",
                Instant::now() + Duration::from_secs(30),
                || -> () { panic!("boom") },
            )
            .await
            .unwrap_err();
        assert_eq!(e.status(), axum::http::StatusCode::INTERNAL_SERVER_ERROR);
    }
}
