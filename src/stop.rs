//! A process-wide stop request (Ctrl-C in an embedding program): a repose run in progress ends
//! at its next check with an error saying it was stopped, and so do the runs started after it
//! until the request is withdrawn.

use std::sync::atomic::{AtomicBool, Ordering};

/// Whether a stop was requested.
static STOP: AtomicBool = AtomicBool::new(false);

/// Ask every run in progress to stop at its next check.
pub fn request() {
    STOP.store(true, Ordering::SeqCst);
}

/// Withdraw the stop request (runs started from now on run to the end).
pub fn withdraw() {
    STOP.store(false, Ordering::SeqCst);
}

/// Whether a stop was requested.
pub fn requested() -> bool {
    STOP.load(Ordering::SeqCst)
}

/// An error when a stop was requested: `what` stopped at simulated time `time` (s).
pub fn check(what: &str, time: f64) -> crate::Result<()> {
    stopped_if(requested(), what, time)
}

/// The error of a run `what` stopped at `time` (s) when `stop` is set.
fn stopped_if(stop: bool, what: &str, time: f64) -> crate::Result<()> {
    match stop {
        true => Err(crate::Error::invalid(format!(
            "{what} stopped on request at t = {time:.4} s"
        ))),
        false => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // The process-wide flag is left alone here: other tests run repose runs at the same time.
    #[test]
    fn a_request_names_the_run_and_its_time() {
        assert!(stopped_if(false, "run", 0.0).is_ok());
        let e = stopped_if(true, "repose run", 0.25)
            .unwrap_err()
            .to_string();
        assert_eq!(e, "repose run stopped on request at t = 0.2500 s");
    }
}
