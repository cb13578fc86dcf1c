//! Batches made ahead, on worker threads, while the current step trains.
//!
//! A training step here is two kinds of work: making the batch (rendering partial views of the
//! meshes, sampling points and grasps: plain Rust, one thread) and the network's forward and
//! backward pass (burn's flex backend, also one thread). Run one after the other, a step costs
//! their sum and a second core sits idle. [`Prefetched`] makes the batches of the coming steps
//! on `workers` threads, worker `w` taking steps `start + w`, `start + w + workers`, …, each at
//! most one batch ahead, and hands them to the training loop in step order:
//!
//! ```ignore
//! let make = |step| make_batch(sources, cfg, step);
//! std::thread::scope(|scope| {
//!     for (step, batch) in Prefetched::start(scope, run.start..cfg.steps, workers(), &make) {
//!         let batch = batch?;
//!         // … one optimiser step on `batch` …
//!     }
//!     Ok(run.finish())
//! })
//! ```
//!
//! Every trainer gets this loop from [`crate::run::Run::train`].
//!
//! Every trainer's batch depends only on its step number (its seed is mixed with the step), so a
//! run sees the same batches in the same order with any number of workers, and one that resumes
//! from a checkpoint sees the ones it would have seen.

use std::ops::Range;
use std::sync::mpsc::{self, Receiver};
use std::thread::Scope;

/// Batch-making threads: `TOGRASP_BATCH_WORKERS` when set (at least 1), else the machine's
/// available parallelism, at most 4.
pub fn workers() -> usize {
    std::env::var("TOGRASP_BATCH_WORKERS")
        .ok()
        .and_then(|v| v.trim().parse::<usize>().ok())
        .unwrap_or_else(|| {
            std::thread::available_parallelism()
                .map(|n| n.get())
                .unwrap_or(1)
                .min(4)
        })
        .max(1)
}

/// The batches of `steps`, in step order, made ahead by worker threads of a
/// [`std::thread::scope`]. Dropping it (the loop stopped early, say on an error) lets the
/// workers finish the batch in hand and quit, so the scope ends.
pub struct Prefetched<B> {
    queues: Vec<Receiver<anyhow::Result<B>>>,
    steps: Range<usize>,
    next: usize,
}

impl<B: Send> Prefetched<B> {
    /// Start `workers` threads (at least 1) on `scope` making `make(step)` for the steps of
    /// `steps`.
    pub fn start<'scope, 'env, M>(
        scope: &'scope Scope<'scope, 'env>,
        steps: Range<usize>,
        workers: usize,
        make: &'scope M,
    ) -> Self
    where
        B: 'scope,
        M: Fn(usize) -> anyhow::Result<B> + Sync,
    {
        let workers = workers.max(1);
        let queues = (0..workers)
            .map(|w| {
                // Capacity 0: a worker hands its batch over when the loop asks for it, then
                // makes its next while the loop trains: at most one batch ahead per worker.
                let (tx, rx) = mpsc::sync_channel::<anyhow::Result<B>>(0);
                let mine = steps.clone().skip(w).step_by(workers);
                scope.spawn(move || {
                    for step in mine {
                        let batch = make(step);
                        let failed = batch.is_err();
                        if tx.send(batch).is_err() || failed {
                            return;
                        }
                    }
                });
                rx
            })
            .collect();
        Self {
            queues,
            steps,
            next: 0,
        }
    }
}

impl<B> Iterator for Prefetched<B> {
    /// A step and its batch (or why it could not be made).
    type Item = (usize, anyhow::Result<B>);

    fn next(&mut self) -> Option<Self::Item> {
        let step = self.steps.clone().nth(self.next)?;
        let queue = &self.queues[self.next % self.queues.len()];
        self.next += 1;
        let batch = queue
            .recv()
            .unwrap_or_else(|_| Err(anyhow::anyhow!("the batch worker for step {step} stopped")));
        Some((step, batch))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    /// The steps a loop over `steps` trains on, stopping at the first error.
    fn run_loop(
        steps: Range<usize>,
        workers: usize,
        make: impl Fn(usize) -> anyhow::Result<usize> + Sync,
        stop_at: Option<usize>,
    ) -> (Vec<(usize, usize)>, anyhow::Result<()>) {
        let mut seen = Vec::new();
        let r = std::thread::scope(|scope| {
            for (step, batch) in Prefetched::start(scope, steps, workers, &make) {
                let batch = batch?;
                anyhow::ensure!(Some(step) != stop_at, "disk full at step {step}");
                seen.push((step, batch));
            }
            Ok(())
        });
        (seen, r)
    }

    #[test]
    fn batches_arrive_in_step_order_whatever_the_workers() {
        for workers in [0, 1, 2, 3, 8] {
            let (seen, r) = run_loop(
                5..17,
                workers,
                |step| {
                    // Later steps finish first, to shake the order.
                    std::thread::sleep(Duration::from_millis((20 - step as u64) / 4));
                    Ok(step * 10)
                },
                None,
            );
            r.expect("no error");
            let want: Vec<_> = (5..17).map(|s| (s, s * 10)).collect();
            assert_eq!(seen, want, "{workers} workers");
        }
    }

    #[test]
    fn an_error_stops_the_loop_and_is_returned() {
        let (seen, r) = run_loop(
            0..100,
            2,
            |step| {
                anyhow::ensure!(step != 7, "no view for step {step}");
                Ok(step)
            },
            None,
        );
        assert_eq!(
            r.expect_err("step 7 fails").to_string(),
            "no view for step 7"
        );
        assert_eq!(seen.len(), 7);
        let (seen, r) = run_loop(0..100, 3, Ok, Some(4));
        assert_eq!(
            r.expect_err("the loop fails").to_string(),
            "disk full at step 4"
        );
        assert_eq!(seen.len(), 4);
    }

    #[test]
    fn an_empty_range_trains_nothing() {
        let (seen, r) = run_loop(3..3, 2, Ok, None);
        r.expect("nothing to do");
        assert!(seen.is_empty());
    }
}
