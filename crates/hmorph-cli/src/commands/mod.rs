//! One module per subcommand.

pub mod check;
pub mod convert;
pub mod generate;
pub mod quality;

use crate::error::CliError;
use serde::Serialize;

/// Prints `value` as one line of JSON.
pub fn print_json<T: Serialize>(value: &T) -> Result<(), CliError> {
    let s = serde_json::to_string(value).map_err(|e| CliError::Output(e.to_string()))?;
    println!("{s}");
    Ok(())
}
