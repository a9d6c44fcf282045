//! The non-Lambertian lobes of a RON material: `dielectric` (smooth, or rough when
//! `roughness > 0`: Walter et al. 2007), `thin_dielectric` (a window pane), `conductor`
//! (Fresnel with a complex index, a named preset or η/κ per channel; GGX when
//! `roughness > 0`), each the [`Surface`] of [`crate::scene::surface`]. Roughness is the
//! GGX α (Mitsuba's `alpha` with `distribution="ggx"`).
//!
//! ```ron
//! "glass":  (dielectric: (ior: 1.5)),
//! "frosted": (dielectric: (ior: 1.5, roughness: 0.2)),
//! "pane":   (thin_dielectric: (ior: 1.5)),
//! "gold":   (conductor: (preset: "Au", roughness: 0.15)),
//! "tinted": (diffuse: (0.2, 0.1, 0.1), conductor: (eta: (0.2, 0.9, 1.1), k: (3.9, 2.5, 2.1))),
//! ```
use glam::Vec3;
use serde::Deserialize;

use super::spec::MaterialSpec;
use crate::scene::surface::{ConductorDesc, DielectricDesc, Surface, conductor_preset, conductor_preset_names};

/// `dielectric: (...)`: a smooth or rough dielectric interface (glass, water). Every field
/// is optional.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DielectricSpec {
    /// Index of refraction of the inside (the side the normal points away from). Default 1.5.
    pub ior: f32,
    /// Index of refraction of the outside. Default 1.0.
    pub ext_ior: f32,
    /// GGX α; 0 (the default) is a smooth interface, > 0 a rough one.
    pub roughness: f32,
    /// Tint of the reflected light (default white: physical glass).
    pub reflectance: Vec3,
    /// Tint of the transmitted light (default white).
    pub transmittance: Vec3,
}

impl Default for DielectricSpec {
    fn default() -> Self {
        let d = DielectricDesc::default();
        DielectricSpec { ior: d.ior, ext_ior: d.ext_ior, roughness: 0.0, reflectance: d.reflectance, transmittance: d.transmittance }
    }
}

/// `thin_dielectric: (...)`: a thin sheet (a window pane): Fresnel reflection and
/// straight-through transmission with the sheet's inter-reflections summed.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ThinDielectricSpec {
    /// Index of refraction of the sheet. Default 1.5.
    pub ior: f32,
    /// Index of refraction around it. Default 1.0.
    pub ext_ior: f32,
    /// Tint of the reflected light (default white).
    pub reflectance: Vec3,
    /// Tint of the transmitted light (default white).
    pub transmittance: Vec3,
}

impl Default for ThinDielectricSpec {
    fn default() -> Self {
        let d = DielectricDesc::default();
        ThinDielectricSpec { ior: d.ior, ext_ior: d.ext_ior, reflectance: d.reflectance, transmittance: d.transmittance }
    }
}

/// `conductor: (...)`: a metal. Give a `preset` (Mitsuba's names: `Au`, `Ag`, `Cu`, `Al`,
/// ...) or the complex index `eta` + `k` per RGB channel; neither is a perfect mirror
/// (Mitsuba's `none`).
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ConductorSpec {
    /// A named conductor (see [`crate::scene::surface::CONDUCTOR_PRESETS`]).
    pub preset: Option<String>,
    /// Real part of the index, per channel (with `k`).
    pub eta: Option<Vec3>,
    /// Imaginary part (absorption), per channel (with `eta`).
    pub k: Option<Vec3>,
    /// GGX α; 0 (the default) is a smooth Fresnel mirror.
    pub roughness: f32,
    /// A tint multiplying the Fresnel reflectance (default white: a physical metal).
    pub reflectance: Option<Vec3>,
}

/// The material's lobes as a [`Surface`], after the checks of [`MaterialSpec::check`].
/// Errors are `(field, message)` with dotted field paths (`dielectric.ior`).
pub(super) fn surface(m: &MaterialSpec) -> Result<Surface, (String, String)> {
    let nested = |prefix: &str, (field, msg): (&'static str, String)| (format!("{prefix}.{field}"), msg);
    let surface = if let Some(d) = &m.dielectric {
        let desc = DielectricDesc { ior: d.ior, ext_ior: d.ext_ior, reflectance: d.reflectance, transmittance: d.transmittance };
        if d.roughness != 0.0 || !d.roughness.is_finite() {
            Surface::RoughDielectric { dielectric: desc, alpha: d.roughness }
        } else {
            Surface::Dielectric(desc)
        }
    } else if let Some(d) = &m.thin_dielectric {
        Surface::ThinDielectric(DielectricDesc { ior: d.ior, ext_ior: d.ext_ior, reflectance: d.reflectance, transmittance: d.transmittance })
    } else if let Some(c) = &m.conductor {
        let (eta, k) = match (&c.preset, c.eta, c.k) {
            (Some(name), None, None) => conductor_preset(name).ok_or_else(|| {
                ("conductor.preset".to_string(), format!("unknown conductor preset `{name}` (known: {})", conductor_preset_names().join(", ")))
            })?,
            (None, Some(eta), Some(k)) => (eta, k),
            (None, None, None) => (ConductorDesc::default().eta, ConductorDesc::default().k),
            (Some(_), _, _) => return Err(("conductor.preset".into(), "give `preset` or `eta` and `k`, not both".into())),
            (None, Some(_), None) => return Err(("conductor.eta".into(), "`eta` needs `k` (the complex index is eta + i k)".into())),
            (None, None, Some(_)) => return Err(("conductor.k".into(), "`k` needs `eta` (the complex index is eta + i k)".into())),
        };
        Surface::Conductor(ConductorDesc { eta, k, alpha: c.roughness, reflectance: c.reflectance.unwrap_or(Vec3::ONE) })
    } else {
        return Ok(Surface::Seed);
    };
    let prefix = match &surface {
        Surface::Dielectric(_) | Surface::RoughDielectric { .. } => "dielectric",
        Surface::ThinDielectric(_) => "thin_dielectric",
        _ => "conductor",
    };
    surface.check().map_err(|e| nested(prefix, e))?;
    Ok(surface)
}

impl MaterialSpec {
    /// How the lobes combine (see the module doc of [`super::spec`]); errors name the field.
    pub(super) fn check_lobes(&self) -> Result<(), (&'static str, String)> {
        let given: Vec<&'static str> = [
            ("reflective", self.reflective.is_some()),
            ("dielectric", self.dielectric.is_some()),
            ("thin_dielectric", self.thin_dielectric.is_some()),
            ("conductor", self.conductor.is_some()),
        ]
        .into_iter()
        .filter_map(|(n, g)| g.then_some(n))
        .collect();
        if given.len() > 1 {
            return Err((
                given[1],
                format!("give at most one of `reflective`, `dielectric`, `thin_dielectric` and `conductor`, found {}", given.join(" and ")),
            ));
        }
        let Some(&lobe) = given.first() else { return Ok(()) };
        if lobe == "reflective" {
            return Ok(());
        }
        if self.roughness != 0.0 {
            return Err((
                "roughness",
                format!("the top-level `roughness` is the seed mirror's Phong lobe; a {lobe}'s roughness goes inside it: `{lobe}: (roughness: ..)`"),
            ));
        }
        let transmits = lobe != "conductor";
        if transmits {
            for (field, given) in [("diffuse", self.diffuse.is_some()), ("texture", self.texture.is_some())] {
                if given {
                    return Err((
                        field,
                        format!(
                            "`{field}` with a `{lobe}`: a diffuse base under a dielectric coat is a plastic, which photonlab does not provide; drop `{field}`"
                        ),
                    ));
                }
            }
            if self.one_sided {
                return Err(("one_sided", format!("a `{lobe}` scatters from both sides by nature (light enters and leaves through it); drop `one_sided`")));
            }
        }
        Ok(())
    }
}

/// The warning for a `diffuse` + `conductor` material whose albedo and metal tint add up
/// past 1 in a channel: the metal's Fresnel reflectance tends to 1 at grazing angles, so
/// there the two lobes reflect more than they receive. Kept as written (a warning, not a
/// clamp: the metal's tint is usually meant).
pub(super) fn excess_reflectance(m: &crate::scene::desc::MaterialDesc, textures: &[crate::scene::desc::Texture]) -> Option<String> {
    let Surface::Conductor(c) = &m.surface else { return None };
    let albedo = match &m.diffuse {
        crate::scene::desc::Albedo::Constant(d) => *d,
        crate::scene::desc::Albedo::Texture(t) => textures.get(*t as usize).map_or(Vec3::ZERO, |t| t.texels.iter().fold(Vec3::ZERO, |a, &x| a.max(x))),
    };
    let sum = albedo + c.reflectance;
    (sum.max_element() > 1.0).then(|| {
        format!("diffuse {albedo:?} + conductor reflectance {:?} exceeds 1 (not energy-conserving where the metal's Fresnel reflectance nears 1, at grazing angles); kept as written", c.reflectance)
    })
}
