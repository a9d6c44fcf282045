use super::*;

fn parse(text: &str) -> Result<Experiment> {
    Experiment::from_str(text, Path::new("exp/test.ron"))
}

#[test]
fn parses_stages_with_params_and_resolves_paths() {
    let e = parse("(scene: \"../scenes/a.obj\", resolution: (64, 32), stages: (shade: direct(spp: 3, shadow_samples: 2)))").unwrap();
    assert_eq!(e.scene, Path::new("exp/../scenes/a.obj"));
    assert_eq!(e.resolution, (64, 32));
    assert_eq!(e.stages.shade.name(), "direct");
    assert!(e.stages.shade.params_ron().contains("spp:3"), "{}", e.stages.shade.params_ron());
    assert_eq!(e.name(), "test");
    // Round trip through the RON the run directory keeps.
    let again = Experiment::from_str(&e.to_ron(), Path::new("x.ron")).unwrap();
    assert_eq!(again.stages.shade.params_ron(), e.stages.shade.params_ron());
}

#[test]
fn unknown_variant_lists_choices_with_position() {
    let err = parse("(\n  scene: \"a.obj\",\n  stages: (shade: pathh(spp: 3)),\n)").unwrap_err().to_string();
    assert!(err.contains("test.ron:3:"), "{err}");
    assert!(err.contains("pathh") && err.contains("direct") && err.contains("path"), "{err}");
}

#[test]
fn unknown_stage_and_field_and_type_errors() {
    let err = parse("(scene: \"a.obj\", stages: (shader: path(spp: 3)))").unwrap_err().to_string();
    assert!(err.contains("shader") && err.contains("shade") && err.contains(":1:"), "{err}");
    let err = parse("(scene: \"a.obj\", stages: (shade: path(spq: 3)))").unwrap_err().to_string();
    assert!(err.contains("spq") && err.contains("spp"), "{err}");
    let err = parse("(scene: \"a.obj\", stages: (shade: path(spp: \"many\")))").unwrap_err().to_string();
    assert!(err.contains(":1:"), "{err}");
    let err = parse("(scene: \"a.obj\", colour: 3)").unwrap_err().to_string();
    assert!(err.contains("colour") && err.contains("resolution"), "{err}");
    let err = parse("(scene: \"a.obj\", resolution: (0, 10))").unwrap_err().to_string();
    assert!(err.contains("resolution"), "{err}");
}

#[test]
fn set_overrides() {
    let mut e = parse("(scene: \"a.obj\")").unwrap();
    e.set("shade.spp=7").unwrap();
    assert!(e.stages.shade.params_ron().contains("spp:7"));
    e.set("shade=direct").unwrap();
    assert_eq!(e.stages.shade.name(), "direct");
    e.set("shade=direct(shadow_samples: 9)").unwrap();
    assert!(e.stages.shade.params_ron().contains("shadow_samples:9"));
    e.set("resolution=(8, 4)").unwrap();
    assert_eq!(e.resolution, (8, 4));
    e.set("seed=42").unwrap();
    assert_eq!(e.seed, 42);
    let err = e.set("shade=bogus").unwrap_err().to_string();
    assert!(err.contains("bogus") && err.contains("path"), "{err}");
    let err = e.set("shade.nope=1").unwrap_err().to_string();
    assert!(err.contains("nope") && err.contains("shadow_samples"), "{err}");
    let err = e.set("shadee.spp=1").unwrap_err().to_string();
    assert!(err.contains("shadee") && err.contains("camera_hits"), "{err}");
    assert!(e.set("seed=abc").is_err());
    assert!(e.set("noequals").is_err());
}

#[test]
fn set_enum_and_nested_params() {
    let mut e = parse("(scene: \"a.obj\", stages: (shade: final_gather(gather_rays: 8)))").unwrap();
    e.set("shade.kernel=cone").unwrap();
    e.set("shade.spp=2").unwrap();
    let p = e.stages.shade.params_ron();
    assert!(p.contains("kernel:cone") && p.contains("gather_rays:8") && p.contains("spp:2"), "{p}");
    let err = e.set("shade.kernel=triangle").unwrap_err().to_string();
    assert!(err.contains("triangle") && err.contains("epanechnikov"), "{err}");
}

/// Debug picture names are checked against the pictures a run can draw (a typo is an
/// error, not a picture silently missing), in the file with its position and from `--set`.
#[test]
fn unknown_debug_pictures_are_refused_with_the_valid_names() {
    let err = parse("(\n  scene: \"a.obj\",\n  output: (debug: [\"photons\", \"fotons\"]),\n)").unwrap_err().to_string();
    assert!(err.contains("test.ron:3:") && err.contains("fotons") && err.contains("kdtree") && err.contains("shadow_rays"), "{err}");
    let mut e = parse("(scene: \"a.obj\", output: (debug: [\"albedo\", \"shadow_rays\", \"radius\"]))").unwrap();
    let err = e.set("output.debug=photons,bogus").unwrap_err().to_string();
    assert!(err.contains("bogus") && err.contains("albedo"), "{err}");
    let err = parse("(scene: \"a.obj\", memory_budget_mib: 18446744073709551615)").unwrap_err().to_string();
    assert!(err.contains("memory_budget_mib"), "{err}");
}

/// A wrong `--set SLOT.PARAM=VALUE` names the path as typed, the slot's variant and its
/// parameters (`shade.sppp`, not a variant's module path such as `direct.sppp`, and not
/// the struct name `Params`).
#[test]
fn set_param_errors_name_the_slot_variant_and_parameters() {
    let mut e = parse("(scene: \"a.obj\", stages: (shade: direct()))").unwrap();
    let err = e.set("shade.sppp=3").unwrap_err().to_string();
    assert!(err.contains("--set shade.sppp=3") && err.contains("`direct`") && err.contains("shadow_samples") && !err.contains("Params"), "{err}");
    let err = e.set("photons.count=-5").unwrap_err().to_string();
    assert!(err.contains("--set photons.count=-5") && err.contains("`standard`") && err.contains("count"), "{err}");
    let err = e.set("camera_hits.x=1").unwrap_err().to_string();
    assert!(err.contains("no parameters"), "{err}");
}

/// A malformed grid range is refused at parse time, with its position and the syntax.
#[test]
fn malformed_grid_range_is_refused_with_position() {
    let err = parse("(\n  scene: \"a.obj\",\n  sweep: (grid: [(\"photons.count\", [\"log(0, 1e6, 5)\"])]),\n)").unwrap_err().to_string();
    assert!(err.contains("test.ron:3:") && err.contains("photons.count") && err.contains("> 0"), "{err}");
    assert!(parse("(scene: \"a.obj\", sweep: (grid: [(\"photons.count\", [\"log(1e4, 1e6, 5)\"])]))").is_ok());
}

/// A bad override in a sweep (an explicit run's `set` or a grid value) is refused when the
/// file is parsed, at the override's own position, before any run starts.
#[test]
fn bad_sweep_overrides_are_refused_at_their_position() {
    let err =
        parse("(\n  scene: \"a.obj\",\n  sweep: (runs: [\n    (name: \"a\", set: [\"shade=direct\"]),\n    (name: \"b\", set: [\"shade=nope()\"]),\n  ]),\n)")
            .unwrap_err()
            .to_string();
    assert!(err.contains("test.ron:5:") && err.contains("nope") && err.contains("sweep run 1") && err.contains("sppm"), "{err}");
    let err = parse("(\n  scene: \"a.obj\",\n  sweep: (grid: [\n    (\"shade.spq\", [\"3\"]),\n  ]),\n)").unwrap_err().to_string();
    assert!(err.contains("test.ron:4:") && err.contains("spq"), "{err}");
}

/// `--set reference=none` drops an inherited reference (a sweep run on a scene without one).
#[test]
fn reference_none_clears_the_reference() {
    let mut e = parse("(scene: \"a.obj\", reference: \"r.exr\")").unwrap();
    assert!(e.reference.is_some());
    e.set("reference=none").unwrap();
    assert_eq!(e.reference, None);
    e.set("reference=b.exr").unwrap();
    assert_eq!(e.reference.as_deref(), Some(Path::new("b.exr")));
}

/// `spp: 0` is refused (rendering it as 1 would make the report disagree with the image),
/// unless a time budget replaces it.
#[test]
fn zero_samples_per_pixel_is_refused() {
    let err = parse("(\n  scene: \"a.obj\",\n  stages: (shade: path(spp: 0)),\n)").unwrap_err().to_string();
    assert!(err.contains("test.ron:3:") && err.contains("spp must be at least 1"), "{err}");
    assert!(parse("(scene: \"a.obj\", stages: (shade: path(spp: 0, seconds: 2.0)))").is_ok());
    let mut e = parse("(scene: \"a.obj\", stages: (shade: direct()))").unwrap();
    assert!(e.set("shade.spp=0").unwrap_err().to_string().contains("spp must be at least 1"));
}
