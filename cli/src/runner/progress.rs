//! A run's progress: a bar on a terminal, a labelled line every `--log-every` seconds in a
//! batch log (which run, how fast, when it ends).

use grains::World;
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// A progress bar on a terminal; otherwise a labelled line every `log_every()` seconds with the
/// rate and the time left (what a batch log needs: which run, how fast, when it ends).
pub struct Progress {
    bar: Option<ProgressBar>,
    start: Instant,
    last_log: std::cell::Cell<Instant>,
    total: u64,
    dt: f64,
    n_mobile: usize,
    label: String,
    /// False when a `ProgressHook` shows the progress instead.
    shown: bool,
}

/// Seconds between progress lines off a terminal: `--log-every`, one setting of the process
/// (set once by `main` before anything runs, like the thread pool), read by every run and
/// ensemble shard it starts. Presentation only: it never reaches a state.
static LOG_EVERY: AtomicU64 = AtomicU64::new(60);

/// Sets the seconds between progress lines off a terminal (`--log-every`, 1 to 86400).
pub fn set_log_every(seconds: u64) {
    LOG_EVERY.store(seconds.max(1), Ordering::Relaxed);
}

/// The seconds between progress lines off a terminal.
pub fn log_every() -> u64 {
    LOG_EVERY.load(Ordering::Relaxed)
}

/// "1h05m", "4m10s", "12s".
pub fn eta(seconds: f64) -> String {
    if !seconds.is_finite() || seconds < 0.0 {
        return "?".into();
    }
    let s = seconds.round() as u64;
    match (s / 3600, (s % 3600) / 60, s % 60) {
        (0, 0, sec) => format!("{sec}s"),
        (0, m, sec) => format!("{m}m{sec:02}s"),
        (h, m, _) => format!("{h}h{m:02}m"),
    }
}

impl Progress {
    pub fn new(total: u64, dt: f64, n_mobile: usize, label: String, shown: bool) -> Progress {
        let bar = (shown && std::io::stderr().is_terminal()).then(|| {
            let b = ProgressBar::new(total);
            b.set_style(
                ProgressStyle::with_template(
                    "{bar:30} {pos}/{len} steps  t = {msg}  [{elapsed} elapsed, ETA {eta}]",
                )
                .expect("valid template"),
            );
            b.enable_steady_tick(Duration::from_millis(250));
            b
        });
        Progress {
            bar,
            start: Instant::now(),
            last_log: std::cell::Cell::new(Instant::now()),
            total,
            dt,
            n_mobile,
            label,
            shown,
        }
    }

    pub fn update(&self, done: u64, world: &World) {
        let secs = self.start.elapsed().as_secs_f64().max(1e-9);
        let rate = done as f64 / secs;
        let msg = format!(
            "{:.3}  {:.0} steps/s  {:.3e} particle-steps/s",
            world.time(),
            rate,
            rate * self.n_mobile as f64
        );
        if let Some(b) = &self.bar {
            b.set_position(done);
            b.set_message(msg);
        } else if self.shown && self.last_log.get().elapsed().as_secs() >= log_every() {
            self.last_log.set(Instant::now());
            let left = self.total.saturating_sub(done) as f64 / rate;
            eprintln!(
                "{}: {:.1}% ({done}/{} steps), t = {msg}, sim time per wall s {:.3}, ETA {}",
                self.label,
                100.0 * done as f64 / self.total.max(1) as f64,
                self.total,
                done as f64 * self.dt / secs,
                eta(left)
            );
        }
    }

    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}
