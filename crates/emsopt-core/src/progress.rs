//! How far long work has got (DP sweeps, shooting passes), for a caller that shows it. The
//! solvers call it a few hundred times a solve at most, from the calling thread; it does
//! no I/O itself. It is also how a caller stops long work: [`Progress::cancelled`].

/// Told about long work as it goes. Every method defaults to doing nothing.
pub trait Progress: Sync {
    /// Work named `what` starts with `total` units (0: not known in advance).
    fn start(&self, _what: &str, _total: u64) {}
    /// `n` more units are done.
    fn advance(&self, _n: u64) {}
    /// The work is done.
    fn finish(&self) {}
    /// Whether the caller wants the work stopped (Ctrl-C in Python, say): the solvers ask
    /// at every unit of work and end with [`crate::Error::Cancelled`].
    fn cancelled(&self) -> bool {
        false
    }
}

/// [`crate::Error::Cancelled`] when `progress` asks for a stop.
pub fn check(progress: &dyn Progress) -> crate::Result<()> {
    if progress.cancelled() {
        Err(crate::Error::Cancelled)
    } else {
        Ok(())
    }
}

/// Shows nothing.
#[derive(Clone, Copy, Debug, Default)]
pub struct Silent;

impl Progress for Silent {}
