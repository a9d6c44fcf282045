//! [`MaterialDesc`] → a Mitsuba 3 BSDF element: the inverse of the loader's table
//! (`src/scene/mitsuba/bsdfs.rs`), so that the XML reads back as the material written.
//!
//! | photonlab | Mitsuba |
//! |---|---|
//! | diffuse only | `diffuse` (`bitmap` for a texture) |
//! | the seed's mirror (`reflective`, roughness 0) | `conductor` `none` with `specular_reflectance` (Fresnel with κ → ∞ is 1: the same mirror) |
//! | [`Surface::Conductor`] | `conductor` / `roughconductor` (`material` when η, κ are a preset's, else `eta`, `k`; GGX) |
//! | [`Surface::Dielectric`], `ThinDielectric`, `RoughDielectric` | `dielectric`, `thindielectric`, `roughdielectric` (GGX) |
//! | diffuse + one of the above | `blendbsdf`: diffuse/(1−w) and the lobe's tints/w, weight w |
//! | both sides (`front_only: false`) | wrapped in `twosided` (dielectrics are two-sided by nature) |
//!
//! | the seed's Phong lobe (`reflective`, roughness > 0) | approximated, with a note: a Beckmann `roughconductor` `none` of alpha = the seed's roughness (the Phong exponent's equal-width Beckmann alpha) |
//!
//! Refused: a one-sided dielectric (Mitsuba's dielectrics have no back to blacken).
use anyhow::{Result, bail};
use glam::Vec3;

use super::files::Files;
use super::node::{Node, float, rgb, string};
use crate::scene::desc::{Albedo, MaterialDesc, Texture};
use crate::scene::surface::{CONDUCTOR_PRESETS, ConductorDesc, DielectricDesc, Surface};

/// The material's BSDF element with the given `id` (its emission is the shape's).
pub fn bsdf(m: &MaterialDesc, id: &str, textures: &[Texture], files: &mut Files, notes: &mut Vec<String>) -> Result<Node> {
    let what = || format!("material `{}`", m.name);
    let lobe = match &m.surface {
        Surface::Seed if m.reflective.max_element() <= 0.0 => None,
        Surface::Seed if m.roughness > 0.0 => {
            notes.push(format!(
                "{}: the seed's normalised Phong lobe (reflective {:?}, exponent {}) has no Mitsuba 3 BSDF; written as the closest one, a Beckmann `roughconductor` `none` of alpha {} tinted by `reflective` (the Phong exponent n and Beckmann alpha of equal highlight width, alpha = sqrt(2 / (n + 2)): Walter et al. 2007, §5.2). It differs in the lobe's shape away from its peak and in Smith masking-shadowing, which darkens grazing angles",
                what(),
                m.reflective,
                crate::material::phong_exponent(m.roughness).unwrap_or(0.0),
                m.roughness
            ));
            return phong(m, id, textures, files);
        }
        Surface::Seed => Some(Surface::Conductor(ConductorDesc { reflectance: m.reflective, ..ConductorDesc::default() })),
        s => Some(s.clone()),
    };
    let transmits = lobe.as_ref().is_some_and(Surface::transmits);
    if transmits && m.front_only {
        bail!("{}: a one-sided dielectric (Mitsuba's dielectrics scatter from both sides)", what());
    }
    let albedo_max = albedo_max(m, textures);
    Ok(sided(m, transmits, combine(m, lobe, albedo_max, transmits, textures, files)?).attr("id", id))
}

/// The seed's Phong lobe as a Beckmann `none` conductor of the same highlight width (see
/// the note [`bsdf`] writes).
fn phong(m: &MaterialDesc, id: &str, textures: &[Texture], files: &mut Files) -> Result<Node> {
    let lobe = Surface::Conductor(ConductorDesc { reflectance: m.reflective, alpha: m.roughness, ..ConductorDesc::default() });
    let albedo_max = albedo_max(m, textures);
    let node = combine(m, Some(lobe), albedo_max, false, textures, files)?;
    Ok(sided(m, false, beckmann(node)).attr("id", id))
}

/// `distribution="ggx"` made `beckmann` in a BSDF tree.
fn beckmann(mut n: Node) -> Node {
    for c in &mut n.children {
        if c.tag == "string" && c.attrs.iter().any(|(k, v)| *k == "name" && v == "distribution") {
            *c = string("distribution", "beckmann");
        }
    }
    n.children = n.children.into_iter().map(beckmann).collect();
    n
}

/// The largest channel of the material's albedo, `None` for black.
fn albedo_max(m: &MaterialDesc, textures: &[Texture]) -> Option<f32> {
    match &m.diffuse {
        Albedo::Constant(c) => Some(c.max_element()).filter(|&x| x > 0.0),
        Albedo::Texture(t) => Some(textures.get(*t as usize).map_or(0.0, |t| t.texels.iter().fold(0.0f32, |a, x| a.max(x.max_element())))),
    }
}

/// Both sides unless the material is front-only (dielectrics are two-sided by nature).
fn sided(m: &MaterialDesc, transmits: bool, node: Node) -> Node {
    if m.front_only || transmits { node } else { Node::plugin("bsdf", "twosided").child(node) }
}

/// The diffuse base and the lobe, blended where both are present.
fn combine(m: &MaterialDesc, lobe: Option<Surface>, albedo_max: Option<f32>, transmits: bool, textures: &[Texture], files: &mut Files) -> Result<Node> {
    Ok(match (lobe, albedo_max) {
        (None, _) => diffuse(m, 1.0, textures, files)?,
        (Some(l), None) => lobe_node(&l, 1.0),
        (Some(l), Some(d_max)) => {
            // Mitsuba weighs the first BSDF by 1 − w and the second by w. w is chosen to
            // keep both reflectances within 1 where that is possible (the diffuse part
            // first: a conductor's tint may exceed 1, a diffuse albedo should not).
            let tint_max = tints(&l).max_element();
            let mut w = tint_max.clamp(0.05, 0.95);
            if d_max > 1.0 - w {
                w = (1.0 - d_max).max(0.05);
            }
            let base = diffuse(m, 1.0 / (1.0 - w), textures, files)?;
            let base = if transmits { Node::plugin("bsdf", "twosided").child(base) } else { base };
            Node::plugin("bsdf", "blendbsdf").child(float("weight", w)).child(base).child(lobe_node(&l, 1.0 / w))
        }
    })
}

/// The reflectance and transmittance tints of a lobe (their largest channel sets the blend
/// weight).
fn tints(s: &Surface) -> Vec3 {
    match s {
        Surface::Conductor(c) => c.reflectance,
        Surface::Dielectric(d) | Surface::ThinDielectric(d) | Surface::RoughDielectric { dielectric: d, .. } => d.reflectance.max(d.transmittance),
        Surface::Seed => Vec3::ZERO,
    }
}

/// A `diffuse` BSDF of the material's albedo times `scale`.
fn diffuse(m: &MaterialDesc, scale: f32, textures: &[Texture], files: &mut Files) -> Result<Node> {
    let reflectance = match &m.diffuse {
        Albedo::Constant(c) => rgb("reflectance", *c * scale),
        Albedo::Texture(t) => {
            let tex = textures.get(*t as usize).ok_or_else(|| anyhow::anyhow!("material `{}`: texture {t} does not exist", m.name))?;
            files.bitmap("reflectance", tex, scale)?
        }
    };
    Ok(Node::plugin("bsdf", "diffuse").child(reflectance))
}

fn lobe_node(s: &Surface, scale: f32) -> Node {
    match s {
        Surface::Conductor(c) => conductor(c, scale),
        Surface::Dielectric(d) => dielectric("dielectric", d, scale),
        Surface::ThinDielectric(d) => dielectric("thindielectric", d, scale),
        Surface::RoughDielectric { dielectric: d, alpha } => dielectric("roughdielectric", d, scale).children(ggx(*alpha)),
        Surface::Seed => Node::plugin("bsdf", "diffuse").child(rgb("reflectance", Vec3::ZERO)),
    }
}

fn ggx(alpha: f32) -> [Node; 2] {
    [string("distribution", "ggx"), float("alpha", alpha)]
}

fn conductor(c: &ConductorDesc, scale: f32) -> Node {
    let ty = if c.alpha > 0.0 { "roughconductor" } else { "conductor" };
    let mut n = Node::plugin("bsdf", ty);
    match CONDUCTOR_PRESETS.iter().find(|p| Vec3::from(p.1) == c.eta && Vec3::from(p.2) == c.k) {
        Some(p) => n = n.child(string("material", p.0)),
        None => n = n.child(rgb("eta", c.eta)).child(rgb("k", c.k)),
    }
    let tint = c.reflectance * scale;
    if tint != Vec3::ONE {
        n = n.child(rgb("specular_reflectance", tint));
    }
    if c.alpha > 0.0 {
        n = n.children(ggx(c.alpha));
    }
    n
}

fn dielectric(ty: &str, d: &DielectricDesc, scale: f32) -> Node {
    let mut n = Node::plugin("bsdf", ty).child(float("int_ior", d.ior)).child(float("ext_ior", d.ext_ior));
    for (name, tint) in [("specular_reflectance", d.reflectance * scale), ("specular_transmittance", d.transmittance * scale)] {
        if tint != Vec3::ONE {
            n = n.child(rgb(name, tint));
        }
    }
    n
}
