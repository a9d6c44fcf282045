//! `photonlab export-mitsuba SCENE OUT.xml`: any scene photonlab loads, written as a
//! Mitsuba 3 XML scene with the same meaning, so that Mitsuba renders the reference of
//! exactly the scene photonlab renders (docs/mitsuba_scenes.md, "Export").
//!
//! The mapping is the inverse of the Mitsuba loader's ([`super::mitsuba`]), so that
//! loading the XML back gives the scene written (tests: `mitsuba_export::tests`):
//! - triangles: one binary PLY per material (and per kind of shading normal) in a folder
//!   named after the XML; spheres: analytic `sphere`; the seed's rings: two analytic
//!   `cylinder`s (the inner one with flipped normals) and two meshed annuli;
//! - materials: [`materials`]; emission: an `area` emitter on the faces' shape;
//! - lights: `point`, `spot` (a `lookat` frame), `directional`, `constant`, `envmap`
//!   (the image written as an EXR, the rotation as a matrix);
//! - camera: `perspective` with `fov_axis` (`smaller` for photonlab's own cameras) and the
//!   `near_clip` that one-sided faces need ([`sidedness`]); film and sampler from the
//!   scene's hints or the export options, as `$width`, `$height`, `$spp` defaults.
//!
//! Approximated, with a warning in [`Exported::notes`]: a backdrop that is seen but does
//! not light (the seed's `background_color`: left out, black in Mitsuba) and the seed's
//! Phong lobe ([`materials`]). Refused, with the reason: what Mitsuba cannot express, an
//! orthographic camera and one-sided faces that some ray could meet from behind.
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use glam::Vec3;

use super::desc::{FovAxis, LightDesc, Projection, SceneDesc, TriangleDesc};

mod closed;
#[cfg(test)]
pub mod equivalent;
mod files;
mod materials;
mod node;
mod sidedness;
#[cfg(test)]
mod tests;

use files::Files;
use node::{Node, boolean, float, integer, point, rgb, string, vector};

/// Segments of the annuli that close a ring's ends (the walls are analytic cylinders).
const RING_SEGMENTS: usize = 1024;

/// Film and sampler of the exported file (written as `<default>`s, so `-D width=..`
/// changes them without editing it).
#[derive(Clone, Copy, Debug)]
pub struct ExportOptions {
    /// Film width and height; `None`: the scene's hint, else 256 × 256.
    pub resolution: Option<(u32, u32)>,
    /// Samples per pixel; `None`: the scene's hint, else 64.
    pub spp: Option<u32>,
}

/// What an export wrote.
#[derive(Clone, Debug)]
pub struct Exported {
    pub xml: PathBuf,
    /// The meshes and images beside it.
    pub files: Vec<PathBuf>,
    /// What the reader should know (a near clip added for one-sided faces...).
    pub notes: Vec<String>,
}

/// Loads `scene` (any format photonlab reads) and writes it to `out` as Mitsuba 3 XML.
pub fn export_file(scene: &Path, out: &Path, opts: &ExportOptions) -> Result<Exported> {
    let desc = super::load::load_scene(scene)?;
    let source = scene.file_name().map_or_else(|| scene.display().to_string(), |n| n.to_string_lossy().into_owned());
    export(&desc, &source, out, opts).with_context(|| format!("exporting {} to Mitsuba 3 XML", scene.display()))
}

/// Writes `desc` to `out` as Mitsuba 3 XML with its meshes and images in the folder
/// `out` without its extension; `source` names the scene in the file's header comment.
pub fn export(desc: &SceneDesc, source: &str, out: &Path, opts: &ExportOptions) -> Result<Exported> {
    let (w, h) = opts.resolution.or(desc.hints.resolution).unwrap_or((256, 256));
    let spp = opts.spp.or(desc.hints.spp).unwrap_or(64);
    let mut notes = Vec::new();
    if desc.background != Vec3::ZERO {
        notes.push(format!(
            "warning: the scene's background {:?} is seen by rays that miss but lights nothing; Mitsuba has no such backdrop (an environment emitter both shows and lights), so the file has none: where photonlab shows the backdrop, Mitsuba shows black (scripts/mitsuba_reference/seed_reference.py adds it as a second pass)",
            desc.background
        ));
    }
    let clip = sidedness::near_clip(desc, w, h)?;
    if let Some(c) = clip {
        notes.push(format!("one-sided faces the camera sees from behind are clipped from camera rays: near_clip {c}"));
    }
    let mut files = Files::new(out);
    let mut scene = Node::new("scene").attr("version", "3.0.0").comment(format!(
        " Written by `photonlab export-mitsuba` from {source}: the same scene for Mitsuba 3 (docs/mitsuba_scenes.md, \"Export\"). Meshes and images in {}/. ",
        out.file_stem().map_or("".into(), |s| s.to_string_lossy())
    ));
    for (name, value) in [("spp", spp), ("width", w), ("height", h)] {
        scene = scene.child(Node::new("default").attr("name", name).attr("value", value.to_string()));
    }
    scene = scene.child(Node::plugin("integrator", "path").child(integer("max_depth", -1)));
    scene = scene.child(sensor(desc, clip)?);

    // One BSDF per material that a shape uses, referenced by id.
    let used = used_materials(desc);
    let mut ids = vec![String::new(); desc.materials.len()];
    for (k, m) in desc.materials.iter().enumerate().filter(|(k, _)| used[*k]) {
        ids[k] = unique_id(&m.name, k, &ids);
        scene = scene.child(materials::bsdf(m, &ids[k], &desc.textures, &mut files, &mut notes)?);
    }
    for (k, group) in triangle_groups(desc) {
        let m = &desc.materials[k.0 as usize];
        let uv = matches!(m.diffuse, super::desc::Albedo::Texture(_));
        let name = format!("{}{}", ids[k.0 as usize], if k.1 { "_smooth" } else { "" });
        let file = files.ply(&name, &group, uv, k.1)?;
        let mut shape = Node::plugin("shape", "ply").child(string("filename", &file));
        if !k.1 {
            shape = shape.child(boolean("face_normals", true));
        }
        shape = shape.child(Node::new("ref").attr("id", &ids[k.0 as usize]));
        if m.emitted.max_element() > 0.0 {
            shape = shape.child(Node::plugin("emitter", "area").child(rgb("radiance", m.emitted)));
        }
        scene = scene.child(shape);
    }
    for s in &desc.spheres {
        let r = Node::new("ref").attr("id", &ids[s.material as usize]);
        scene = scene.child(Node::plugin("shape", "sphere").child(point("center", s.center)).child(float("radius", s.radius)).child(r));
    }
    for (k, ring) in desc.rings.iter().enumerate() {
        scene = scene.children(ring_shapes(ring, k, &ids[ring.material as usize], &mut files)?);
    }
    for l in &desc.lights {
        scene = scene.child(light(l, &mut files)?);
    }
    let text = scene.to_document();
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    std::fs::write(out, text).with_context(|| format!("writing {}", out.display()))?;
    Ok(Exported { xml: out.to_path_buf(), files: files.written, notes })
}

/// Which materials some shape uses.
fn used_materials(desc: &SceneDesc) -> Vec<bool> {
    let mut used = vec![false; desc.materials.len()];
    let ms = desc.triangles.iter().map(|t| t.material).chain(desc.spheres.iter().map(|s| s.material)).chain(desc.rings.iter().map(|r| r.material));
    for m in ms {
        if let Some(u) = used.get_mut(m as usize) {
            *u = true;
        }
    }
    used
}

/// A BSDF id from a material name: letters, digits, `_` and `-` kept, the rest `_`,
/// made unique.
fn unique_id(name: &str, index: usize, taken: &[String]) -> String {
    let mut id: String = name.chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '_' { c } else { '_' }).collect();
    if id.is_empty() || id.starts_with(|c: char| c.is_ascii_digit() || c == '-') {
        id = format!("m{index}_{id}");
    }
    if taken.contains(&id) {
        id = format!("{id}_{index}");
    }
    id
}

/// Triangles grouped by (material, has shading normals), in material order.
fn triangle_groups(desc: &SceneDesc) -> Vec<((u32, bool), Vec<&TriangleDesc>)> {
    let mut groups: std::collections::BTreeMap<(u32, bool), Vec<&TriangleDesc>> = Default::default();
    for t in &desc.triangles {
        groups.entry((t.material, t.normals.is_some())).or_default().push(t);
    }
    groups.into_iter().collect()
}

fn sensor(desc: &SceneDesc, clip: Option<f32>) -> Result<Node> {
    let c = &desc.camera;
    let (fov, axis, own_clip) = match c.projection {
        Projection::Perspective { fov_deg } => (fov_deg, FovAxis::Smaller, 0.0),
        Projection::PerspectiveAxis { fov_deg, fov_axis, near_clip } => (fov_deg, fov_axis, near_clip),
        Projection::Orthographic { .. } => bail!("an orthographic camera: photonlab's Mitsuba loader reads `perspective` sensors only"),
    };
    let axis = match axis {
        FovAxis::X => "x",
        FovAxis::Y => "y",
        FovAxis::Diagonal => "diagonal",
        FovAxis::Smaller => "smaller",
        FovAxis::Larger => "larger",
    };
    // photonlab's own cameras start rays at the eye; Mitsuba's nearest is its default
    // near clip, 0.01 (geometry nearer than that to the eye is not seen in either file
    // photonlab reads back).
    let near = clip.unwrap_or(0.0).max(own_clip).max(if own_clip > 0.0 { 0.0 } else { 1e-2 });
    let sampler = Node::plugin("sampler", "independent").child(Node::new("integer").attr("name", "sample_count").attr("value", "$spp"));
    let film = Node::plugin("film", "hdrfilm")
        .child(Node::new("integer").attr("name", "width").attr("value", "$width"))
        .child(Node::new("integer").attr("name", "height").attr("value", "$height"))
        .child(string("pixel_format", "rgb"))
        .child(Node::plugin("rfilter", "box"));
    Ok(Node::plugin("sensor", "perspective")
        .child(float("fov", fov))
        .child(string("fov_axis", axis))
        .child(float("near_clip", near))
        .child(node::look_at("to_world", c.position, c.look_at, c.up))
        .child(sampler)
        .child(film))
}

fn light(l: &LightDesc, files: &mut Files) -> Result<Node> {
    Ok(match l {
        LightDesc::Point { position, intensity } => Node::plugin("emitter", "point").child(point("position", *position)).child(rgb("intensity", *intensity)),
        LightDesc::Spot { position, direction, intensity, cutoff_deg, beam_width_deg } => {
            let up = if direction.cross(Vec3::Y).length_squared() > 1e-6 { Vec3::Y } else { Vec3::Z };
            Node::plugin("emitter", "spot")
                .child(node::look_at("to_world", *position, *position + *direction, up))
                .child(rgb("intensity", *intensity))
                .child(float("cutoff_angle", *cutoff_deg))
                .child(float("beam_width", *beam_width_deg))
        }
        LightDesc::Directional { direction, irradiance } => {
            Node::plugin("emitter", "directional").child(vector("direction", *direction)).child(rgb("irradiance", *irradiance))
        }
        LightDesc::Environment { radiance } => Node::plugin("emitter", "constant").child(rgb("radiance", *radiance)),
        LightDesc::EnvironmentMap { image, scale, to_world, .. } => {
            let file = files.image(image, 1.0)?;
            Node::plugin("emitter", "envmap").child(string("filename", &file)).child(float("scale", *scale)).child(node::matrix3("to_world", *to_world))
        }
    })
}

/// The seed's ring: analytic outer and inner walls (`cylinder`, the inner one's normals
/// flipped toward the axis) and meshed top and bottom annuli, whose outer edge is
/// circumscribed about the wall so no crack opens between them.
fn ring_shapes(r: &super::desc::RingDesc, k: usize, id: &str, files: &mut Files) -> Result<Vec<Node>> {
    let (lo, hi) = (r.center - Vec3::Y * (r.height * 0.5), r.center + Vec3::Y * (r.height * 0.5));
    let wall = |radius: f32, flip: bool| {
        let mut n = Node::plugin("shape", "cylinder").child(point("p0", lo)).child(point("p1", hi)).child(float("radius", radius));
        if flip {
            n = n.child(boolean("flip_normals", true));
        }
        n.child(Node::new("ref").attr("id", id))
    };
    let mut out = vec![wall(r.r_out, false), wall(r.r_in, true)];
    for (name, y, up) in [("top", hi.y, true), ("bottom", lo.y, false)] {
        let tris = annulus(r, y, up);
        let refs: Vec<&TriangleDesc> = tris.iter().collect();
        let file = files.ply(&format!("ring{k}_{name}"), &refs, false, false)?;
        out.push(Node::plugin("shape", "ply").child(string("filename", &file)).child(boolean("face_normals", true)).child(Node::new("ref").attr("id", id)));
    }
    Ok(out)
}

/// A flat annulus at height `y` facing +y (`up`) or −y, as triangles.
fn annulus(r: &super::desc::RingDesc, y: f32, up: bool) -> Vec<TriangleDesc> {
    let n = RING_SEGMENTS;
    let r_out = r.r_out / (std::f32::consts::PI / n as f32).cos();
    let at = |radius: f32, i: usize| {
        let a = (i % n) as f32 * std::f32::consts::TAU / n as f32;
        Vec3::new(r.center.x + radius * a.cos(), y, r.center.z + radius * a.sin())
    };
    let mut out = Vec::with_capacity(2 * n);
    for i in 0..n {
        let (a, b, c, d) = (at(r.r_in, i), at(r.r_in, i + 1), at(r_out, i + 1), at(r_out, i));
        // With the angle turning from +x toward +z, (b − a) × (c − b) points along +y.
        for p in [[a, b, c], [a, c, d]] {
            let p = if up { p } else { [p[0], p[2], p[1]] };
            out.push(TriangleDesc { p, uv: [glam::Vec2::ZERO; 3], material: r.material, two_sided: true, normals: None });
        }
    }
    out
}

/// `photonlab export-mitsuba SCENE OUT.xml [--size W H] [--spp N]`.
pub fn command(scene: &Path, out: &Path, size: Option<&[u32]>, spp: Option<u32>) -> Result<()> {
    let resolution = match size {
        Some(&[w, h]) if w > 0 && h > 0 => Some((w, h)),
        Some(s) => bail!("--size {s:?}: two sizes > 0"),
        None => None,
    };
    let e = export_file(scene, out, &ExportOptions { resolution, spp })?;
    println!("wrote {} and {} file(s) beside it", e.xml.display(), e.files.len());
    for n in &e.notes {
        println!("note: {n}");
    }
    Ok(())
}
