//! Stop requests: SIGINT (Ctrl-C), SIGTERM (a scheduler's kill) and SIGUSR1
//! (Slurm's warning before a time limit) all ask the runs in flight to stop at
//! the end of their current episode and checkpoint there. A second Ctrl-C
//! exits at once (status 130), leaving the runs at their last checkpoints.

use std::sync::atomic::{AtomicBool, AtomicI32, Ordering};

static STOP: AtomicBool = AtomicBool::new(false);
static LAST: AtomicI32 = AtomicI32::new(0);

extern "C" fn on_signal(signal: libc::c_int) {
    // Only atomics and _exit: what a signal handler may safely do.
    if signal == libc::SIGINT && STOP.load(Ordering::SeqCst) {
        // A second Ctrl-C: leave now, without the checkpoints of this episode.
        // SAFETY: _exit is async-signal-safe.
        unsafe { libc::_exit(130) };
    }
    LAST.store(signal, Ordering::SeqCst);
    STOP.store(true, Ordering::SeqCst);
}

/// Installs the handlers (idempotent; `main` calls it first thing, so a
/// request that comes early is heard). A request stays set for the rest of
/// the process: the command it stopped ends.
pub fn install() {
    for signal in [libc::SIGINT, libc::SIGTERM, libc::SIGUSR1] {
        // SAFETY: the handler only stores to atomics (async-signal-safe);
        // sigaction is given a zeroed, then filled, struct of its own type.
        unsafe {
            let mut action: libc::sigaction = std::mem::zeroed();
            action.sa_sigaction = on_signal as extern "C" fn(libc::c_int) as libc::sighandler_t;
            action.sa_flags = libc::SA_RESTART;
            libc::sigemptyset(&mut action.sa_mask);
            libc::sigaction(signal, &action, std::ptr::null_mut());
        }
    }
}

/// Restores the default SIGPIPE action (the process ends quietly), for the
/// commands that only print: `rlsweep plan … | head` stops at the pipe's end
/// instead of failing on the write. Commands that train keep Rust's default
/// (a failed write is an error, the runs are not killed).
pub fn quiet_on_closed_pipe() {
    // SAFETY: setting a signal's disposition to SIG_DFL has no preconditions.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

/// The flag the training loops poll at episode boundaries.
pub fn stop_flag() -> &'static AtomicBool {
    &STOP
}

/// Whether a stop was requested.
pub fn stop_requested() -> bool {
    STOP.load(Ordering::SeqCst)
}

/// Whether the last stop request was SIGUSR1 (a time-limit warning).
pub fn warned_of_time_limit() -> bool {
    LAST.load(Ordering::SeqCst) == libc::SIGUSR1
}
