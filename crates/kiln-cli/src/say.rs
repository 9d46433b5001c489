//! What kiln says besides its results, by the global `--quiet` and `--verbose` flags: info
//! lines (progress, what was chosen, what was written, what to run next) that `--quiet`
//! silences, detail lines (each step's time) that `--verbose` adds, and warnings and errors,
//! which always show. All of them go to stderr; stdout holds only results (`kiln info`'s
//! report, the help).

use std::sync::atomic::{AtomicU8, Ordering};
use std::time::Instant;

const QUIET: u8 = 0;
const NORMAL: u8 = 1;
const VERBOSE: u8 = 2;

static LEVEL: AtomicU8 = AtomicU8::new(NORMAL);

/// Sets what the process says, once, from the global flags.
pub fn set(quiet: bool, verbose: u8) {
    LEVEL.store(
        if quiet {
            QUIET
        } else if verbose > 0 {
            VERBOSE
        } else {
            NORMAL
        },
        Ordering::Relaxed,
    );
}

/// Whether info lines (and progress bars) are silenced.
pub fn quiet() -> bool {
    LEVEL.load(Ordering::Relaxed) == QUIET
}

/// Says an info line on stderr unless `--quiet`.
pub fn info_line(line: std::fmt::Arguments) {
    if LEVEL.load(Ordering::Relaxed) >= NORMAL {
        eprintln!("{line}");
    }
}

/// Says a detail line on stderr with `--verbose` only.
pub fn detail_line(line: std::fmt::Arguments) {
    if LEVEL.load(Ordering::Relaxed) >= VERBOSE {
        eprintln!("{line}");
    }
}

/// Runs `f` and, with `--verbose`, says how long it took as `kiln: time: WHAT S s`.
pub fn timed<T>(what: &str, f: impl FnOnce() -> T) -> T {
    let started = Instant::now();
    let result = f();
    detail_line(format_args!("kiln: time: {what} {:.3} s", started.elapsed().as_secs_f64()));
    result
}

/// `info!(...)`: an info line, as `eprintln!` formats it, unless `--quiet`.
macro_rules! info {
    ($($t:tt)*) => { $crate::say::info_line(format_args!($($t)*)) };
}

pub(crate) use info;
