//! Cooperative cancellation of a run: a flag that another thread sets (an embedder's
//! interrupt handler, e.g. the Python package's Ctrl-C watcher) and that the long loops
//! poll between rows and photon batches; the pipeline stops after the stage that saw it.
//!
//! The flag reaches the loops through the run's own worker threads: [`crate::run::execute`]
//! gives each thread of its rayon pool the run's [`Cancel`] when the thread starts, so the
//! row and batch loops need no extra argument and a loop outside a run (tests, benches)
//! is never cancelled. A poll is one thread-local read and a relaxed atomic load, once per
//! row or batch.
use std::cell::RefCell;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// A run's cancellation flag; clones share it. The default is a fresh, unset flag.
#[derive(Clone, Debug, Default)]
pub struct Cancel(Arc<AtomicBool>);

impl Cancel {
    /// Asks the run to stop at its next row or batch.
    pub fn cancel(&self) {
        self.0.store(true, Ordering::Relaxed);
    }

    pub fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}

/// The error a cancelled run returns (downcast an `anyhow::Error` to it to tell a
/// cancellation from a failure).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Cancelled;

impl std::fmt::Display for Cancelled {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("the run was cancelled")
    }
}

impl std::error::Error for Cancelled {}

thread_local! {
    static CURRENT: RefCell<Option<Cancel>> = const { RefCell::new(None) };
}

/// Makes `cancel` the flag that [`requested`] reads on this thread (a pool's start handler).
pub fn attach_to_thread(cancel: Cancel) {
    CURRENT.with(|c| *c.borrow_mut() = Some(cancel));
}

/// True once the run this thread works for was cancelled; false on a thread of no run.
pub fn requested() -> bool {
    CURRENT.with(|c| c.borrow().as_ref().is_some_and(Cancel::is_cancelled))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_threads_given_the_flag_see_it() {
        let cancel = Cancel::default();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .start_handler({
                let c = cancel.clone();
                move |_| attach_to_thread(c.clone())
            })
            .build()
            .unwrap();
        assert!(!pool.install(requested));
        cancel.cancel();
        assert!(pool.install(requested), "a pool thread sees the flag once it is set");
        let (a, b) = pool.join(requested, requested);
        assert!(a && b);
        assert!(!requested(), "a thread outside the run is never cancelled");
    }
}
