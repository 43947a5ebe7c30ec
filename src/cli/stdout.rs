//! The one door to stdout (contract §3): a command's result, human or `--json`, is printed
//! through [`outln!`](crate::cli::outln), never `println!` (`tests/cli_stdout.rs` keeps it so).
//!
//! A closed stdout (`confmap inspect F --json | head -2`) ends the process quietly with exit 0,
//! as ripgrep and the coreutils do, after removing any live temporary output; any other write
//! error (a full disk behind `> file`) is exit 1 with a message.

use std::io::Write;

/// Write one line to stdout; see the module doc for what a failed write does.
pub fn line(args: std::fmt::Arguments<'_>) {
    let mut out = std::io::stdout().lock();
    let r = out.write_fmt(args).and_then(|()| out.write_all(b"\n"));
    if let Err(e) = r {
        drop(out);
        fail(e);
    }
}

/// Flush stdout at the end of a command (a pipe that closed after the last line).
pub fn flush() {
    if let Err(e) = std::io::stdout().lock().flush() {
        fail(e);
    }
}

fn fail(e: std::io::Error) -> ! {
    crate::output::remove_live_temporaries();
    if e.kind() == std::io::ErrorKind::BrokenPipe {
        std::process::exit(0);
    }
    eprintln!("error: cannot write to stdout: {e}");
    std::process::exit(1);
}

/// `outln!("…", args)`: one line of a command's result on stdout.
macro_rules! outln {
    () => {
        $crate::cli::stdout::line(format_args!(""))
    };
    ($($t:tt)*) => {
        $crate::cli::stdout::line(format_args!($($t)*))
    };
}
pub(crate) use outln;

/// A command's human report line: on stdout, unless `json` (then stdout holds only the JSON
/// object, and the line goes to stderr for logs).
pub fn report(json: bool, args: std::fmt::Arguments<'_>) {
    if json {
        eprintln!("{args}");
    } else {
        line(args);
    }
}

/// `reportln!(json, "…", args)`: see [`report`].
macro_rules! reportln {
    ($json:expr, $($t:tt)*) => {
        $crate::cli::stdout::report($json, format_args!($($t)*))
    };
}
pub(crate) use reportln;
