//! What a plan reports about itself beyond its stages: the notes of `report.json` (no
//! light, an estimator that does not apply, caustics present) and the framework's own
//! work that a scene does not need.
use crate::experiment::{DirectLight, Experiment};
use crate::scene::Scene;

/// What the report says when `direct_light: ratio` cannot run on this scene (its
/// closed form loops over every emitting triangle, so it is limited to
/// [`RATIO_MAX_TRIS`](crate::render::direct_light_ratio::RATIO_MAX_TRIS) of them), so
/// that a run never silently measures the other estimator.
pub fn direct_light_note(exp: &Experiment, scene: &Scene) -> Option<String> {
    use crate::render::direct_light_ratio::RATIO_MAX_TRIS;
    let n = scene.lights.tris.len();
    if exp.direct_light != DirectLight::Ratio {
        return None;
    }
    if n > RATIO_MAX_TRIS {
        return Some(format!(
            "direct_light: ratio needs at most {RATIO_MAX_TRIS} emitting triangles and this scene has {n}: direct light used the MIS estimator"
        ));
    }
    (!scene.sources.area_only()).then(|| {
        "direct_light: ratio applies to the emissive triangles only: the point, spot and directional lights take one shadow ray each (a delta light has nothing to take a ratio over), the environment its MIS estimator".to_string()
    })
}

/// What the report says about the scene's caustics: which surfaces make them, so that a
/// reader knows the caustic map (or an estimator that samples L S+ D paths) is needed.
pub fn caustic_note(scene: &Scene) -> Option<String> {
    let f = &scene.features;
    if !f.has_specular || !f.caustic_reachable || !f.has_diffuse {
        return None;
    }
    let what = if f.has_transmission { "glass (a transmitting surface)" } else { "a mirror, glossy or metal surface" };
    Some(format!("the scene has {what} lit by a light: caustics (L S+ D paths) are present; the caustic map or a photon-casting shader estimates them"))
}

/// The report's note for a scene without an emitting face.
pub const NO_LIGHTS_NOTE: &str = "the scene has no lights: no photons are cast and every surface is black (only the background is seen)";

/// Work of the framework itself (not of a stage slot) that the scene does not need.
pub(super) fn framework_skips(scene: &Scene) -> Vec<(&'static str, String)> {
    let mut out = Vec::new();
    if !scene.features.has_textures {
        let reason = match scene.features.unused_textures {
            0 => "no material is textured: no texture lookups".to_string(),
            n => format!("{n} texture(s) loaded but no primitive uses a textured material: dropped, no texture lookups"),
        };
        out.push(("textures", reason));
    }
    out
}
