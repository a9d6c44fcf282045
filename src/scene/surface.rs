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
/// in a scene looks the same in both renderers. Read from Mitsuba 3.9.1 `scalar_rgb` by
/// `python scripts/mitsuba_presets/conductors.py` (each name loaded as a `conductor` and
/// its `eta.value` / `k.value` read with `mi.traverse`); every name of Mitsuba's
/// `conductor` documentation that version loads. `none` is a perfect mirror.
pub const CONDUCTOR_PRESETS: &[(&str, [f32; 3], [f32; 3])] = &[
    ("none", [0.0, 0.0, 0.0], [1.0, 1.0, 1.0]),
    ("a-C", [2.94405, 2.22714, 1.96816], [0.887465, 0.799299, 0.81529]),
    ("Ag", [0.155276, 0.116728, 0.138388], [4.82835, 3.12222, 2.1469]),
    ("Al", [1.6575, 0.880405, 0.521244], [9.22381, 6.2695, 4.837]),
    ("Au", [0.143036, 0.375307, 1.44205], [3.983, 2.38556, 1.60336]),
    ("Be", [4.18501, 3.18503, 2.78406], [3.83547, 3.01012, 2.86899]),
    ("Cr", [4.36967, 2.91651, 1.6549], [5.20655, 4.23131, 3.7547]),
    ("CsI", [2.1449, 1.70232, 1.66243], [0.0, 0.0, 0.0]),
    ("Cu", [0.201005, 0.92375, 1.10222], [3.91326, 2.45305, 2.14209]),
    ("Cu2O", [3.55177, 2.94987, 2.75188], [0.114207, 0.193897, 0.606134]),
    ("CuO", [3.24754, 2.44781, 2.21022], [0.52109, 0.570031, 0.722179]),
    ("d-C", [2.70872, 2.31883, 2.2289], [0.0, 0.0, 0.0]),
    ("Hg", [2.39894, 1.44003, 0.90957], [6.32759, 4.37192, 3.42176]),
    ("HgTe", [4.77904, 3.2312, 2.6599], [1.63161, 1.58081, 1.72929]),
    ("Ir", [3.0863, 2.08219, 1.61791], [5.59215, 4.06709, 3.26731]),
    ("K", [0.0640432, 0.0464098, 0.0381849], [2.1042, 1.34894, 0.913126]),
    ("Li", [0.265791, 0.195618, 0.220949], [3.54015, 2.31112, 1.66861]),
    ("Mo", [4.48397, 3.52513, 2.77631], [4.11144, 3.42083, 3.15061]),
    ("Na_palik", [0.0602694, 0.0561409, 0.0619884], [3.17927, 2.11249, 1.57904]),
    ("Nb", [3.42007, 2.79009, 2.39563], [3.44139, 2.73767, 2.57975]),
    ("Ni_palik", [2.3673, 1.66337, 1.46708], [4.49881, 3.05015, 2.34544]),
    ("Rh", [2.58579, 1.86022, 1.55426], [6.78226, 4.70299, 3.97607]),
    ("Se", [4.05831, 2.84294, 2.82085], [0.75405, 0.638444, 0.521808]),
    ("SnTe", [4.52425, 1.98164, 1.28159], [0.0, 0.0, 0.0]),
    ("Ta", [2.06272, 2.39294, 2.62793], [2.40836, 1.74149, 1.94703]),
    ("Te", [7.39023, 4.4821, 2.63711], [3.25602, 3.52706, 3.29205]),
    ("ThF4", [1.83071, 1.44223, 1.38765], [0.0, 0.0, 0.0]),
    ("TiC", [3.70053, 2.83742, 2.58229], [3.26564, 2.35159, 2.17279]),
    ("TiN", [1.64845, 1.15052, 1.37982], [3.36833, 1.9435, 1.10207]),
    ("VC", [3.65757, 2.75274, 2.53267], [3.0683, 2.19869, 1.96319]),
    ("VN", [2.8656, 2.11919, 1.94009], [3.03224, 2.05612, 1.61631]),
    ("W", [4.37082, 3.30025, 2.99841], [3.50064, 2.60487, 2.27323]),
];

/// The (η, κ) of a named conductor preset, or `None` with the list of names.
pub fn conductor_preset(name: &str) -> Option<(Vec3, Vec3)> {
    CONDUCTOR_PRESETS.iter().find(|p| p.0 == name).map(|p| (Vec3::from(p.1), Vec3::from(p.2)))
}

/// The names [`conductor_preset`] knows, for error messages.
pub fn conductor_preset_names() -> Vec<&'static str> {
    CONDUCTOR_PRESETS.iter().map(|p| p.0).collect()
}
