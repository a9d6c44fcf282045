//! MTL's glass and metal: the non-Lambertian [`Surface`] of an MTL material.
//!
//! | MTL | photonlab |
//! |---|---|
//! | `illum 4`, `6` or `7` (the transparency models: glass, refraction, Fresnel refraction), or `d` < 1 with `Ni` > 1 | smooth [`Surface::Dielectric`], `ior` = `Ni` (1.5 when absent or ≤ 0, with a warning), transmittance = `Tf` when given; `Kd`/`Ks` dropped with a warning (a diffuse base under glass is a plastic, which photonlab does not provide) |
//! | `Pm` > 0 (the PBR extension's metallic) | a GGX conductor, Fresnel reflectance 1 tinted by `Kd` × `Pm`, α = `Pr`² (the metallic-roughness convention: Burley 2012, glTF 2.0), with `Kd` × (1 − `Pm`) as the diffuse base; a warning says it is an approximation (a constant tint, no Fresnel rise at grazing angles) |
//! | `illum 3` and every other model | `Ks` as the seed's mirror reflectance (unchanged) |
//!
//! `Pr` without `Pm` (a rough dielectric coat) is ignored with a warning. tobj reads `Ni`,
//! `d` and `illum` itself and keeps `Tf`, `Pm` and `Pr` as unknown parameters.
use glam::Vec3;

use crate::scene::desc::{Albedo, MaterialDesc};
use crate::scene::surface::{ConductorDesc, DielectricDesc, Surface};

/// The surface of MTL material `m` applied to `desc` (its `diffuse`, `reflective` and
/// `surface`), with the warnings of what was approximated.
pub fn apply(m: &tobj::Material, desc: &mut MaterialDesc, warnings: &mut Vec<String>) {
    let name = &desc.name;
    let param = |key: &str| m.unknown_param.get(key).map(|v| v.split_whitespace().map(str::parse::<f32>).collect::<Vec<_>>());
    let scalar = |key: &str| match param(key).as_deref() {
        Some([Ok(x)]) if x.is_finite() => Some(*x),
        // Not one finite number: reported below as not in [0, 1].
        Some(_) => Some(f32::NAN),
        None => None,
    };
    let transparent_model = matches!(m.illumination_model, Some(4 | 6 | 7));
    let dissolved = m.dissolve.is_some_and(|d| d < 1.0) && m.optical_density.is_some_and(|n| n > 1.0);
    if transparent_model || dissolved {
        let ior = match m.optical_density {
            Some(n) if n.is_finite() && n > 0.0 => n,
            other => {
                warnings.push(format!("material `{name}`: a transparent MTL material without a usable `Ni` ({other:?}): glass of ior 1.5"));
                1.5
            }
        };
        let transmittance = match param("Tf").as_deref() {
            None => Vec3::ONE,
            Some([Ok(r), Ok(g), Ok(b)]) if [r, g, b].iter().all(|x| x.is_finite() && **x >= 0.0) => Vec3::new(*r, *g, *b),
            Some([Ok(x)]) if x.is_finite() && *x >= 0.0 => Vec3::splat(*x),
            Some(_) => {
                warnings.push(format!("material `{name}`: `Tf` {:?} is not one or three finite numbers >= 0: ignored", m.unknown_param.get("Tf")));
                Vec3::ONE
            }
        };
        let base = match &desc.diffuse {
            Albedo::Constant(c) => c.max_element() > 0.0,
            Albedo::Texture(_) => true,
        };
        if base || desc.reflective.max_element() > 0.0 {
            warnings.push(format!(
                "material `{name}`: MTL glass (illum {:?}, Ni {ior}) drawn as a smooth dielectric; its Kd/map_Kd and Ks are dropped (a diffuse base under glass is a plastic, which photonlab does not provide)",
                m.illumination_model
            ));
        }
        desc.diffuse = Albedo::Constant(Vec3::ZERO);
        desc.reflective = Vec3::ZERO;
        desc.surface = Surface::Dielectric(DielectricDesc { ior, transmittance, ..DielectricDesc::default() });
        return;
    }
    let (pm, pr) = (scalar("Pm"), scalar("Pr"));
    for (key, v) in [("Pm", pm), ("Pr", pr)] {
        if v.is_some_and(|x| !(x.is_finite() && (0.0..=1.0).contains(&x))) {
            warnings.push(format!("material `{name}`: `{key}` {:?} is not a number in [0, 1]: ignored", m.unknown_param.get(key)));
        }
    }
    let valid = |v: Option<f32>| v.filter(|x| x.is_finite() && (0.0..=1.0).contains(x));
    let (pm, pr) = (valid(pm), valid(pr));
    match pm {
        Some(metal) if metal > 0.0 => {
            let base = match &desc.diffuse {
                Albedo::Constant(c) => *c,
                Albedo::Texture(_) => {
                    warnings.push(format!("material `{name}`: a textured metallic base colour: the metal's tint is white (photonlab's conductor tint is a constant) and the texture stays the diffuse base, unscaled"));
                    Vec3::ONE
                }
            };
            let roughness = pr.unwrap_or(0.0);
            desc.diffuse = match &desc.diffuse {
                Albedo::Constant(c) => Albedo::Constant(*c * (1.0 - metal)),
                t => t.clone(),
            };
            desc.reflective = Vec3::ZERO;
            desc.surface = Surface::Conductor(ConductorDesc { alpha: roughness * roughness, reflectance: base * metal, ..ConductorDesc::default() });
            warnings.push(format!(
                "material `{name}`: PBR metallic Pm {metal}, roughness Pr {roughness} approximated as a GGX conductor of alpha Pr^2 = {} with a constant Fresnel tint Kd x Pm (no rise toward white at grazing angles) over a diffuse base Kd x (1 - Pm)",
                roughness * roughness
            ));
        }
        _ => {
            if pr.is_some() {
                warnings.push(format!(
                    "material `{name}`: `Pr` (roughness) without `Pm` (metallic) describes a rough coat, which photonlab does not provide: ignored"
                ));
            }
        }
    }
}
