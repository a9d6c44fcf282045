//! The trace file as Perfetto should show it: each slice named by what it is, its fields
//! as plain arguments, and the run's metadata at the top.
//!
//! tracing-chrome names a slice by its span's name (`stage`, `row`) and records every
//! field through `Debug`, so a `&str` field arrives quoted twice (`"\"photons\""`) and a
//! number as a string. Its `name_fn` hook could rename slices, but it only sees the span,
//! not its fields (they live in the layer's private extension), and it cannot change the
//! arguments; bevy's own spans (`system`, `schedule`) cannot be changed at their call
//! sites either. So the file is rewritten as it is written: tracing-chrome writes one
//! JSON entry per line (`[`, `{..},`, …, `{..}`, `]`), and [`TraceFile`] rewrites each
//! entry on the trace's own writer thread (which runs at idle priority; a few µs per
//! entry, against ~1–2 µs per span on the worker that records it), so the rendering
//! threads pay nothing for it.
use serde_json::{Map, Value};
use std::io::{self, Write};

/// Wraps the trace file: rewrites each entry ([`rewrite_entry`]) and puts `header`
/// (metadata events) first.
pub struct TraceFile<W: Write> {
    out: W,
    /// The bytes of the line being received.
    line: Vec<u8>,
    /// Metadata events not yet written (they go right after the opening `[`).
    header: Vec<Value>,
    seen_open: bool,
}

impl<W: Write> TraceFile<W> {
    pub fn new(out: W, header: Vec<Value>) -> TraceFile<W> {
        TraceFile { out, line: Vec::new(), header, seen_open: false }
    }

    /// Writes what is left (the closing `]`) and flushes. Called once, when the trace is
    /// complete.
    pub fn finish(&mut self) -> io::Result<()> {
        let rest = std::mem::take(&mut self.line);
        let text = String::from_utf8_lossy(&rest);
        if text.trim() == "]" {
            // No entry came: the header is the whole trace.
            let header = self.take_header(false);
            self.out.write_all(header.as_bytes())?;
        }
        self.out.write_all(&rest)?;
        self.out.flush()
    }

    /// The pending header entries as text, each followed by `,\n` (`more`: an entry
    /// follows) or joined by `,\n` and ended by `\n` (none follows).
    fn take_header(&mut self, more: bool) -> String {
        let entries: Vec<String> = std::mem::take(&mut self.header).iter().map(Value::to_string).collect();
        match (entries.is_empty(), more) {
            (true, _) => String::new(),
            (false, true) => entries.iter().map(|e| format!("{e},\n")).collect(),
            (false, false) => format!("{}\n", entries.join(",\n")),
        }
    }

    fn emit_line(&mut self) -> io::Result<()> {
        let raw = std::mem::take(&mut self.line);
        let text = String::from_utf8_lossy(&raw);
        let body = text.trim_end_matches('\n');
        if !self.seen_open && body.trim() == "[" {
            self.seen_open = true;
            return self.out.write_all(&raw);
        }
        if body.trim().is_empty() {
            // The blank line before `]` of a trace with no entry.
            return self.out.write_all(&raw);
        }
        let (entry, comma) = match body.strip_suffix(',') {
            Some(e) => (e, ","),
            None => (body, ""),
        };
        let rewritten = rewrite_entry(entry);
        let header = self.take_header(true);
        write!(self.out, "{header}{rewritten}{comma}\n")
    }
}

impl<W: Write> Write for TraceFile<W> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let mut rest = buf;
        while let Some(i) = rest.iter().position(|&b| b == b'\n') {
            self.line.extend_from_slice(&rest[..=i]);
            self.emit_line()?;
            rest = &rest[i + 1..];
        }
        self.line.extend_from_slice(rest);
        Ok(buf.len())
    }
    /// Flushes the complete lines (a partial one waits for its end).
    fn flush(&mut self) -> io::Result<()> {
        self.out.flush()
    }
}

/// One trace entry, rewritten (metadata entries, `M`, are left as they are): arguments
/// as plain values ([`plain`]); a slice (`B`/`E`)
/// named by [`slice_name`], with the span's own name kept as its category (`cat`), so
/// `stage`, `row` or `photon_chunk` slices can still be selected as a group. Text that is
/// not a JSON object is returned unchanged.
pub fn rewrite_entry(entry: &str) -> String {
    let Ok(Value::Object(mut e)) = serde_json::from_str::<Value>(entry) else { return entry.to_string() };
    if e.get("ph").and_then(Value::as_str) == Some("M") {
        // Thread names are tracing-chrome's own, not Debug text (an unnamed thread's
        // name is its number, and must stay a string).
        return entry.to_string();
    }
    if let Some(Value::Object(args)) = e.get_mut("args") {
        for v in args.values_mut() {
            if let Value::String(s) = v {
                *v = plain(s);
            }
        }
    }
    if matches!(e.get("ph").and_then(Value::as_str), Some("B" | "E")) {
        let kind = e.get("name").and_then(Value::as_str).unwrap_or("").to_string();
        let empty = Map::new();
        let args = e.get("args").and_then(Value::as_object).unwrap_or(&empty);
        let name = slice_name(&kind, args);
        e.insert("name".into(), Value::String(name));
        e.insert("cat".into(), Value::String(kind));
    }
    Value::Object(e).to_string()
}

/// A field as tracing-chrome wrote it (its `Debug` text) as a plain JSON value: a quoted
/// string loses its quotes (and escapes), an integer, float or boolean becomes one; any
/// other text (`Some(3)`, `StageLabel(Shade)`) stays as it is.
pub fn plain(s: &str) -> Value {
    if s.len() >= 2 && s.starts_with('"') && s.ends_with('"') {
        return serde_json::from_str::<String>(s).map_or_else(|_| Value::String(s[1..s.len() - 1].to_string()), Value::String);
    }
    if let Ok(i) = s.parse::<i64>() {
        return Value::from(i);
    }
    if let Ok(u) = s.parse::<u64>() {
        return Value::from(u);
    }
    if s.contains(['.', 'e']) && s.parse::<f64>().is_ok_and(f64::is_finite) {
        if let Ok(f) = s.parse::<f64>() {
            return Value::from(f);
        }
    }
    match s {
        "true" => Value::Bool(true),
        "false" => Value::Bool(false),
        _ => Value::String(s.to_string()),
    }
}

/// Fields that number a span among its kind (a row's `y`, a chunk's index, a pass).
const INDEX_FIELDS: [&str; 3] = ["y", "chunk", "pass"];
/// Fields that name what a span works on.
const LABEL_FIELDS: [&str; 3] = ["name", "map", "rule"];

/// The slice name of a span of kind `kind` (its tracing name) with `args`:
/// - `stage`: `photons: standard` (stage, then the variant(s) that ran in it);
/// - `run`: `run: <experiment>`;
/// - bevy's `system` and `system_commands`: the system's function, without its module
///   path (`cast_photons`, `cast_photons (commands)`); `schedule`: `schedule Photons`;
/// - anything numbered: `row 37`, `photon_chunk 12`, `sppm_pass 3`;
/// - anything labelled: `build_tree: global`, `merge: sum`;
/// - otherwise the kind itself.
pub fn slice_name(kind: &str, args: &Map<String, Value>) -> String {
    let text = |k: &str| args.get(k).map(|v| v.as_str().map_or_else(|| v.to_string(), str::to_string));
    match kind {
        "stage" => match (text("name"), text("system")) {
            (Some(n), Some(s)) => format!("{n}: {s}"),
            (Some(n), None) => n,
            _ => kind.to_string(),
        },
        "run" => text("experiment").map_or_else(|| kind.to_string(), |e| format!("run: {e}")),
        "system" | "system_commands" | "check_conditions" => {
            let Some(n) = text("name") else { return kind.to_string() };
            let short = function_name(&n);
            match kind {
                "system" => short,
                "system_commands" => format!("{short} (commands)"),
                _ => format!("{short} (conditions)"),
            }
        }
        "schedule" => text("name").map_or_else(|| kind.to_string(), |n| format!("schedule {}", n.trim_start_matches("StageLabel(").trim_end_matches(')'))),
        _ => {
            if let Some(i) = INDEX_FIELDS.iter().find_map(|k| text(k)) {
                format!("{kind} {i}")
            } else if let Some(l) = LABEL_FIELDS.iter().find_map(|k| text(k)) {
                format!("{kind}: {l}")
            } else {
                kind.to_string()
            }
        }
    }
}

/// The last path segment of a Rust function's type name, generic arguments dropped:
/// `photonlab::systems::photons::standard::cast<T>` → `cast`.
fn function_name(path: &str) -> String {
    let base = path.split('<').next().unwrap_or(path);
    base.rsplit("::").next().unwrap_or(base).to_string()
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn args(v: Value) -> Map<String, Value> {
        v.as_object().cloned().unwrap_or_default()
    }

    #[test]
    fn fields_lose_their_debug_quotes_and_numbers_become_numbers() {
        assert_eq!(plain("\"photons\""), json!("photons"));
        assert_eq!(plain("\"a \\\"b\\\"\""), json!("a \"b\""));
        assert_eq!(plain("37"), json!(37));
        assert_eq!(plain("-2"), json!(-2));
        assert_eq!(plain("18446744073709551615"), json!(u64::MAX));
        assert_eq!(plain("0.25"), json!(0.25));
        assert_eq!(plain("true"), json!(true));
        assert_eq!(plain("StageLabel(Shade)"), json!("StageLabel(Shade)"));
        assert_eq!(plain("Some(3)"), json!("Some(3)"));
        assert_eq!(plain("inf"), json!("inf"));
        assert_eq!(plain("photons"), json!("photons"), "a Display-recorded string stays as it is");
    }

    #[test]
    fn slices_are_named_by_what_they_are() {
        assert_eq!(slice_name("stage", &args(json!({"name": "photons", "system": "standard"}))), "photons: standard");
        assert_eq!(slice_name("stage", &args(json!({"name": "load"}))), "load");
        assert_eq!(slice_name("row", &args(json!({"stage": "shade", "y": 37}))), "row 37");
        assert_eq!(slice_name("photon_chunk", &args(json!({"map": "global", "chunk": 12}))), "photon_chunk 12");
        assert_eq!(slice_name("build_tree", &args(json!({"map": "caustic", "photons": 10}))), "build_tree: caustic");
        assert_eq!(slice_name("run", &args(json!({"experiment": "default"}))), "run: default");
        assert_eq!(slice_name("system", &args(json!({"name": "photonlab::systems::shade::final_gather::shade<X>"}))), "shade");
        assert_eq!(slice_name("system_commands", &args(json!({"name": "a::b::spawn"}))), "spawn (commands)");
        assert_eq!(slice_name("schedule", &args(json!({"name": "StageLabel(Photons)"}))), "schedule Photons");
        assert_eq!(slice_name("write_outputs", &Map::new()), "write_outputs");
    }

    #[test]
    fn entries_are_rewritten_and_the_header_comes_first() {
        let mut f = TraceFile::new(Vec::new(), vec![json!({"ph": "M", "pid": 1, "name": "process_name", "args": {"name": "photonlab: x"}})]);
        // As tracing-chrome writes it, split at arbitrary points.
        let stream = "[\n{\"ph\":\"B\",\"pid\":1,\"ts\":1.5,\"name\":\"stage\",\"cat\":\"photonlab::ecs::pipeline\",\"tid\":0,\"args\":{\"name\":\"\\\"shade\\\"\",\"system\":\"\\\"path\\\"\"}},\n{\"ph\":\"E\",\"pid\":1,\"ts\":2.5,\"name\":\"stage\",\"tid\":0,\"args\":{\"name\":\"\\\"shade\\\"\",\"system\":\"\\\"path\\\"\"}}\n]";
        for part in stream.as_bytes().chunks(7) {
            f.write_all(part).unwrap();
        }
        f.finish().unwrap();
        let out: Value = serde_json::from_slice(&f.out).unwrap();
        let events = out.as_array().unwrap();
        assert_eq!(events.len(), 3);
        assert_eq!(events[0]["name"], "process_name");
        assert_eq!(events[1]["name"], "shade: path");
        assert_eq!(events[1]["cat"], "stage");
        assert_eq!(events[1]["args"]["name"], "shade");
        assert_eq!(events[1]["ts"], 1.5);
        assert_eq!(events[2]["name"], "shade: path");

        // A trace with no entry is the header alone, and still valid JSON.
        let mut f = TraceFile::new(Vec::new(), vec![json!({"ph": "M", "name": "process_name"})]);
        f.write_all(b"[\n").unwrap();
        f.write_all(b"\n]").unwrap();
        f.finish().unwrap();
        let out: Value = serde_json::from_slice(&f.out).unwrap();
        assert_eq!(out.as_array().unwrap().len(), 1);
        // Text that is not JSON passes through, and so do thread names.
        assert_eq!(rewrite_entry("not json"), "not json");
        let name = r#"{"ph":"M","name":"thread_name","tid":3,"args":{"name":"3"}}"#;
        assert_eq!(rewrite_entry(name), name);
    }
}
