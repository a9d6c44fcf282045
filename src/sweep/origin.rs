//! Where a run's scene path was written, so that a scene that does not load is reported
//! at that place of the experiment file as well as at the loader's own line:
//!
//! ```text
//! error: exp.ron:2:5: scene `junk.obj`: junk.obj:1:1: not a scene: no vertex, face or shape found
//! ```
//!
//! The path comes from the last of: a sweep run's own `"scene=..."` override (or the
//! `scene` axis of its grid), a command-line flag (`--set scene=...`), the experiment
//! file's `scene` field (the order they are applied in).
use super::overridden::CommandLineOverride;
use crate::error::ParseError;
use std::path::Path;

fn sets_scene(assignment: &str) -> bool {
    assignment.split_once('=').is_some_and(|(p, _)| p.trim() == "scene")
}

/// Wraps `err`, the error of loading the scene `scene` of a run with overrides `run_set`
/// planned from `experiment_file`, in the place the scene's path was written.
pub fn scene_error(err: anyhow::Error, scene: &Path, experiment_file: &Path, run_set: &[String], command_line: &[CommandLineOverride]) -> anyhow::Error {
    let what = format!("scene `{}`", scene.display());
    // Unreadable now (moved since it was parsed): the loader's message alone.
    let text = std::fs::read_to_string(experiment_file).unwrap_or_default();
    let at = |offset: usize| {
        let (line, col) = crate::experiment::line_col(&text, offset);
        ParseError::new(experiment_file, line, col, what.clone())
    };
    if let Some(s) = run_set.iter().rev().find(|s| sets_scene(s)) {
        // A run's `set` entry as written, else the grid axis `("scene", [...])`.
        let offset = text.find(&format!("\"{s}\"")).or_else(|| text.find("\"scene\""));
        return match offset {
            Some(o) => err.context(at(o)),
            None => err.context(format!("sweep override {s}: {what}")),
        };
    }
    if let Some(c) = command_line.iter().rev().find(|c| sets_scene(&c.assignment)) {
        return err.context(format!("{}: {what}", c.flag));
    }
    match crate::experiment::field_position(&text, "scene") {
        Some((line, col)) => err.context(ParseError::new(experiment_file, line, col, what)),
        None => err,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_error_points_at_where_the_path_was_written() {
        let dir = std::env::temp_dir().join(format!("photonlab-origin-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("e.ron");
        std::fs::write(&file, "(\n  // the scene\n  scene: \"a.obj\",\n  sweep: (runs: [(set: [\"scene=b.obj\"])], grid: [(\"scene\", [\"c.obj\"])]),\n)\n")
            .unwrap();
        let load = || anyhow::Error::new(ParseError::new("junk.obj", 1, 1, "not a scene"));
        let msg = |e: anyhow::Error| format!("{e:#}");
        let f = file.display();
        assert_eq!(msg(scene_error(load(), Path::new("a.obj"), &file, &[], &[])), format!("{f}:3:3: scene `a.obj`: junk.obj:1:1: not a scene"));
        assert!(msg(scene_error(load(), Path::new("b.obj"), &file, &["scene=b.obj".into()], &[])).starts_with(&format!("{f}:4:25: scene `b.obj`")));
        assert!(msg(scene_error(load(), Path::new("c.obj"), &file, &["scene=c.obj".into()], &[])).starts_with(&format!("{f}:4:51: scene `c.obj`")));
        let flag = CommandLineOverride { flag: "--set scene=d.obj".into(), assignment: "scene=d.obj".into() };
        assert_eq!(msg(scene_error(load(), Path::new("d.obj"), &file, &[], &[flag])), "--set scene=d.obj: scene `d.obj`: junk.obj:1:1: not a scene");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
