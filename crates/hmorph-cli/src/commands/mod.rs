//! One module per subcommand.

/// `println!` that returns an error instead of panicking when stdout is gone.
macro_rules! out {
    ($($arg:tt)*) => {
        $crate::commands::write_line(format_args!($($arg)*))?
    };
}

pub mod check;
pub mod convert;
pub mod diagonals;
pub mod generate;
pub mod mesh;
pub mod quality;
pub mod table2;
pub mod tetmesh;

use crate::error::CliError;
use serde::Serialize;

/// Prints `value` as one line of JSON.
pub fn print_json<T: Serialize>(value: &T) -> Result<(), CliError> {
    let s = serde_json::to_string(value).map_err(|e| CliError::Output(e.to_string()))?;
    out!("{s}");
    Ok(())
}

/// Writes one line to stdout, turning a failure (a closed pipe, a full disk) into an error
/// rather than the panic of `println!`.
pub fn write_line(args: std::fmt::Arguments<'_>) -> Result<(), CliError> {
    use std::io::Write;
    let mut stdout = std::io::stdout().lock();
    stdout.write_fmt(args).and_then(|()| stdout.write_all(b"\n")).map_err(|e| CliError::Output(e.to_string()))
}
