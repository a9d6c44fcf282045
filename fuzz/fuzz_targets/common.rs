//! The property every fuzz target checks (the same as `tests/bad_input_parsers.rs`): a
//! parser returns Ok, or an error carrying a `ParseError` for the input's file at a
//! line:column inside the input. Anything else (a panic, a position-less error) aborts
//! the fuzzer with the input saved.
use photonlab::error::ParseError;
use std::path::Path;

pub fn check<T>(result: anyhow::Result<T>, file: &Path, input: &[u8]) -> Option<T> {
    let e = match result {
        Ok(v) => return Some(v),
        Err(e) => e,
    };
    let msg = format!("{e:#}");
    let Some(pe) = e.chain().find_map(|c| c.downcast_ref::<ParseError>()) else {
        panic!("error without a file position: {msg}");
    };
    assert_eq!(pe.file, file, "error names another file: {msg}");
    let text = String::from_utf8_lossy(input);
    let lines: Vec<&str> = text.split('\n').collect();
    assert!(pe.line >= 1 && pe.line <= lines.len(), "line outside the input: {msg}");
    let width = lines[pe.line - 1].chars().count();
    assert!(pe.column >= 1 && pe.column <= width + 2, "column outside the line: {msg}");
    None
}
