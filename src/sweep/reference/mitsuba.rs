//! `photonlab reference SCENE.xml --mitsuba`: the reference rendered by Mitsuba 3 itself
//! from the same file, so that the error photonlab reports against it is the algorithm's
//! and not a conversion's.
//!
//! Mitsuba runs as a Python program (`scripts/mitsuba_reference/render.py`, built into
//! this binary): its `path` integrator with unbounded depth, a box-filtered film of the
//! requested size, and the samples in 64-spp passes, the even passes averaged into one
//! half and the odd ones into the other. The halves give the noise estimate exactly as
//! photonlab's own references do ([`super`]), and the image is their average. The
//! interpreter is `$PHOTONLAB_PYTHON`, else `python3`; Mitsuba's LLVM variant is used
//! when `DRJIT_LIBLLVM_PATH` is set, its scalar one otherwise.
use std::path::Path;
use std::process::Command;

use anyhow::{Context, Result, bail};

use super::{Fnv1a, ReferenceMeta, ReferenceOutcome, meta_path};
use crate::experiment::Experiment;
use crate::film::{self, Film};

/// The renderer script, run with `python -c`.
const RENDER_SCRIPT: &str = include_str!("../../../scripts/mitsuba_reference/render.py");

/// What to install when `mitsuba` cannot be imported.
pub const INSTALL_HINT: &str = "Mitsuba 3 is not installed for this Python. Install it with\n  python3 -m venv ~/mitsuba-venv && ~/mitsuba-venv/bin/pip install mitsuba==3.9.1 numpy\nand run with PHOTONLAB_PYTHON=~/mitsuba-venv/bin/python (for the faster LLVM variant also set DRJIT_LIBLLVM_PATH to a libLLVM >= 19, e.g. Debian's libllvm19: /usr/lib/x86_64-linux-gnu/libLLVM.so.19.1)";

fn python() -> String {
    std::env::var("PHOTONLAB_PYTHON").unwrap_or_else(|_| "python3".to_string())
}

/// Whether the Python interpreter can import `mitsuba` (its version if so).
pub fn mitsuba_version() -> Option<String> {
    let out = Command::new(python()).args(["-c", "import mitsuba; print(mitsuba.__version__)"]).output().ok()?;
    out.status.success().then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

/// The cache key of a Mitsuba reference: the scene file's bytes and every file it refers
/// to (hashed through photonlab's own load of it), the defines, the size and the samples.
fn cache_key(exp: &Experiment, spp: u32, version: &str) -> Result<String> {
    let mut h = Fnv1a::default();
    h.write(b"photonlab-mitsuba-reference-v1");
    h.write(version.as_bytes());
    h.write(&std::fs::read(&exp.scene).with_context(|| format!("reading {}", exp.scene.display()))?);
    let mut desc = crate::scene::load::load_scene_with_defines(&exp.scene, &exp.scene_defines)?;
    desc.name.clear();
    desc.warnings.clear();
    let textures = std::mem::take(&mut desc.textures);
    h.write(format!("{desc:?}").as_bytes());
    for t in &textures {
        h.write(&t.texels.iter().flat_map(|v| v.to_array().map(f32::to_bits)).flat_map(u32::to_le_bytes).collect::<Vec<u8>>());
    }
    h.write(format!("{:?} {:?} spp {spp} seed {}", exp.scene_defines, exp.resolution, exp.seed).as_bytes());
    Ok(format!("{:016x}", h.finish()))
}

/// Renders (or finds in the cache) Mitsuba's reference of `exp`'s scene with `spp`
/// samples per pixel (rounded up to an even number of 64-spp passes) into
/// `out_dir/<name>.exr` with its `_meta.json`.
pub fn make_mitsuba_reference(exp: &Experiment, spp: u32, out_dir: &Path, name: Option<&str>) -> Result<ReferenceOutcome> {
    if !crate::scene::mitsuba::is_mitsuba_file(&exp.scene) {
        bail!("--mitsuba renders Mitsuba 3 XML scenes; {} is not one (without --mitsuba, photonlab's path tracer makes the reference)", exp.scene.display());
    }
    if spp < 2 {
        bail!("--spp {spp}: a reference needs at least 2 samples per pixel");
    }
    let version = mitsuba_version().ok_or_else(|| anyhow::anyhow!("{INSTALL_HINT}"))?;
    let key = cache_key(exp, spp, &version)?;
    let stem = exp.scene.file_stem().map_or("scene".into(), |s| s.to_string_lossy().into_owned());
    let (w, h) = exp.resolution;
    let name = name.map_or_else(|| format!("{stem}-mitsuba-{w}x{h}-{key}"), str::to_string);
    let path = out_dir.join(format!("{name}.exr"));
    let meta_file = meta_path(&path);
    if path.exists() {
        let meta: Option<ReferenceMeta> = std::fs::read_to_string(&meta_file).ok().and_then(|t| serde_json::from_str(&t).ok());
        return match meta {
            Some(m) if m.hash == key => Ok(ReferenceOutcome { path, meta: m, cached: true }),
            _ => bail!("{} exists but was made from another scene or settings; choose another --name", path.display()),
        };
    }
    std::fs::create_dir_all(out_dir).with_context(|| format!("creating {}", out_dir.display()))?;
    let work = out_dir.join(format!(".{name}.mitsuba-halves"));
    let _ = std::fs::remove_dir_all(&work);
    let mut cmd = Command::new(python());
    cmd.arg("-c").arg(RENDER_SCRIPT).arg(&exp.scene).args(["--spp", &spp.to_string(), "--size", &w.to_string(), &h.to_string()]);
    cmd.arg("--out").arg(&work).args(["--seed", &exp.seed.to_string()]);
    if exp.threads > 0 {
        cmd.args(["--threads", &exp.threads.to_string()]);
    }
    for (k, v) in &exp.scene_defines {
        cmd.arg("-D").arg(format!("{k}={v}"));
    }
    let out = cmd.stderr(std::process::Stdio::inherit()).output().context("running Mitsuba")?;
    if !out.status.success() {
        let _ = std::fs::remove_dir_all(&work);
        bail!("Mitsuba failed on {} (exit {})", exp.scene.display(), out.status);
    }
    let facts: serde_json::Value =
        serde_json::from_slice(out.stdout.rsplit(|&b| b == b'\n').find(|l| !l.is_empty()).unwrap_or(b"{}")).context("reading Mitsuba's report")?;
    let halves = (film::read_exr(&work.join("half_a.exr")), film::read_exr(&work.join("half_b.exr")));
    let _ = std::fs::remove_dir_all(&work);
    let (a, b) = (halves.0?, halves.1?);
    let noise = crate::metrics::compare(&a, &b)?;
    let avg = Film { width: a.width, height: a.height, pixels: a.pixels.iter().zip(&b.pixels).map(|(x, y)| (*x + *y) * 0.5).collect() };
    let mean = avg.mean();
    let get = |k: &str| facts.get(k).cloned().unwrap_or_default();
    let seeds = get("seeds");
    let meta = ReferenceMeta {
        scene: exp.scene.display().to_string(),
        hash: key,
        integrator: format!("{} {}", get("renderer").as_str().unwrap_or("mitsuba"), get("integrator").as_str().unwrap_or("path")),
        resolution: [w, h],
        spp: get("spp").as_u64().unwrap_or(spp as u64),
        seconds: get("seconds_render").as_f64().unwrap_or(0.0),
        seeds: [seeds.get(0).and_then(|s| s.as_u64()).unwrap_or(0), seeds.get(1).and_then(|s| s.as_u64()).unwrap_or(0)],
        est_ref_rmse: noise.rmse / 2.0,
        est_ref_relmse: noise.relmse / 4.0,
        mean_rgb: [mean.x as f64, mean.y as f64, mean.z as f64],
        film: format!("{w}x{h} box filter, 64-spp passes: even ones one half, odd ones the other"),
        is_final: true,
        defines: exp.scene_defines.clone(),
        threads: get("threads").as_u64(),
    };
    film::write_png(&avg, &path.with_extension("png"), exp.output.exposure)?;
    let json = serde_json::to_string_pretty(&meta)?;
    film::io::write_atomically(&meta_file, |p| Ok(std::fs::write(p, json)?))?;
    film::write_exr(&avg, &path)?;
    Ok(ReferenceOutcome { path, meta, cached: false })
}
