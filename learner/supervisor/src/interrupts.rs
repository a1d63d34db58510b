//! SIGINT and SIGTERM counted: the first asks a run to stop, the second to skip what follows.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use signal_hook::consts::{SIGINT, SIGTERM};
use signal_hook::iterator::Signals;

/// The interrupts this process has received.
#[derive(Debug, Clone)]
pub struct Interrupts {
    count: Arc<AtomicUsize>,
}

impl Interrupts {
    /// Counts SIGINT and SIGTERM from now on; the first sets `stop` and calls `on_first`,
    /// each later one calls `on_again`.
    ///
    /// # Errors
    /// When the handlers cannot be installed.
    pub fn install(stop: Arc<AtomicBool>, on_first: fn(), on_again: fn()) -> std::io::Result<Self> {
        let mut signals = Signals::new([SIGINT, SIGTERM])?;
        let interrupts = Self::none();
        let count = Arc::clone(&interrupts.count);
        std::thread::Builder::new()
            .name("interrupts".into())
            .spawn(move || {
                for _ in signals.forever() {
                    let n = count.fetch_add(1, Ordering::SeqCst) + 1;
                    stop.store(true, Ordering::SeqCst);
                    if n == 1 { on_first() } else { on_again() }
                }
            })?;
        Ok(interrupts)
    }

    /// A count that no signal moves (for runs driven by their caller).
    pub fn none() -> Self {
        Self {
            count: Arc::new(AtomicUsize::new(0)),
        }
    }

    /// Interrupts so far.
    pub fn count(&self) -> usize {
        self.count.load(Ordering::SeqCst)
    }

    /// Whether a second interrupt came: skip what is left.
    pub fn abort(&self) -> bool {
        self.count() >= 2
    }
}
