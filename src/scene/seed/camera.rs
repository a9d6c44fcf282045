//! The seed dialect's camera blocks (docs/seed_format.md, "Scene"):
//! ```text
//! PerspectiveCamera {
//!   camera_position   < X, Y, Z >
//!   point_of_interest < X, Y, Z >
//!   up                < X, Y, Z >
//!   angle             DEGREES          # OrthographicCamera: size S
//! }
//! ```
//! Fields may come in any order and may share lines; commas and angle brackets are
//! optional separators. All fields are required: a camera silently built from defaults
//! would make a wrong picture that looks plausible.
use std::path::Path;

use glam::Vec3;

use super::{Tok, number, tokenize};
use crate::error::ParseError;
use crate::scene::desc::{CameraDesc, Projection};

/// Parses the block whose keyword is on `lines[start]` (0-based). Returns the camera and
/// the index of the first line after the closing `}`.
pub(super) fn parse_block(file: &Path, lines: &[&str], start: usize) -> Result<(CameraDesc, usize), ParseError> {
    // Gather the tokens from the keyword to the closing brace.
    let mut toks: Vec<Tok> = Vec::new();
    let mut line_toks = Vec::new();
    let mut close: Option<(Tok, usize)> = None;
    let mut i = start;
    'lines: while i < lines.len() {
        tokenize(lines[i], i + 1, true, &mut line_toks);
        for (k, t) in line_toks.iter().enumerate() {
            if t.text == "}" {
                if let Some(extra) = line_toks.get(k + 1) {
                    return Err(ParseError::new(file, extra.line, extra.col, format!("unexpected `{}` after the camera block's `}}`", extra.text)));
                }
                close = Some((*t, i + 1));
                break 'lines;
            }
            toks.push(*t);
        }
        i += 1;
    }
    let Some(&kw) = toks.first() else {
        return Err(ParseError::new(file, start + 1, 1, "expected a camera block"));
    };
    let perspective = match kw.text {
        "PerspectiveCamera" => true,
        "OrthographicCamera" => false,
        other => {
            return Err(ParseError::new(file, kw.line, kw.col, format!("unknown keyword `{other}`")));
        }
    };
    let Some((close, next)) = close else {
        let last = lines.len().max(1);
        let msg = format!("unterminated `{}` block: no closing `}}` before the end of the file (line {last})", kw.text);
        return Err(ParseError::new(file, kw.line, kw.col, msg));
    };
    match toks.get(1) {
        Some(t) if t.text == "{" => {}
        Some(t) => {
            return Err(ParseError::new(file, t.line, t.col, format!("expected `{{` after `{}`, found `{}`", kw.text, t.text)));
        }
        None => {
            return Err(ParseError::new(file, close.line, close.col, format!("expected `{{` after `{}`", kw.text)));
        }
    }

    let mut position = None;
    let mut look_at = None;
    let mut up = None;
    let mut extent = None; // angle or size
    let mut rest = &toks[2..];
    while let Some((key, tail)) = rest.split_first() {
        let (slot, n) = match (key.text, perspective) {
            ("camera_position", _) => (&mut position, 3),
            ("point_of_interest", _) => (&mut look_at, 3),
            ("up", _) => (&mut up, 3),
            ("angle", true) | ("size", false) => (&mut extent, 1),
            (other, _) => {
                let expected = if perspective { "angle" } else { "size" };
                let msg = format!("unknown `{}` field `{other}` (expected camera_position, point_of_interest, up, {expected})", kw.text);
                return Err(ParseError::new(file, key.line, key.col, msg));
            }
        };
        if slot.is_some() {
            return Err(ParseError::new(file, key.line, key.col, format!("camera field `{}` given twice", key.text)));
        }
        let mut v = [0.0f32; 3];
        for (k, x) in v.iter_mut().take(n).enumerate() {
            match tail.get(k) {
                Some(t) => *x = number(file, t, key.text)?,
                None => {
                    let msg = format!("`{}` needs {n} number(s) before the closing `}}`", key.text);
                    return Err(ParseError::new(file, close.line, close.col, msg));
                }
            }
        }
        // Later checks point at the field's first value.
        *slot = Some((Vec3::from_array(v), tail[0]));
        rest = &tail[n..];
    }

    let missing = |what: &str| ParseError::new(file, kw.line, kw.col, format!("`{}` block lacks `{what}`", kw.text));
    let (position, _) = position.ok_or_else(|| missing("camera_position"))?;
    let (look_at, look_tok) = look_at.ok_or_else(|| missing("point_of_interest"))?;
    let (up, up_tok) = up.ok_or_else(|| missing("up"))?;
    let (extent, extent_tok) = extent.ok_or_else(|| missing(if perspective { "angle" } else { "size" }))?;
    let extent = extent.x;

    let dir = look_at - position;
    if dir.length_squared() == 0.0 {
        return Err(ParseError::new(file, look_tok.line, look_tok.col, "point_of_interest equals camera_position"));
    }
    if dir.cross(up).length_squared() <= 1e-12 * dir.length_squared() * up.length_squared() {
        return Err(ParseError::new(file, up_tok.line, up_tok.col, "`up` is zero or parallel to the viewing direction"));
    }
    let projection = if perspective {
        if !(extent > 0.0 && extent < 180.0) {
            return Err(ParseError::new(file, extent_tok.line, extent_tok.col, format!("angle must be in (0, 180) degrees, found {extent}")));
        }
        Projection::Perspective { fov_deg: extent }
    } else {
        if extent <= 0.0 {
            return Err(ParseError::new(file, extent_tok.line, extent_tok.col, format!("size must be > 0, found {extent}")));
        }
        Projection::Orthographic { size: extent }
    };
    Ok((CameraDesc { position, look_at, up, projection }, next))
}
