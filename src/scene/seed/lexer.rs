//! Lines of the seed dialect as tokens with positions (docs/seed_format.md: fields are separated by
//! spaces or tabs; `#` starts a comment; inside camera blocks commas and angle brackets
//! are separators too). Columns count characters, 1-based, like editors.
use std::path::Path;

use crate::error::ParseError;

/// A token of a line: its text and 1-based position (columns count characters).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Tok<'a> {
    pub text: &'a str,
    pub line: usize,
    pub col: usize,
}

impl Tok<'_> {
    /// Column just past the token, where a missing next field would have started.
    pub(crate) fn end_col(&self) -> usize {
        self.col + self.text.chars().count()
    }
}

/// Splits one line into tokens after removing a `#` comment. Fields are separated by
/// spaces or tabs; inside camera blocks (`camera_mode`) commas and angle brackets are
/// separators too and braces are tokens of their own.
pub(crate) fn tokenize<'a>(line: &'a str, line_no: usize, camera_mode: bool, out: &mut Vec<Tok<'a>>) {
    out.clear();
    let line = line.split('#').next().unwrap_or("");
    let is_sep = |c: char| c.is_whitespace() || (camera_mode && matches!(c, ',' | '<' | '>'));
    let mut start: Option<(usize, usize)> = None; // (byte, col)
    let mut col = 0;
    for (byte, c) in line.char_indices() {
        col += 1;
        let brace = camera_mode && matches!(c, '{' | '}');
        if is_sep(c) || brace {
            if let Some((b, cl)) = start.take() {
                out.push(Tok { text: &line[b..byte], line: line_no, col: cl });
            }
            if brace {
                out.push(Tok { text: &line[byte..byte + 1], line: line_no, col });
            }
        } else if start.is_none() {
            start = Some((byte, col));
        }
    }
    if let Some((b, cl)) = start {
        out.push(Tok { text: &line[b..], line: line_no, col: cl });
    }
}

/// Parses a finite `f32`, naming what it is for in the error.
pub(crate) fn number(file: &Path, t: &Tok, what: &str) -> Result<f32, ParseError> {
    match t.text.parse::<f32>() {
        Ok(x) if x.is_finite() => Ok(x),
        Ok(_) => Err(ParseError::new(file, t.line, t.col, format!("{what}: `{}` is not a finite number", t.text))),
        Err(_) => Err(ParseError::new(file, t.line, t.col, format!("{what}: expected a number, found `{}`", t.text))),
    }
}
