//! Mitsuba 3 BSDFs → [`MaterialDesc`]: a Lambertian base (`diffuse`) plus one
//! [`Surface`] lobe, one-sided unless wrapped in `twosided` (Mitsuba's BSDFs other than
//! the dielectrics are black seen from behind: [`MaterialDesc::front_only`]).
//!
//! | Mitsuba | photonlab |
//! |---|---|
//! | `diffuse` (reflectance: rgb, uniform spectrum, bitmap, checkerboard) | `diffuse`, front only |
//! | `twosided` (one nested BSDF) | the nested one, both sides |
//! | `conductor`, `roughconductor` (material preset or eta/k, alpha) | [`Surface::Conductor`], front only |
//! | `dielectric`, `thindielectric`, `roughdielectric` (int_ior/ext_ior by value or name) | [`Surface::Dielectric`] / `ThinDielectric` / `RoughDielectric` |
//! | `blendbsdf` of a `diffuse` and one other | diffuse·(1−w) + the other's tints·w (or the other way round, as nested) |
//! | `mask` | the nested BSDF; the opacity is skipped with a warning |
//!
//! Roughness: photonlab's microfacet lobes are isotropic GGX. Mitsuba's default
//! distribution is Beckmann; a Beckmann α is drawn as a GGX of the same α, and anisotropic
//! `alpha_u`/`alpha_v` as their geometric mean, each with a warning.
use anyhow::Result;
use glam::Vec3;

use super::Builder;
use super::props::{Obj, Spectrum};
use super::xml::Element;
use crate::scene::desc::{Albedo, MaterialDesc};
use crate::scene::surface::{ConductorDesc, DielectricDesc, Surface, conductor_preset, conductor_preset_names};

/// The BSDF types photonlab reads.
pub const SUPPORTED: &[&str] = &["diffuse", "twosided", "conductor", "roughconductor", "dielectric", "thindielectric", "roughdielectric", "blendbsdf", "mask"];

/// Mitsuba 3's named indices of refraction (include/mitsuba/render/ior.h).
const IOR_TABLE: &[(&str, f32)] = &[
    ("vacuum", 1.0),
    ("helium", 1.000036),
    ("hydrogen", 1.000132),
    ("air", 1.000277),
    ("carbon dioxide", 1.00045),
    ("water", 1.3330),
    ("acetone", 1.36),
    ("ethanol", 1.361),
    ("carbon tetrachloride", 1.461),
    ("glycerol", 1.4729),
    ("benzene", 1.501),
    ("silicone oil", 1.52045),
    ("bromine", 1.661),
    ("water ice", 1.31),
    ("fused quartz", 1.458),
    ("pyrex", 1.470),
    ("acrylic glass", 1.49),
    ("polypropylene", 1.49),
    ("bk7", 1.5046),
    ("sodium chloride", 1.544),
    ("amber", 1.55),
    ("pet", 1.5750),
    ("diamond", 2.419),
];

/// A BSDF element as a material (emission unset).
pub fn material(b: &mut Builder, el: &Element) -> Result<MaterialDesc> {
    let name = el.attr("id").map_or_else(|| format!("{} at {}", el.attr("type").map_or("bsdf", |t| t.value.as_str()), el.loc.short()), |a| a.value.clone());
    let mut m = bsdf(b, el)?;
    m.name = name;
    Ok(m)
}

fn bsdf(b: &mut Builder, el: &Element) -> Result<MaterialDesc> {
    let o = Obj::new(el, b.ids)?;
    let black = Albedo::Constant(Vec3::ZERO);
    let m = match o.ty {
        "diffuse" => {
            let diffuse = match o.spectrum("reflectance")? {
                None => Albedo::Constant(Vec3::splat(0.5)),
                Some(s) => albedo(b, s, 1.0)?,
            };
            MaterialDesc { diffuse, front_only: true, ..MaterialDesc::default() }
        }
        "twosided" => {
            let nested = o.children("bsdf")?;
            match nested[..] {
                [inner] => MaterialDesc { front_only: false, ..bsdf(b, inner)? },
                [] => return Err(o.loc().error("bsdf `twosided` needs one nested <bsdf>")),
                _ => return Err(nested[1].loc.error("bsdf `twosided` with a different BSDF per side is not supported (photonlab reads one nested BSDF)")),
            }
        }
        "conductor" | "roughconductor" => {
            let (eta, k) = conductor_index(&o)?;
            let reflectance = o.color("specular_reflectance")?.unwrap_or(Vec3::ONE);
            let alpha = if o.ty == "roughconductor" { roughness(b, &o)? } else { 0.0 };
            MaterialDesc {
                diffuse: black,
                surface: Surface::Conductor(ConductorDesc { eta, k, alpha, reflectance }),
                front_only: true,
                ..MaterialDesc::default()
            }
        }
        "dielectric" | "thindielectric" | "roughdielectric" => {
            let d = DielectricDesc {
                ior: ior(&o, "int_ior", "bk7")?,
                ext_ior: ior(&o, "ext_ior", "air")?,
                reflectance: o.color("specular_reflectance")?.unwrap_or(Vec3::ONE),
                transmittance: o.color("specular_transmittance")?.unwrap_or(Vec3::ONE),
            };
            let surface = match o.ty {
                "dielectric" => Surface::Dielectric(d),
                "thindielectric" => Surface::ThinDielectric(d),
                _ => Surface::RoughDielectric { dielectric: d, alpha: roughness(b, &o)? },
            };
            MaterialDesc { diffuse: black, surface, front_only: false, ..MaterialDesc::default() }
        }
        "blendbsdf" => blend(b, &o)?,
        "mask" => {
            if o.param("opacity")?.is_some() {
                b.warn(format!("{}: bsdf `mask`: opacity is not supported; the surface is drawn opaque", o.loc().short()));
            }
            match o.children("bsdf")?[..] {
                [inner] => bsdf(b, inner)?,
                _ => return Err(o.loc().error("bsdf `mask` needs exactly one nested <bsdf>")),
            }
        }
        "plastic" | "roughplastic" => {
            return Err(o.loc().error(format!(
                "bsdf `{}` is not supported yet: photonlab's renderer has no coated-diffuse lobe (photonlab reads the bsdf types: {})",
                o.ty,
                SUPPORTED.join(", ")
            )));
        }
        other => return Err(o.loc().unsupported("bsdf", other, SUPPORTED)),
    };
    o.finish()?;
    if let Err((field, msg)) = m.surface.check() {
        return Err(o.loc().error(format!("{}: `{field}`: {msg}", o.what())));
    }
    Ok(m)
}

/// A reflectance as an albedo, scaled by `weight` (a texture is copied scaled).
fn albedo(b: &mut Builder, s: Spectrum, weight: f32) -> Result<Albedo> {
    Ok(match s {
        Spectrum::Color(c) => Albedo::Constant(c * weight),
        Spectrum::Texture(t) => Albedo::Texture(super::textures::texture(b, t, weight)?),
    })
}

/// `material="Au"` or `eta` + `k` (default: `none`, a perfect mirror).
fn conductor_index(o: &Obj) -> Result<(Vec3, Vec3)> {
    let material = o.string("material")?;
    let (eta, k) = (o.color("eta")?, o.color("k")?);
    match (material, eta, k) {
        (Some(m), None, None) => conductor_preset(&m.value)
            .ok_or_else(|| m.loc.error(format!("unknown conductor material `{}` (known: {})", m.value, conductor_preset_names().join(", ")))),
        (None, Some(eta), Some(k)) => Ok((eta, k)),
        (None, None, None) => conductor_preset("none").ok_or_else(|| o.loc().error("the conductor preset table has no `none`")),
        (Some(m), _, _) => Err(m.loc.error(format!("{}: give either `material` or `eta` and `k`, not both", o.what()))),
        (None, _, _) => Err(o.loc().error(format!("{}: `eta` and `k` go together", o.what()))),
    }
}

/// An index of refraction given as a number or one of Mitsuba's names.
fn ior(o: &Obj, name: &'static str, default: &str) -> Result<f32> {
    let Some(el) = o.param(name)? else {
        return Ok(IOR_TABLE.iter().find(|(n, _)| *n == default).map_or(1.5, |(_, v)| *v));
    };
    let a = el.required("value")?;
    match el.tag.as_str() {
        "float" | "integer" => super::props::numbers(a)?.first().copied().ok_or_else(|| a.loc.error(format!("`{name}` needs a number"))),
        "string" => IOR_TABLE.iter().find(|(n, _)| n.eq_ignore_ascii_case(&a.value)).map(|(_, v)| *v).ok_or_else(|| {
            let names: Vec<&str> = IOR_TABLE.iter().map(|(n, _)| *n).collect();
            a.loc.error(format!("unknown index of refraction `{}` (known: {})", a.value, names.join(", ")))
        }),
        other => Err(el.loc.error(format!("`{name}` is a <{other}>, expected <float> or <string>"))),
    }
}

/// The GGX α of a rough BSDF (see the module doc for the approximations).
fn roughness(b: &mut Builder, o: &Obj) -> Result<f32> {
    let distribution = o.string("distribution")?;
    let _ = o.boolean("sample_visible")?; // a sampling strategy: the image is the same
    match distribution.map(|d| d.value.as_str()) {
        Some("ggx") => {}
        Some("beckmann") | None => {
            b.warn(format!("{}: {}: Beckmann roughness (Mitsuba's default distribution) drawn as GGX with the same alpha", o.loc().short(), o.what()));
        }
        Some(other) => {
            let d = distribution.map_or(o.loc(), |d| &d.loc);
            return Err(d.error(format!("unknown microfacet distribution `{other}` (Mitsuba's: beckmann, ggx)")));
        }
    }
    let alpha = o.float("alpha")?;
    let (au, av) = (o.float("alpha_u")?, o.float("alpha_v")?);
    let a = match (alpha, au, av) {
        (Some(a), None, None) => a,
        (None, Some(u), Some(v)) => {
            if u != v {
                b.warn(format!("{}: {}: anisotropic alpha_u = {u}, alpha_v = {v} drawn isotropic with alpha = {}", o.loc().short(), o.what(), (u * v).sqrt()));
            }
            (u * v).sqrt()
        }
        (None, None, None) => 0.1,
        _ => return Err(o.loc().error(format!("{}: give `alpha`, or `alpha_u` and `alpha_v`", o.what()))),
    };
    if !(a.is_finite() && a >= 0.0) {
        return Err(o.loc().error(format!("{}: alpha must be finite and >= 0, found {a}", o.what())));
    }
    Ok(a)
}

/// `blendbsdf`: one `diffuse` (any sidedness wrapper aside) and one other BSDF.
fn blend(b: &mut Builder, o: &Obj) -> Result<MaterialDesc> {
    let w = match o.spectrum("weight")? {
        Some(Spectrum::Color(c)) if c.x == c.y && c.y == c.z => c.x,
        Some(Spectrum::Color(_)) => return Err(o.loc().error("bsdf `blendbsdf`: `weight` must be one number")),
        Some(Spectrum::Texture(t)) => return Err(t.loc.error("bsdf `blendbsdf`: a textured weight is not supported (give a <float>)")),
        None => return Err(o.loc().error("bsdf `blendbsdf` needs a `weight`")),
    };
    if !(0.0..=1.0).contains(&w) {
        return Err(o.loc().error(format!("bsdf `blendbsdf`: weight {w} is outside [0, 1]")));
    }
    let nested = o.children("bsdf")?;
    let [first, second] = nested[..] else {
        return Err(o.loc().error(format!("bsdf `blendbsdf` needs two nested BSDFs, found {}", nested.len())));
    };
    let is_diffuse = |m: &MaterialDesc| m.surface == Surface::Seed && m.reflective == Vec3::ZERO;
    let (m0, m1) = (bsdf(b, first)?, bsdf(b, second)?);
    // Mitsuba weighs the first by 1 − w and the second by w.
    let (diffuse, w_d, other, w_o) = match (is_diffuse(&m0), is_diffuse(&m1)) {
        (true, false) => (m0, 1.0 - w, m1, w),
        (false, true) => (m1, w, m0, 1.0 - w),
        (true, true) => {
            return Err(o.loc().error("bsdf `blendbsdf` of two diffuse BSDFs is not supported (photonlab blends a diffuse with one non-diffuse BSDF)"));
        }
        (false, false) => return Err(o.loc().error("bsdf `blendbsdf` needs a `diffuse` as one of its two BSDFs")),
    };
    if diffuse.front_only != other.front_only {
        return Err(o.loc().error("bsdf `blendbsdf`: its two BSDFs differ in sidedness (wrap both or neither in `twosided`)"));
    }
    let base = match diffuse.diffuse {
        Albedo::Constant(c) => Albedo::Constant(c * w_d),
        Albedo::Texture(t) => Albedo::Texture(super::textures::scaled_copy(b, t, w_d)),
    };
    let surface = match other.surface {
        Surface::Conductor(c) => Surface::Conductor(ConductorDesc { reflectance: c.reflectance * w_o, ..c }),
        Surface::Dielectric(d) => Surface::Dielectric(tint(d, w_o)),
        Surface::ThinDielectric(d) => Surface::ThinDielectric(tint(d, w_o)),
        Surface::RoughDielectric { dielectric, alpha } => Surface::RoughDielectric { dielectric: tint(dielectric, w_o), alpha },
        Surface::Seed => Surface::Seed,
    };
    Ok(MaterialDesc { diffuse: base, surface, front_only: diffuse.front_only, ..MaterialDesc::default() })
}

fn tint(d: DielectricDesc, w: f32) -> DielectricDesc {
    DielectricDesc { reflectance: d.reflectance * w, transmittance: d.transmittance * w, ..d }
}
