//! `photonlab reference`: a path-traced reference image with its own noise estimate,
//! cached by a hash of the scene file's contents and every setting that changes the
//! image.
//!
//! The image is rendered as two independent halves `a` and `b` (different seeds, half
//! the samples or half the time each) and the reference is their average. With per-pixel
//! noise σ in each half, `a − b` has variance 2σ² and the average σ²/2, so the average's
//! RMSE against the (unknown) converged image is ≈ RMSE(a, b) / 2 and its relMSE ≈
//! relMSE(a, b) / 4. That is the noise floor `est_ref_rmse` the sweep plots draw: a
//! method's error cannot be measured below it with this reference.
use crate::experiment::Experiment;
use crate::film::{self, Film};
use crate::run::{RunOptions, execute, load_scene};
use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

pub mod mitsuba;

/// How long the reference renders.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Budget {
    /// Total samples per pixel (split between the halves).
    Spp(u32),
    /// Total seconds of shading (split between the halves; equal-time path tracing).
    Seconds(f64),
}

/// `<name>_meta.json` beside the reference (keys as in the shipped references' meta).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ReferenceMeta {
    pub scene: String,
    /// FNV-1a 64 of the scene file and the settings (the cache key).
    pub hash: String,
    pub integrator: String,
    pub resolution: [u32; 2],
    /// Samples per pixel of the average (both halves).
    pub spp: u64,
    pub seconds: f64,
    pub seeds: [u64; 2],
    pub est_ref_rmse: f64,
    pub est_ref_relmse: f64,
    pub mean_rgb: [f64; 3],
    pub film: String,
    #[serde(rename = "final")]
    pub is_final: bool,
    /// The scene parameters (`-D`) it was rendered with.
    #[serde(default, skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub defines: std::collections::BTreeMap<String, String>,
    /// The renderer's worker threads, where recorded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub threads: Option<u64>,
}

/// 64-bit FNV-1a (Fowler–Noll–Vo): stable across Rust versions and machines, unlike
/// `DefaultHasher`, which is what a cache key on disk needs.
pub struct Fnv1a(u64);

impl Default for Fnv1a {
    fn default() -> Self {
        Fnv1a(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv1a {
    pub fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= b as u64;
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
        // A separator, so ("ab", "c") and ("a", "bc") differ.
        self.0 ^= 0xff;
        self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
    }
    pub fn finish(&self) -> u64 {
        self.0
    }
}

/// The cache key: the scene as loaded (so also every file it refers to: textures, a RON
/// scene's OBJ/MTL meshes), the experiment's settings that change the image (resolution,
/// seed, light sampling, every stage with its parameters) and the budget. The thread count
/// matters only for a time budget (more threads reach more samples).
pub fn cache_key(exp: &Experiment, budget: Budget) -> Result<String> {
    let mut desc =
        crate::scene::load::load_scene_with_defines(&exp.scene, &exp.scene_defines).with_context(|| format!("loading the scene {}", exp.scene.display()))?;
    let textures = std::mem::take(&mut desc.textures);
    // Where the files lie and what the loader said about them do not change the image.
    desc.name.clear();
    desc.warnings.clear();
    let mut h = Fnv1a::default();
    h.write(b"photonlab-reference-v2");
    h.write(format!("{desc:?}").as_bytes());
    for t in &textures {
        h.write(format!("{} {}x{}", t.name, t.width, t.height).as_bytes());
        h.write(&t.texels.iter().flat_map(|v| v.to_array().map(f32::to_bits)).flat_map(u32::to_le_bytes).collect::<Vec<u8>>());
    }
    h.write(format!("{:?} {} {:?}", exp.resolution, exp.seed, exp.light_sampling).as_bytes());
    h.write(ron::to_string(&exp.stages).context("serialising the stages")?.as_bytes());
    match budget {
        Budget::Spp(n) => h.write(format!("spp {n}").as_bytes()),
        Budget::Seconds(s) => h.write(format!("seconds {s} threads {}", crate::run::resolve_threads(exp.threads)).as_bytes()),
    }
    Ok(format!("{:016x}", h.finish()))
}

/// The meta file beside a reference image: `X.exr` → `X_meta.json`.
pub fn meta_path(exr: &Path) -> PathBuf {
    let stem = exr.file_stem().map_or("reference".into(), |s| s.to_string_lossy().into_owned());
    exr.with_file_name(format!("{stem}_meta.json"))
}

/// What `make_reference` did.
pub struct ReferenceOutcome {
    pub path: PathBuf,
    pub meta: ReferenceMeta,
    /// It was already in the cache.
    pub cached: bool,
}

/// Renders (or finds in the cache) the reference of `exp` (whose shade stage must be
/// `path`) into `out_dir/<name>.exr`; `name` defaults to `<scene>-<W>x<H>-<hash>`.
pub fn make_reference(exp: &Experiment, budget: Budget, out_dir: &Path, name: Option<&str>) -> Result<ReferenceOutcome> {
    if exp.stages.shade.name() != "path" {
        bail!("a reference is path traced: the shade stage must be `path`, not `{}`", exp.stages.shade.name());
    }
    match budget {
        Budget::Spp(n) if n < 2 => bail!("--spp {n}: a reference needs at least 2 samples per pixel (two independent halves)"),
        Budget::Seconds(s) if !(s > 0.0) => bail!("--seconds {s}: the time budget must be positive"),
        _ => {}
    }
    let key = cache_key(exp, budget)?;
    let stem = exp.scene.file_stem().map_or("scene".into(), |s| s.to_string_lossy().into_owned());
    let name = name.map_or_else(|| format!("{stem}-{}x{}-{key}", exp.resolution.0, exp.resolution.1), str::to_string);
    let path = out_dir.join(format!("{name}.exr"));
    let meta_file = meta_path(&path);
    if path.exists() {
        let meta: Option<ReferenceMeta> = std::fs::read_to_string(&meta_file).ok().and_then(|t| serde_json::from_str(&t).ok());
        match meta {
            Some(m) if m.hash == key => return Ok(ReferenceOutcome { path, meta: m, cached: true }),
            _ => bail!(
                "{} exists but was made from another scene or settings (its {} does not match); choose another --name",
                path.display(),
                meta_file.display()
            ),
        }
    }
    std::fs::create_dir_all(out_dir).with_context(|| format!("creating {}", out_dir.display()))?;
    let (scene, _) = load_scene(exp)?;
    let seeds = [exp.seed, exp.seed.wrapping_add(0x9E37_79B9)];
    let mut halves: Vec<(Film, u64, f64)> = Vec::new();
    for &seed in &seeds {
        let mut e = exp.clone();
        e.seed = seed;
        match budget {
            Budget::Spp(n) => e.set(&format!("shade.spp={}", n / 2))?,
            Budget::Seconds(s) => e.set(&format!("shade.seconds={}", s / 2.0))?,
        }
        let o = execute(&e, scene.clone(), 0.0, &RunOptions::default())?;
        let spp = match budget {
            Budget::Spp(n) => (n / 2) as u64,
            Budget::Seconds(_) => o.report.counters.get("spp_reached").copied().unwrap_or(0),
        };
        let secs = o.report.stages.iter().map(|s| s.seconds).sum();
        halves.push((o.film, spp, secs));
    }
    let (a, b) = (&halves[0], &halves[1]);
    let noise = crate::metrics::compare(&a.0, &b.0)?;
    // Weighted by samples (equal for a sample budget; a time budget may differ by one).
    let (wa, wb) = (a.1.max(1) as f32, b.1.max(1) as f32);
    let avg = Film { width: a.0.width, height: a.0.height, pixels: a.0.pixels.iter().zip(&b.0.pixels).map(|(x, y)| (*x * wa + *y * wb) / (wa + wb)).collect() };
    let mean = avg.mean();
    let shade = exp.stages.shade.params_ron();
    let meta = ReferenceMeta {
        scene: exp.scene.display().to_string(),
        hash: key,
        integrator: format!("photonlab path {shade}"),
        resolution: [exp.resolution.0, exp.resolution.1],
        spp: a.1 + b.1,
        seconds: a.2 + b.2,
        seeds,
        est_ref_rmse: noise.rmse / 2.0,
        est_ref_relmse: noise.relmse / 4.0,
        mean_rgb: [mean.x as f64, mean.y as f64, mean.z as f64],
        film: format!("{}x{} box filter", exp.resolution.0, exp.resolution.1),
        is_final: true,
        defines: exp.scene_defines.clone(),
        threads: Some(crate::run::resolve_threads(exp.threads) as u64),
    };
    film::write_png(&avg, &path.with_extension("png"), exp.output.exposure)?;
    let json = serde_json::to_string_pretty(&meta)?;
    film::io::write_atomically(&meta_file, |p| Ok(std::fs::write(p, json)?))?;
    // The image last: its presence marks a complete cache entry.
    film::write_exr(&avg, &path)?;
    Ok(ReferenceOutcome { path, meta, cached: false })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The key follows the files the scene refers to (here the ring's texture), not only
    /// the scene file, and the light sampling; it does not follow where the files lie.
    #[test]
    fn cache_key_covers_textures_and_light_sampling() {
        let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
        let dir = std::env::temp_dir().join(format!("photonlab-refkey-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        for f in ["reflective_ring.obj", "wood.ppm"] {
            std::fs::copy(repo.join("scenes").join(f), dir.join(f)).unwrap();
        }
        let exp = |scene: &Path| Experiment::from_str(&format!("(scene: {:?}, resolution: (8, 8))", scene.display().to_string()), &dir.join("e.ron")).unwrap();
        let key = |e: &Experiment| cache_key(e, Budget::Spp(4)).unwrap();
        let base = key(&exp(&dir.join("reflective_ring.obj")));
        assert_eq!(base, key(&exp(&repo.join("scenes/reflective_ring.obj"))), "the same scene elsewhere");
        let mut area = exp(&dir.join("reflective_ring.obj"));
        area.light_sampling = crate::experiment::LightSampling::Area;
        assert_ne!(base, key(&area));
        // One texel of the texture changes: the scene file is the same, the key is not.
        let mut ppm = std::fs::read(dir.join("wood.ppm")).unwrap();
        let last = ppm.len() - 1;
        ppm[last] ^= 0x40;
        std::fs::write(dir.join("wood.ppm"), ppm).unwrap();
        assert_ne!(base, key(&exp(&dir.join("reflective_ring.obj"))));
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn fnv1a_matches_published_vectors() {
        // FNV-1a 64 of "a" is 0xaf63dc4c8601ec8c; our writer adds a separator byte, so
        // check the core on its own too.
        let mut h = 0xcbf2_9ce4_8422_2325u64;
        for &b in b"a" {
            h ^= b as u64;
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
        assert_eq!(h, 0xaf63_dc4c_8601_ec8c);
        let (mut x, mut y) = (Fnv1a::default(), Fnv1a::default());
        x.write(b"ab");
        x.write(b"c");
        y.write(b"a");
        y.write(b"bc");
        assert_ne!(x.finish(), y.finish());
        assert_eq!(meta_path(Path::new("refs/x_ref.exr")), PathBuf::from("refs/x_ref_meta.json"));
    }
}
