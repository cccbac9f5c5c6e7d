//! The worker threads of a trainer, made once ([`Team`]): one rayon pool
//! that every forward pass, backward pass and weight-gradient job of its
//! workspaces reuses, and that the batch schedule spreads its sequences
//! over, as polars keeps one `POOL` for everything. No pass spawns threads.

use std::fmt;
use std::sync::Arc;

use crate::error::{Error, Result};

/// `threads` worker threads (none of its own for one: the caller's thread
/// does the work). Cloning shares the same threads.
#[derive(Clone)]
pub struct Team {
    threads: usize,
    pool: Option<Arc<rayon::ThreadPool>>,
}

impl fmt::Debug for Team {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Team")
            .field("threads", &self.threads)
            .finish()
    }
}

impl Team {
    /// A team of `threads` (at least 1) workers.
    pub fn new(threads: usize) -> Result<Self> {
        let threads = threads.max(1);
        let pool = if threads > 1 {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .thread_name(|k| format!("mtdata-learner-{k}"))
                .build()
                .map_err(|e| Error::ThreadPool {
                    threads,
                    message: e.to_string(),
                })?;
            Some(Arc::new(pool))
        } else {
            None
        };
        Ok(Self { threads, pool })
    }

    /// The cores this process may use (1 when the system does not say):
    /// the default thread count of `train` and `bench train`, as in JAX and
    /// PyTorch.
    pub fn all_cores() -> usize {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    }

    /// One worker: the caller's thread.
    pub fn solo() -> Self {
        Self {
            threads: 1,
            pool: None,
        }
    }

    /// Worker count.
    pub fn threads(&self) -> usize {
        self.threads
    }

    /// `work(k)` on every worker k at once (all of them run together, so
    /// they may meet); results in worker order.
    pub(crate) fn broadcast<R: Send>(&self, work: impl Fn(usize) -> R + Sync) -> Vec<R> {
        match &self.pool {
            Some(pool) => pool.broadcast(|ctx| work(ctx.index())),
            None => vec![work(0)],
        }
    }
}
