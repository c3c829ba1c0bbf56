//! SIGINT (Ctrl-C) and SIGTERM (what a scheduler such as SLURM sends before it kills a job at
//! its time limit): the handler only records which signal came; the run loops read it between
//! steps, write a checkpoint, say where and how to resume, and exit with 128 + the signal's
//! number. A second signal while that happens ends the program at once (exit 1), as users of
//! Ctrl-C expect; what was written before it is intact (every write is atomic).

use signal_hook::consts::{SIGINT, SIGPIPE, SIGTERM};
use signal_hook::flag;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, OnceLock};

static RECEIVED: OnceLock<Arc<AtomicUsize>> = OnceLock::new();

/// Installs the handlers (once, at start-up).
pub fn install() {
    let which = RECEIVED.get_or_init(|| Arc::new(AtomicUsize::new(0)));
    let armed = Arc::new(AtomicBool::new(false));
    for signal in [SIGINT, SIGTERM] {
        // In this order on each signal: exit at once if one came before; note that one came;
        // record which.
        let installed = flag::register_conditional_shutdown(signal, 1, Arc::clone(&armed))
            .and_then(|_| flag::register(signal, Arc::clone(&armed)))
            .and_then(|_| flag::register_usize(signal, Arc::clone(which), signal as usize));
        if let Err(e) = installed {
            eprintln!(
                "warning: no handler for {} ({e}): it stops runs without a checkpoint",
                name(signal)
            );
        }
    }
}

/// A closed standard output (`grains ... | head`) ends the program as it ends any Unix
/// filter, by SIGPIPE, silently, instead of a panic in `println!` (Rust ignores SIGPIPE, so
/// the write would fail). Every file write is atomic, so nothing finished is lost.
pub fn end_on_closed_output() {
    if let Err(e) = flag::register_conditional_default(SIGPIPE, Arc::new(AtomicBool::new(true))) {
        eprintln!("warning: no handler for SIGPIPE ({e}): a closed output panics");
    }
}

/// The signal received, if any.
pub fn received() -> Option<i32> {
    RECEIVED
        .get()
        .map(|f| f.load(Ordering::Relaxed))
        .filter(|&s| s != 0)
        .map(|s| s as i32)
}

/// "SIGINT" / "SIGTERM".
pub fn name(signal: i32) -> &'static str {
    match signal {
        SIGINT => "SIGINT",
        SIGTERM => "SIGTERM",
        _ => "a signal",
    }
}
