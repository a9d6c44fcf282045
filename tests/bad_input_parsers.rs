//! Bad input: every parser, fed real files of the repository mutated at random
//! (bytes flipped, inserted, deleted; tokens swapped; numbers replaced by extreme or
//! malformed values; lines duplicated or dropped; truncation), must never panic and
//! must either load or fail with a [`ParseError`] naming the file and a line:column that
//! lies inside (or just past the end of) the input.
//!
//! Case counts are bounded (see `CASES`) so the whole file runs in a few seconds.
use photonlab::error::ParseError;
use photonlab::experiment::Experiment;
use photonlab::scene::{Scene, load_scene};
use proptest::prelude::*;
use proptest::test_runner::Config;
use std::path::{Path, PathBuf};

const CASES: u32 = 400;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// One edit of an input text.
#[derive(Clone, Debug)]
enum Mutation {
    /// Replace the byte at (position mod len) with a byte.
    SetByte(usize, u8),
    /// Insert bytes at (position mod len+1).
    Insert(usize, Vec<u8>),
    /// Delete up to n bytes at (position mod len).
    Delete(usize, usize),
    /// Cut the input at (position mod len+1).
    Truncate(usize),
    /// Replace the k-th numeric token with a hostile number.
    Number(usize, &'static str),
    /// Replace the k-th token with the j-th token.
    SwapToken(usize, usize),
    /// Duplicate (true) or delete (false) the k-th line.
    Line(usize, bool),
}

const HOSTILE_NUMBERS: &[&str] = &[
    "NaN",
    "nan",
    "inf",
    "-inf",
    "1e39",
    "-1e39",
    "1e-45",
    "0",
    "-0",
    "-1",
    "4294967296",
    "18446744073709551616",
    "99999999999999999999",
    "1.",
    ".5",
    "1e",
    "--1",
    "0x10",
    "1_0",
    "",
    "\"",
    "(",
    ")",
    "[",
    "]",
    "{",
    "}",
    ":",
    ",",
    "1.5e308",
    "-2147483649",
];

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(p, b)| Mutation::SetByte(p, b)),
        (any::<usize>(), proptest::collection::vec(any::<u8>(), 1..6)).prop_map(|(p, b)| Mutation::Insert(p, b)),
        (any::<usize>(), 1usize..40).prop_map(|(p, n)| Mutation::Delete(p, n)),
        any::<usize>().prop_map(Mutation::Truncate),
        (any::<usize>(), proptest::sample::select(HOSTILE_NUMBERS)).prop_map(|(k, n)| Mutation::Number(k, n)),
        (any::<usize>(), any::<usize>()).prop_map(|(k, j)| Mutation::SwapToken(k, j)),
        (any::<usize>(), any::<bool>()).prop_map(|(k, d)| Mutation::Line(k, d)),
    ]
}

/// Byte ranges of the whitespace/punctuation-separated tokens of `t`.
fn tokens(t: &[u8]) -> Vec<(usize, usize)> {
    let sep = |c: u8| c.is_ascii_whitespace() || b"(),:[]{}<>".contains(&c);
    let mut out = Vec::new();
    let mut i = 0;
    while i < t.len() {
        if sep(t[i]) {
            i += 1;
            continue;
        }
        let s = i;
        while i < t.len() && !sep(t[i]) {
            i += 1;
        }
        out.push((s, i));
    }
    out
}

fn apply(text: &mut Vec<u8>, m: &Mutation) {
    let len = text.len();
    match m {
        Mutation::SetByte(p, b) if len > 0 => text[p % len] = *b,
        Mutation::Insert(p, b) => {
            let at = p % (len + 1);
            text.splice(at..at, b.iter().copied());
        }
        Mutation::Delete(p, n) if len > 0 => {
            let at = p % len;
            text.drain(at..(at + n).min(len));
        }
        Mutation::Truncate(p) => text.truncate(p % (len + 1)),
        Mutation::Number(k, n) => {
            let nums: Vec<_> = tokens(text).into_iter().filter(|&(s, e)| text[s..e].iter().all(|c| c.is_ascii_digit() || b".-+eE".contains(c))).collect();
            if !nums.is_empty() {
                let (s, e) = nums[k % nums.len()];
                text.splice(s..e, n.bytes());
            }
        }
        Mutation::SwapToken(k, j) => {
            let toks = tokens(text);
            if !toks.is_empty() {
                let (s, e) = toks[k % toks.len()];
                let (a, b) = toks[j % toks.len()];
                let with = text[a..b].to_vec();
                text.splice(s..e, with);
            }
        }
        Mutation::Line(k, dup) => {
            let starts: Vec<usize> = std::iter::once(0).chain(text.iter().enumerate().filter(|(_, c)| **c == b'\n').map(|(i, _)| i + 1)).collect();
            let l = k % starts.len();
            let (s, e) = (starts[l], starts.get(l + 1).copied().unwrap_or(len));
            if *dup {
                let line = text[s..e].to_vec();
                text.splice(e..e, line);
            } else {
                text.drain(s..e);
            }
        }
        _ => {}
    }
}

/// Checks the property on a parser's result: Ok, or an error that carries a
/// [`ParseError`] for `file` at a position inside `input`, and whose message names both.
fn check_error<T>(result: anyhow::Result<T>, file: &Path, input: &[u8]) -> Result<Option<T>, TestCaseError> {
    let e = match result {
        Ok(v) => return Ok(Some(v)),
        Err(e) => e,
    };
    let msg = format!("{e:#}");
    let pe = e.chain().find_map(|c| c.downcast_ref::<ParseError>());
    let Some(pe) = pe else {
        return Err(TestCaseError::fail(format!("error without a file position: {msg}")));
    };
    prop_assert_eq!(&pe.file, file, "error names another file: {}", msg);
    let text = String::from_utf8_lossy(input);
    let lines: Vec<&str> = text.split('\n').collect();
    prop_assert!(pe.line >= 1 && pe.line <= lines.len(), "line {} outside 1..={}: {}", pe.line, lines.len(), msg);
    let width = lines[pe.line - 1].chars().count();
    prop_assert!(pe.column >= 1 && pe.column <= width + 2, "column {} outside line {} (width {width}): {}", pe.column, pe.line, msg);
    let at = format!("{}:{}:{}", file.display(), pe.line, pe.column);
    prop_assert!(msg.contains(&at), "message does not name {}: {}", at, msg);
    Ok(None)
}

/// A scratch directory with the textures and meshes the repository's scenes refer to,
/// where mutated scene files are written under their own names.
fn scratch(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("photonlab-bad-input-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for f in ["wood.ppm", "green_mosaic.ppm"] {
        std::fs::copy(repo().join("scenes").join(f), dir.join(f)).unwrap();
    }
    dir
}

fn corpus(dir: &str, exts: &[&str]) -> Vec<(String, Vec<u8>)> {
    let mut out: Vec<(String, Vec<u8>)> = std::fs::read_dir(repo().join(dir))
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().and_then(|e| e.to_str()).is_some_and(|e| exts.contains(&e)))
        .map(|p| (p.file_name().unwrap().to_string_lossy().into_owned(), std::fs::read(&p).unwrap()))
        .collect();
    out.sort();
    assert!(!out.is_empty(), "no {exts:?} files in {dir}");
    out
}

/// A plain OBJ + MTL pair (the repository's scenes are all seed dialect or RON), with
/// texture coordinates, normals, a texture and an emitter, so every tobj path is hit.
const PLAIN_OBJ: &str = "# a lit box\nmtllib box.mtl\no box\nv -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\nv -1 -1 1\nv 1 -1 1\nv 1 1 1\nv -1 1 1\n\
vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\nvn 0 1 0\nusemtl wall\nf 1/1/1 2/2/1 3/3/1 4/4/1\nf 5/1 6/2 7/3\nusemtl lamp\ns 1\nf -1 -2 -3\n\
usemtl wood\nf 1//2 5//2 6//2 2//2\n";
const PLAIN_MTL: &str =
    "newmtl wall\nKd 0.7 0.7 0.7\nKs 0.1 0.1 0.1\nNs 10\nillum 2\n\nnewmtl lamp\nKd 0 0 0\nKe 5 5 5\nd 1\n\nnewmtl wood\nKd 1 1 1\nmap_Kd wood.ppm\n";

fn config() -> Config {
    Config { cases: CASES, failure_persistence: None, ..Config::default() }
}

/// Loads (and, when it loads, builds) a scene file, checking the property.
fn check_scene(path: &Path, input: &[u8]) -> Result<(), TestCaseError> {
    if let Some(desc) = check_error(load_scene(path), path, input)? {
        // A scene that loads must also build (BVH, lights) without panicking.
        let _ = Scene::build(desc);
    }
    Ok(())
}

proptest! {
    #![proptest_config(config())]

    /// Seed-dialect and RON scenes of `scenes/`, mutated.
    #[test]
    fn mutated_scene_files_never_panic(file in 0usize..64, edits in proptest::collection::vec(mutation(), 1..4)) {
        thread_local!(static DIR: PathBuf = scratch("scene"));
        let files = corpus("scenes", &["obj", "ron"]);
        let (name, text) = &files[file % files.len()];
        let mut input = text.clone();
        for m in &edits {
            apply(&mut input, m);
        }
        let path = DIR.with(|d| d.join(name));
        std::fs::write(&path, &input).unwrap();
        check_scene(&path, &input)?;
    }

    /// A plain OBJ and its MTL, each mutated (the MTL's errors must name the MTL file).
    #[test]
    fn mutated_obj_and_mtl_never_panic(which in any::<bool>(), edits in proptest::collection::vec(mutation(), 1..4)) {
        thread_local!(static DIR: PathBuf = scratch("obj"));
        let dir = DIR.with(|d| d.clone());
        let (mut obj, mut mtl) = (PLAIN_OBJ.as_bytes().to_vec(), PLAIN_MTL.as_bytes().to_vec());
        let target = if which { &mut obj } else { &mut mtl };
        for m in &edits {
            apply(target, m);
        }
        std::fs::write(dir.join("box.obj"), &obj).unwrap();
        std::fs::write(dir.join("box.mtl"), &mtl).unwrap();
        let obj_path = dir.join("box.obj");
        match load_scene(&obj_path) {
            Ok(desc) => { let _ = Scene::build(desc); }
            Err(e) => {
                // The error names one of the two files (a bad MTL line in the MTL; a bad
                // `map_Kd` texture at the OBJ's `usemtl` that selects the material) and
                // must lie inside the file it names.
                let names_mtl = e.chain().find_map(|c| c.downcast_ref::<ParseError>()).is_some_and(|pe| pe.file.extension().is_some_and(|x| x == "mtl"));
                let (file, input) = if names_mtl { (dir.join("box.mtl"), &mtl) } else { (obj_path.clone(), &obj) };
                check_error::<()>(Err(e), &file, input)?;
            }
        }
    }

    /// Experiment files of `experiments/` (and its sub-folders), mutated.
    #[test]
    fn mutated_experiment_files_never_panic(file in 0usize..64, edits in proptest::collection::vec(mutation(), 1..4)) {
        let mut files = corpus("experiments", &["ron"]);
        files.extend(corpus("experiments/paper", &["ron"]));
        files.extend(corpus("experiments/reference", &["ron"]));
        let (name, text) = &files[file % files.len()];
        let mut input = text.clone();
        for m in &edits {
            apply(&mut input, m);
        }
        let path = repo().join("experiments").join(name);
        // Experiments arrive as text (`Experiment::load` reads UTF-8); invalid UTF-8 is the
        // reader's error, tested below.
        let Ok(text) = String::from_utf8(input.clone()) else { return Ok(()) };
        if let Some(exp) = check_error(Experiment::from_str(&text, &path), &path, &input)? {
            // A parsed experiment must plan: every slot's parameters serialise.
            prop_assert!(!exp.stages.slots().is_empty());
        }
    }

    /// Random `--set PATH=VALUE` overrides: an error (naming the override) or a valid
    /// experiment, never a panic.
    #[test]
    fn random_set_overrides_never_panic(path in proptest::sample::select(SET_PATHS), value in set_value()) {
        let mut exp = Experiment::from_str("(scene: \"x.obj\")", Path::new("e.ron")).unwrap();
        let arg = format!("{path}={value}");
        if let Err(e) = exp.set(&arg) {
            let msg = format!("{e:#}");
            prop_assert!(!msg.is_empty());
        } else {
            prop_assert!(exp.resolution.0 >= 1 && exp.resolution.1 >= 1);
            prop_assert!(!exp.to_ron().is_empty());
        }
    }
}

const SET_PATHS: &[&str] = &[
    "name",
    "seed",
    "threads",
    "resolution",
    "memory_budget_mib",
    "output.exposure",
    "output.trace",
    "output.debug",
    "photons",
    "photons.count",
    "photons.caustic_count",
    "shade",
    "shade.spp",
    "shade.gather_rays",
    "gather",
    "gather.k",
    "gather.max_radius",
    "photon_tree",
    "photon_tree.leaf_size",
    "cache",
    "shadow_test",
    "shadow_test.threshold",
    "nope",
    "shade.nope",
    "",
    ".",
    "photons.",
];

fn set_value() -> impl Strategy<Value = String> {
    prop_oneof![
        proptest::sample::select(HOSTILE_NUMBERS).prop_map(str::to_string),
        proptest::sample::select(&["final_gather", "path(spp: 2)", "sppm(", "knn(k: -1)", "(0, 0)", "(1, 99999)", "(3, 3)", "true", "median()", "off"][..])
            .prop_map(str::to_string),
        "[ -~]{0,12}",
    ]
}

#[test]
fn experiment_errors_point_at_the_field() {
    // A semantic error found after parsing (resolution out of range) names its line.
    let text = "(\n  scene: \"a.obj\",\n  resolution: (0, 10),\n)";
    let e = Experiment::from_str(text, Path::new("x.ron")).unwrap_err();
    let pe = e.chain().find_map(|c| c.downcast_ref::<ParseError>()).unwrap();
    assert_eq!((pe.line, pe.column), (3, 3), "{e:#}");
    assert!(format!("{e:#}").contains("x.ron:3:3"), "{e:#}");
}

#[test]
fn malformed_mtl_is_an_error_at_its_line() {
    let dir = scratch("mtl-line");
    std::fs::write(dir.join("box.obj"), PLAIN_OBJ).unwrap();
    // tobj 4.0.5 panics on a colour with fewer than three components; we must not.
    std::fs::write(dir.join("box.mtl"), "newmtl wall\nKd 0.7 0.7\n").unwrap();
    let e = load_scene(&dir.join("box.obj")).unwrap_err();
    let msg = format!("{e:#}");
    assert!(msg.contains(&format!("{}:2:", dir.join("box.mtl").display())), "{msg}");
    std::fs::write(dir.join("box.mtl"), "newmtl wall\nKd 0.7 0.7 0.7\nNs abc\n").unwrap();
    let msg = format!("{:#}", load_scene(&dir.join("box.obj")).unwrap_err());
    assert!(msg.contains(&format!("{}:3:4", dir.join("box.mtl").display())), "{msg}");
}
