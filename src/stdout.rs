//! Printing to standard output without a panic: `println!` panics when stdout cannot be written
//! (`barflow model M > /dev/full`). [`outln!`](crate::outln) and [`out!`](crate::out) write
//! instead, and a failed write ends the process with one line on stderr and exit code 2, as a
//! bad output path does. A closed pipe (`| head`) still ends it quietly through SIGPIPE (`main`).
//! `eprintln!` panics the same way on a full stderr (`2>/dev/full`); [`errln!`](crate::errln)
//! drops a message stderr cannot take instead, and the exit code still says how the command ended.

use std::io::Write;

/// Write `args` to stdout; on failure, report it and exit with code 2. Stdout is line-buffered,
/// so a line fails at its own `outln!`, before whatever the command does next.
pub fn write_or_exit(args: std::fmt::Arguments<'_>) {
    let mut out = std::io::stdout().lock();
    if let Err(e) = out.write_fmt(args) {
        // Not eprintln!, which would panic if stderr is gone too.
        let _ = writeln!(std::io::stderr(), "error: cannot write to standard output: {e}");
        std::process::exit(2);
    }
}

/// `println!` that exits with a message, not a panic, when stdout cannot be written.
#[macro_export]
macro_rules! outln {
    () => { $crate::stdout::write_or_exit(format_args!("\n")) };
    ($($arg:tt)*) => { $crate::stdout::write_or_exit(format_args!("{}\n", format_args!($($arg)*))) };
}

/// `print!` that exits with a message, not a panic, when stdout cannot be written.
#[macro_export]
macro_rules! out {
    ($($arg:tt)*) => { $crate::stdout::write_or_exit(format_args!($($arg)*)) };
}

/// Write `args` to stderr; a message stderr cannot take has nowhere else to go, so it is dropped.
pub fn write_err(args: std::fmt::Arguments<'_>) {
    let _ = std::io::stderr().lock().write_fmt(args);
}

/// `eprintln!` that drops the message, not panics, when stderr cannot be written.
#[macro_export]
macro_rules! errln {
    ($($arg:tt)*) => { $crate::stdout::write_err(format_args!("{}\n", format_args!($($arg)*))) };
}
