//! Progress bars for long library jobs (builds, GPU tiles, planner statistics). The library
//! stays silent unless the application turns bars on ([`set_enabled`]; the `confmap` command
//! line does), so library code never reaches up into `cli` and embedders get no stray output.

use std::sync::atomic::{AtomicBool, Ordering};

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
    if !enabled() {
        return indicatif::ProgressBar::hidden();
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

#[cfg(test)]
mod tests {
    #[test]
    fn hidden_unless_enabled() {
        // Only this test touches the switch (the flag is process-wide).
        assert!(super::bar(10, "x").is_hidden());
    }
}
