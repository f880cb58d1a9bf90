//! Printing a command's result: pretty JSON with `--json`, its text table otherwise.

use crate::failure::Failure;
use serde::Serialize;

/// Prints `value` as pretty JSON when `json`, else the text `text` makes; the error carries
/// exit code 1.
pub fn print_report<T: Serialize>(
    json: bool,
    value: &T,
    text: impl FnOnce(&T) -> String,
) -> Result<(), Failure> {
    if json {
        let s = serde_json::to_string_pretty(value).map_err(|e| Failure::runtime(e.to_string()))?;
        println!("{s}");
    } else {
        print!("{}", text(value));
    }
    Ok(())
}
