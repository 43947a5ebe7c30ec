//! Progress bars for long library jobs (builds, GPU tiles, planner statistics). The library
//! stays silent unless the application turns bars on ([`set_enabled`]; the `confmap` command
//! line does), so library code never reaches up into `cli` and embedders get no stray output.

use std::cell::RefCell;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

static ENABLED: AtomicBool = AtomicBool::new(false);

/// Turn progress bars on or off for the whole process.
pub fn set_enabled(on: bool) {
    ENABLED.store(on, Ordering::Relaxed);
}

/// Whether [`bar`] draws anything.
pub fn enabled() -> bool {
    ENABLED.load(Ordering::Relaxed)
}

/// A progress bar of `len` steps labelled `msg`, on stderr when enabled (indicatif also hides
/// it when stderr is not a terminal), else a hidden one that costs next to nothing.
pub fn bar(len: u64, msg: &str) -> indicatif::ProgressBar {
    let pb = make_bar(len, msg);
    TAP.with(|t| {
        if let Some(tap) = t.borrow().as_ref() {
            tap.0.lock().unwrap_or_else(|p| p.into_inner()).push(pb.clone());
        }
    });
    pb
}

fn make_bar(len: u64, msg: &str) -> indicatif::ProgressBar {
    if !enabled() {
        // Hidden, but it keeps its length and position for a [`Tap`].
        return indicatif::ProgressBar::with_draw_target(
            Some(len),
            indicatif::ProgressDrawTarget::hidden(),
        );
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
    #[test]
    fn hidden_unless_enabled() {
        // Only this test touches the switch (the flag is process-wide).
        assert!(super::bar(10, "x").is_hidden());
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
        std::thread::spawn(|| super::bar(1000, "other thread")).join().unwrap();
        assert_eq!(tap.totals(), (9, 15));
    }
}
