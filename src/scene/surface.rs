//! The scattering a material adds to its Lambertian base, as scene files describe it:
//! the seed's mirror / Phong lobe, smooth and rough dielectrics (glass), thin dielectric
//! sheets (a window pane), and smooth or rough GGX conductors (metals).
//!
//! A material is `diffuse`/π plus one of these [`Surface`]s. Index-of-refraction values
//! are real (`ior`, the interior's, over `ext_ior`, the exterior's); conductors take a
//! complex index η + iκ per RGB channel, or a named preset ([`conductor_preset`]).
//! Roughness is the GGX α of Trowbridge & Reitz (1975) / Walter et al. (2007), isotropic.
use glam::Vec3;
use serde::{Deserialize, Serialize};

/// The non-Lambertian part of a material.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub enum Surface {
    /// The seed's lobe: `reflective`·δ(mirror), made a normalised Phong lobe when
    /// `roughness > 0` (see [`crate::material::phong_exponent`]).
    #[default]
    Seed,
    /// A smooth dielectric interface (Fresnel reflection and Snell refraction).
    Dielectric(DielectricDesc),
    /// A thin dielectric sheet: reflection and straight-through transmission with the
    /// sheet's inter-reflections summed.
    ThinDielectric(DielectricDesc),
    /// A rough dielectric interface (Walter et al. 2007), GGX roughness `alpha`.
    RoughDielectric { dielectric: DielectricDesc, alpha: f32 },
    /// A conductor: Fresnel reflection with complex index η + iκ; `alpha = 0` is a smooth
    /// (mirror) conductor, `alpha > 0` a GGX microfacet conductor.
    Conductor(ConductorDesc),
}

/// The indices and tints of a dielectric interface.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DielectricDesc {
    /// Interior index of refraction (the side the normal points away from).
    pub ior: f32,
    /// Exterior index of refraction.
    pub ext_ior: f32,
    /// Tint of the reflected light (1 for physical glass).
    pub reflectance: Vec3,
    /// Tint of the transmitted light (1 for physical glass).
    pub transmittance: Vec3,
}

impl Default for DielectricDesc {
    fn default() -> Self {
        DielectricDesc { ior: 1.5, ext_ior: 1.0, reflectance: Vec3::ONE, transmittance: Vec3::ONE }
    }
}

/// A conductor's complex index of refraction and roughness.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ConductorDesc {
    /// Real part of the index, per RGB channel.
    pub eta: Vec3,
    /// Imaginary part (absorption), per RGB channel.
    pub k: Vec3,
    /// GGX α; 0 = a smooth (Fresnel mirror) conductor.
    pub alpha: f32,
    /// A tint multiplying the Fresnel reflectance (1 for a physical metal).
    pub reflectance: Vec3,
}

impl Default for ConductorDesc {
    /// A perfect mirror conductor (κ → ∞ gives F = 1; Mitsuba's `none` preset).
    fn default() -> Self {
        ConductorDesc { eta: Vec3::ZERO, k: Vec3::ONE, alpha: 0.0, reflectance: Vec3::ONE }
    }
}

impl Surface {
    /// Whether the surface transmits light (a dielectric of some kind).
    pub fn transmits(&self) -> bool {
        matches!(self, Surface::Dielectric(_) | Surface::ThinDielectric(_) | Surface::RoughDielectric { .. })
    }

    /// Range checks, as `(field, message)`.
    pub fn check(&self) -> Result<(), (&'static str, String)> {
        let dielectric = |d: &DielectricDesc| -> Result<(), (&'static str, String)> {
            for (field, v) in [("ior", d.ior), ("ext_ior", d.ext_ior)] {
                if !(v.is_finite() && v > 0.0) {
                    return Err((field, format!("`{field}` must be a finite number > 0, found {v}")));
                }
            }
            for (field, c) in [("reflectance", d.reflectance), ("transmittance", d.transmittance)] {
                if !c.is_finite() || c.min_element() < 0.0 {
                    return Err((field, format!("`{field}` must be finite and >= 0, found {c:?}")));
                }
            }
            Ok(())
        };
        let alpha = |a: f32| -> Result<(), (&'static str, String)> {
            if a.is_finite() && a >= 0.0 { Ok(()) } else { Err(("roughness", format!("roughness must be finite and >= 0, found {a}"))) }
        };
        match self {
            Surface::Seed => Ok(()),
            Surface::Dielectric(d) | Surface::ThinDielectric(d) => dielectric(d),
            Surface::RoughDielectric { dielectric: d, alpha: a } => dielectric(d).and_then(|_| alpha(*a)),
            Surface::Conductor(c) => {
                for (field, v) in [("eta", c.eta), ("k", c.k), ("reflectance", c.reflectance)] {
                    if !v.is_finite() || v.min_element() < 0.0 {
                        return Err((field, format!("`{field}` must be finite and >= 0, found {v:?}")));
                    }
                }
                alpha(c.alpha)
            }
        }
    }
}

/// The conductor presets, as RGB (η, κ): the values Mitsuba 3's RGB variants use for its
/// named materials (its tabulated spectra reduced to linear sRGB), so that a metal named
/// in a scene looks the same in both renderers.
pub const CONDUCTOR_PRESETS: &[(&str, [f32; 3], [f32; 3])] = &[("none", [0.0, 0.0, 0.0], [1.0, 1.0, 1.0])];

/// The (η, κ) of a named conductor preset, or `None` with the list of names.
pub fn conductor_preset(name: &str) -> Option<(Vec3, Vec3)> {
    CONDUCTOR_PRESETS.iter().find(|p| p.0 == name).map(|p| (Vec3::from(p.1), Vec3::from(p.2)))
}

/// The names [`conductor_preset`] knows, for error messages.
pub fn conductor_preset_names() -> Vec<&'static str> {
    CONDUCTOR_PRESETS.iter().map(|p| p.0).collect()
}
