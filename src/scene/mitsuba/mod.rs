//! Mitsuba 3 scene files (XML with OBJ / PLY meshes and PNG / JPEG / EXR textures), read
//! into a [`SceneDesc`] with Mitsuba's conventions, so that one file renders the same in
//! both renderers (docs/mitsuba_scenes.md lists each convention and the test that pins
//! it).
//!
//! One concept per file: [`xml`] (the element tree, `$name` parameters, `<include>`),
//! [`props`] (a plugin's parameters), [`transform`], [`shapes`] with [`mesh`] (OBJ, PLY)
//! and [`tessellate`] (spheres, disks, cylinders as triangles), [`bsdfs`], [`textures`],
//! [`emitters`], [`sensor`] (sensor, film, sampler, integrator), [`error`].
//!
//! The subset is the one real scenes use; anything outside it is refused with the
//! element's file:line:col, its plugin type and the types photonlab reads, and every
//! approximation (a Beckmann roughness drawn as GGX, a tent filter as a box) is accepted
//! with a warning in the run report.
pub mod bsdfs;
pub mod emitters;
pub mod error;
pub mod mesh;
pub mod props;
pub mod sensor;
pub mod shapes;
pub mod tessellate;
pub mod textures;
pub mod transform;
pub mod xml;

use std::collections::HashMap;
use std::path::Path;

use anyhow::Result;
use glam::Vec3;

use super::desc::{MaterialDesc, RenderHints, SceneDesc};
use props::Ids;
use xml::Element;

/// Loads the Mitsuba 3 scene file at `path`; `defines` are `-D name=value` parameters
/// (they win over the file's `<default>`s).
pub fn parse_mitsuba(path: &Path, defines: &[(String, String)]) -> Result<SceneDesc> {
    let text = crate::scene::load::read_scene_text(path)?;
    parse_mitsuba_text(path, text, defines)
}

/// [`parse_mitsuba`] of the file's text already read.
pub fn parse_mitsuba_text(path: &Path, text: String, defines: &[(String, String)]) -> Result<SceneDesc> {
    let root = xml::load_text(path, text, defines)?;
    let mut ids = Ids::new();
    props::collect_ids(&root, &mut ids)?;
    let name = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let mut b = Builder { ids: &ids, desc: SceneDesc { name, ..SceneDesc::default() }, materials: HashMap::new(), textures: HashMap::new() };
    b.scene(&root)?;
    if !defines.is_empty() {
        let list: Vec<String> = defines.iter().map(|(k, v)| format!("{k}={v}")).collect();
        b.desc.warnings.push(format!("{}: scene parameters from the command line: {}", path.display(), list.join(", ")));
    }
    Ok(b.desc)
}

/// The rendering hints of the file at `path` (film size, samples per pixel, integrator)
/// without loading its meshes or textures.
pub fn read_hints(path: &Path, defines: &[(String, String)]) -> Result<RenderHints> {
    let root = xml::load(path, defines)?;
    let mut ids = Ids::new();
    props::collect_ids(&root, &mut ids)?;
    let mut b = Builder { ids: &ids, desc: SceneDesc::default(), materials: HashMap::new(), textures: HashMap::new() };
    if let Some(s) = root.children.iter().find(|c| c.tag == "sensor") {
        sensor::sensor(&mut b, s)?;
    }
    if let Some(i) = root.children.iter().find(|c| c.tag == "integrator") {
        sensor::integrator(&mut b, i)?;
    }
    Ok(b.desc.hints)
}

/// Whether `path` names a Mitsuba scene file (by its `.xml` extension).
pub fn is_mitsuba_file(path: &Path) -> bool {
    path.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("xml"))
}

/// The scene being filled, with the caches that keep one material per (BSDF, emission)
/// pair and one texture per texture element.
pub struct Builder<'a> {
    pub ids: &'a Ids<'a>,
    pub desc: SceneDesc,
    /// (BSDF element address or 0 for the default BSDF, emitted radiance bits) → index.
    materials: HashMap<(usize, [u32; 3]), u32>,
    /// (texture element address, weight bits) → index into `desc.textures`.
    pub textures: HashMap<(usize, u32), u32>,
}

/// The top-level element kinds photonlab reads.
const SCENE_CHILDREN: &[&str] = &["shape", "bsdf", "texture", "emitter", "sensor", "integrator"];

impl Builder<'_> {
    fn scene(&mut self, root: &Element) -> Result<()> {
        root.only_attrs(&["version"])?;
        let mut sensors = 0;
        for c in &root.children {
            match c.tag.as_str() {
                "shape" => shapes::top_level_shape(self, c)?,
                // Declarations: used through <ref id>. Without an id nothing can use them.
                "bsdf" | "texture" => {
                    if c.attr("id").is_none() {
                        self.desc.warnings.push(format!("{}: a top-level <{}> without an id is used by nothing", c.loc.short(), c.tag));
                    }
                }
                "emitter" => emitters::emitter(self, c)?,
                "sensor" => {
                    sensors += 1;
                    if sensors > 1 {
                        self.desc
                            .warnings
                            .push(format!("{}: a second <sensor>: photonlab renders the first (as Mitsuba's `render` does by default)", c.loc.short()));
                    } else {
                        sensor::sensor(self, c)?;
                    }
                }
                "integrator" => sensor::integrator(self, c)?,
                "medium" | "phase" | "volume" => return Err(c.loc.error(format!("<{}>: participating media are not supported", c.tag))),
                other => {
                    return Err(c
                        .loc
                        .error(format!("unsupported element <{other}> in <scene> (photonlab reads: {}, default, include)", SCENE_CHILDREN.join(", "))));
                }
            }
        }
        if sensors == 0 {
            return Err(root.loc.error("the scene has no <sensor>: photonlab needs a `perspective` sensor to know the camera"));
        }
        Ok(())
    }

    /// The material index for a shape's BSDF element (`None`: Mitsuba's default, a
    /// one-sided diffuse of reflectance 0.5) with its area emitter's radiance.
    pub fn material(&mut self, bsdf: Option<&Element>, emitted: Vec3) -> Result<u32> {
        let key = (bsdf.map_or(0, |e| e as *const Element as usize), emitted.to_array().map(f32::to_bits));
        if let Some(&m) = self.materials.get(&key) {
            return Ok(m);
        }
        let mut m = match bsdf {
            Some(el) => bsdfs::material(self, el)?,
            None => MaterialDesc { name: "default diffuse".into(), front_only: true, ..MaterialDesc::default() },
        };
        m.emitted = emitted;
        self.desc.materials.push(m);
        let index = self.desc.materials.len() as u32 - 1;
        self.materials.insert(key, index);
        Ok(index)
    }

    pub fn warn(&mut self, msg: String) {
        self.desc.warnings.push(msg);
    }
}

#[cfg(test)]
mod tests;
