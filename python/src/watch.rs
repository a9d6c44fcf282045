//! Ctrl-C during a render. Python runs its signal handlers (KeyboardInterrupt for SIGINT,
//! also what a notebook's "interrupt kernel" sends) only when the interpreter gets control,
//! which native code holding a thread never gives it. So the run goes to a thread of its
//! own, and the calling thread waits for it with the GIL released, taking the GIL back
//! every [`POLL`] to call `check_signals`; on an exception it sets the run's
//! [`Cancel`] flag, which the pipeline polls between rows and photon batches, waits for
//! the run to stop, and raises the exception.
use photonlab::ecs::Cancel;
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use std::sync::mpsc;
use std::time::Duration;

/// How often the waiting thread looks for a signal: well under the ~100 ms a person
/// notices, and a negligible cost (one GIL round trip).
const POLL: Duration = Duration::from_millis(50);

/// Runs `job` with the GIL released, interruptible by Python signals through `cancel`.
pub fn run_interruptible<T, F>(py: Python<'_>, cancel: &Cancel, job: F) -> PyResult<T>
where
    T: Send + 'static,
    F: FnOnce() -> T + Send + 'static,
{
    let (done_tx, done_rx) = mpsc::channel::<()>();
    let handle = std::thread::Builder::new()
        .name("photonlab-run".into())
        .spawn(move || {
            let out = job();
            let _ = done_tx.send(());
            out
        })
        .map_err(|e| PyRuntimeError::new_err(format!("starting the run's thread: {e}")))?;
    let mut done_rx = done_rx;
    loop {
        // The receiver goes into the GIL-free closure and comes back (it is `Send`, not
        // `Sync`). `Disconnected` means the thread ended without sending: it panicked.
        let (waited, rx) = py.detach(move || (done_rx.recv_timeout(POLL), done_rx));
        done_rx = rx;
        if !matches!(waited, Err(mpsc::RecvTimeoutError::Timeout)) {
            break;
        }
        if let Err(signal) = py.check_signals() {
            cancel.cancel();
            let _ = py.detach(|| handle.join());
            return Err(signal);
        }
    }
    py.detach(|| handle.join()).map_err(|panic| {
        let what = panic.downcast_ref::<String>().map(String::as_str).or_else(|| panic.downcast_ref::<&str>().copied()).unwrap_or("no message");
        PyRuntimeError::new_err(format!("the run panicked: {what}"))
    })
}
