//! Worker threads: one place where a command's thread count becomes a rayon
//! pool. Images do not depend on it (see `crate::render`), only speed does.

use anyhow::{Context, Result};

/// Runs `f` on a pool of `threads` workers (`None`: one per core).
pub fn with_threads<R: Send>(threads: Option<usize>, f: impl FnOnce() -> R + Send) -> Result<R> {
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(t) = threads {
        anyhow::ensure!(t >= 1, "the thread count must be >= 1, got 0");
        builder = builder.num_threads(t);
    }
    let pool = builder.build().context("cannot start the worker threads")?;
    Ok(pool.install(f))
}
