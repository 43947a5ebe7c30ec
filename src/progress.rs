//! Progress for long library jobs (builds, GPU tiles, planner statistics, verification): the
//! library's one progress door. The library stays silent unless the application turns progress
//! on ([`set_enabled`]; the `confmap` command line does), so library code never reaches up into
//! `cli` and embedders get no stray output.
//!
//! On a terminal, stderr shows an indicatif bar. When stderr is not a terminal (CI, Slurm,
//! `nohup`, `2> log`) a bar would be invisible, so a plain line is printed instead, at most
//! every [`PLAIN_INTERVAL`] (10 s; `CONFMAP_PROGRESS_INTERVAL_S` overrides it):
//! `progress: reference 1200/1166400 (0.1 %), 310/s, eta 1h 02m`; a job that printed such
//! lines ends with one `done` line.

use std::cell::RefCell;
use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

static ENABLED: AtomicBool = AtomicBool::new(false);

/// How often a plain progress line is printed when stderr is not a terminal.
pub const PLAIN_INTERVAL: Duration = Duration::from_secs(10);

/// Environment override of [`PLAIN_INTERVAL`] in seconds (e.g. for a test or a chatty log).
pub const INTERVAL_ENV: &str = "CONFMAP_PROGRESS_INTERVAL_S";

/// Turn progress on or off for the whole process.
pub fn set_enabled(on: bool) {
    ENABLED.store(on, Ordering::Relaxed);
}

/// Whether [`bar`] shows anything.
pub fn enabled() -> bool {
    ENABLED.load(Ordering::Relaxed)
}

fn interval() -> Duration {
    interval_from_env().ok().flatten().unwrap_or(PLAIN_INTERVAL)
}

/// [`INTERVAL_ENV`]: 0.1 s to a day, strictly (see [`crate::env`]); `None` when unset.
pub fn interval_from_env() -> crate::error::Result<Option<Duration>> {
    crate::env::seconds(INTERVAL_ENV, 0.1, 86_400.0)
}

/// A progress bar of `len` steps labelled `msg` when enabled: drawn by indicatif on a terminal,
/// else reported by plain lines (module doc); a hidden bar that costs next to nothing when
/// disabled. Callers use it as any indicatif bar (`inc`, `finish_and_clear`, drop).
pub fn bar(len: u64, msg: &str) -> indicatif::ProgressBar {
    bar_if(true, len, msg)
}

/// [`bar`] where the caller's own switch says so (`BuildOptions::progress`, a bench's inner
/// builds), else a hidden bar only a [`Tap`] sees. Hiding a bar from [`bar`] afterwards is not
/// the same: off a terminal its plain lines would still be printed (`bench --suite gpu` printed
/// them for its clearance builds).
pub fn bar_if(show: bool, len: u64, msg: &str) -> indicatif::ProgressBar {
    let pb = if show {
        make_bar(len, msg)
    } else {
        hidden(len)
    };
    TAP.with(|t| {
        if let Some(tap) = t.borrow().as_ref() {
            tap.0
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .push(pb.clone());
        }
    });
    pb
}

fn make_bar(len: u64, msg: &str) -> indicatif::ProgressBar {
    if !enabled() {
        return hidden(len);
    }
    if !std::io::stderr().is_terminal() {
        // Hidden bars still count: a watcher thread reads the count and prints lines.
        let pb = indicatif::ProgressBar::hidden();
        pb.set_length(len);
        watch_plain(&pb, msg.to_string(), interval());
        return pb;
    }
    let pb = indicatif::ProgressBar::new(len);
    pb.set_style(
        indicatif::ProgressStyle::with_template(
            "{msg:>12} [{bar:40}] {pos}/{len} {elapsed_precise} eta {eta}",
        )
        .unwrap()
        .progress_chars("=> "),
    );
    pb.set_message(msg.to_string());
    pb
}

/// Steps for `bar` added up locally and passed on in batches of at least [`BATCH`] (and the
/// rest when dropped): each `inc` reads the clock, which cost the block stage 5 % of the
/// panda's time at 1° (leaf blocks of 16 configurations, one `inc` each).
pub struct Batched<'a> {
    bar: &'a indicatif::ProgressBar,
    pending: u64,
}

/// Steps a [`Batched`] holds back at most.
pub const BATCH: u64 = 1 << 16;

impl<'a> Batched<'a> {
    pub fn new(bar: &'a indicatif::ProgressBar) -> Self {
        Batched { bar, pending: 0 }
    }

    #[inline]
    pub fn inc(&mut self, n: u64) {
        self.pending += n;
        if self.pending >= BATCH {
            self.bar.inc(std::mem::take(&mut self.pending));
        }
    }
}

impl Drop for Batched<'_> {
    fn drop(&mut self) {
        if self.pending > 0 {
            self.bar.inc(self.pending);
        }
    }
}

/// Hidden, but it keeps its length and position for a [`Tap`].
fn hidden(len: u64) -> indicatif::ProgressBar {
    indicatif::ProgressBar::with_draw_target(Some(len), indicatif::ProgressDrawTarget::hidden())
}

/// Print a plain line for `pb` every `every` while it lives and is not finished. The thread holds
/// only a weak reference, so dropping the bar ends it within a fraction of a second.
fn watch_plain(pb: &indicatif::ProgressBar, msg: String, every: Duration) {
    let weak = pb.downgrade();
    let start = Instant::now();
    let _ = std::thread::Builder::new()
        .name("progress".into())
        .spawn(move || {
            let poll = every.min(Duration::from_millis(200));
            let mut next = start + every;
            let mut printed = false;
            loop {
                std::thread::sleep(poll);
                let Some(pb) = weak.upgrade() else { break };
                let (pos, len) = (pb.position(), pb.length().unwrap_or(0));
                if pb.is_finished() || (len > 0 && pos >= len) {
                    if printed {
                        eprintln!("{}", done_line(&msg, pos, start.elapsed()));
                    }
                    break;
                }
                if Instant::now() >= next {
                    eprintln!("{}", plain_line(&msg, pos, len, start.elapsed()));
                    printed = true;
                    next += every;
                }
            }
        });
}

/// `progress: MSG POS/LEN (P %), R/s, eta E`.
pub fn plain_line(msg: &str, pos: u64, len: u64, elapsed: Duration) -> String {
    let s = elapsed.as_secs_f64().max(1e-9);
    let rate = pos as f64 / s;
    let pct = if len > 0 {
        100.0 * pos as f64 / len as f64
    } else {
        0.0
    };
    let eta = if pos > 0 && len > pos {
        human_duration((len - pos) as f64 / rate)
    } else {
        "?".into()
    };
    format!(
        "progress: {msg} {pos}/{len} ({pct:.1} %), {}/s, eta {eta}",
        human_rate(rate)
    )
}

fn done_line(msg: &str, pos: u64, elapsed: Duration) -> String {
    format!(
        "progress: {msg} done, {pos} in {}",
        human_duration(elapsed.as_secs_f64())
    )
}

fn human_rate(r: f64) -> String {
    if r >= 100.0 {
        format!("{r:.0}")
    } else {
        format!("{r:.2}")
    }
}

/// `42 s`, `3m 05s`, `1h 02m`.
pub fn human_duration(s: f64) -> String {
    let t = s.max(0.0).round() as u64;
    if t < 60 {
        format!("{t} s")
    } else if t < 3600 {
        format!("{}m {:02}s", t / 60, t % 60)
    } else {
        format!("{}h {:02}m", t / 3600, (t % 3600) / 60)
    }
}

/// The bars [`bar`] made on one thread, for an embedder that reports progress its own way (the
/// Python module's `progress=` callback): install it on the thread that runs the work with
/// [`set_tap`], read [`Tap::totals`] from any thread.
#[derive(Clone, Debug, Default)]
pub struct Tap(Arc<Mutex<Vec<indicatif::ProgressBar>>>);

impl Tap {
    /// `(done, total)` summed over every bar made so far (each bar is one stage of the work, so
    /// `total` grows when a stage starts).
    pub fn totals(&self) -> (u64, u64) {
        let bars = self.0.lock().unwrap_or_else(|p| p.into_inner());
        bars.iter().fold((0, 0), |(d, t), b| {
            let len = b.length().unwrap_or(0);
            (d + b.position().min(len), t + len)
        })
    }
}

thread_local! {
    static TAP: RefCell<Option<Tap>> = const { RefCell::new(None) };
}

/// Hand the bars made on this thread from now on to `tap` (`None`: stop).
pub fn set_tap(tap: Option<Tap>) {
    TAP.with(|t| *t.borrow_mut() = tap);
}

#[cfg(test)]
mod tests {
    use std::time::Duration;

    #[test]
    fn hidden_unless_enabled() {
        // Only this test touches the switch (the flag is process-wide).
        assert!(super::bar(10, "x").is_hidden());
    }

    #[test]
    fn plain_lines_read_as_people_write() {
        let l = super::plain_line("reference", 1200, 1_166_400, Duration::from_secs(4));
        assert_eq!(
            l,
            "progress: reference 1200/1166400 (0.1 %), 300/s, eta 1h 04m"
        );
        assert_eq!(
            super::plain_line("x", 0, 10, Duration::from_secs(10)),
            "progress: x 0/10 (0.0 %), 0.00/s, eta ?"
        );
        assert_eq!(super::human_duration(185.0), "3m 05s");
        assert_eq!(super::human_duration(7.4), "7 s");
    }

    #[test]
    fn tap_sums_the_bars_of_its_thread() {
        let tap = super::Tap::default();
        super::set_tap(Some(tap.clone()));
        let a = super::bar(10, "a");
        a.inc(4);
        let b = super::bar(5, "b");
        b.inc(7); // past its length: counted as its length
        super::set_tap(None);
        let _c = super::bar(100, "not tapped");
        std::thread::spawn(|| super::bar(1000, "other thread"))
            .join()
            .unwrap();
        assert_eq!(tap.totals(), (9, 15));
    }
}
