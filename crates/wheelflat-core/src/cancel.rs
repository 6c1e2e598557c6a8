//! Cancellation of long parallel work (contact batches, contact tables).
//!
//! A [`Cancel`] token is shared by reference with every task of a parallel loop. Each task looks
//! at it before it starts its own work and, when it is set, returns [`Error::Interrupted`]
//! instead. Tasks already running finish (a task is one contact solve or one row of a table: a
//! few milliseconds), so a request to stop takes effect within one task per thread. Whoever
//! asks to stop (the Python bindings, on Ctrl-C) sets the token from another thread.

use crate::error::{Error, Result};
use std::sync::atomic::{AtomicBool, Ordering};

/// A flag that asks the parallel work sharing it to stop.
#[derive(Debug, Default)]
pub struct Cancel(AtomicBool);

impl Cancel {
    /// A token that has not been set.
    pub const fn new() -> Self {
        Cancel(AtomicBool::new(false))
    }

    /// Asks every task that looks at this token from now on to stop.
    pub fn set(&self) {
        self.0.store(true, Ordering::Relaxed);
    }

    /// Whether [`Cancel::set`] has been called.
    pub fn is_set(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }

    /// `Err(Error::Interrupted)` once the token is set, naming the work that stopped.
    pub fn check(&self, work: &str) -> Result<()> {
        if self.is_set() {
            Err(Error::Interrupted {
                work: work.to_string(),
            })
        } else {
            Ok(())
        }
    }
}

/// A token that is never set, for callers that do not cancel.
pub static NEVER: Cancel = Cancel::new();

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn check_fails_only_once_set() {
        let c = Cancel::new();
        assert!(c.check("x").is_ok());
        c.set();
        assert!(matches!(c.check("table"), Err(Error::Interrupted { work }) if work == "table"));
        assert!(NEVER.check("x").is_ok());
    }
}
