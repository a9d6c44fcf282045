//! Mitsuba 3 emitters → photonlab lights, in Mitsuba's units (which are pbrt-v4's and
//! photonlab's: [`crate::scene::light_desc`]): `area` radiance on the front side of its
//! shape (the side its normal points to), `point` and `spot` intensity (W/sr),
//! `directional` irradiance (W/m²), `constant` and `envmap` radiance (W/(m² sr)).
//!
//! Frames: a `spot` shines along its `to_world`'s +z from its origin, a `directional`
//! along `direction` or its `to_world`'s +z; an `envmap`'s `to_world` must be a rotation
//! (Mitsuba reads only its rotation too). Rays that miss the scene see black unless an
//! environment emitter is present (Mitsuba shows environment emitters directly).
use anyhow::Result;
use glam::{Mat3, Vec3};

use super::Builder;
use super::props::Obj;
use super::xml::Element;
use crate::scene::desc::LightDesc;

/// The emitter types photonlab reads (at the top level; `area` inside a shape).
pub const SUPPORTED: &[&str] = &["area", "point", "spot", "directional", "constant", "envmap"];

/// The radiance of an `area` emitter nested in a shape.
pub fn area_radiance(b: &Builder, el: &Element) -> Result<Vec3> {
    let o = Obj::new(el, b.ids)?;
    if o.ty != "area" {
        return Err(o.loc().error(format!(
            "emitter `{}` inside a shape: only `area` emitters attach to shapes (photonlab reads the emitter types: {})",
            o.ty,
            SUPPORTED.join(", ")
        )));
    }
    let radiance = o.color("radiance")?.unwrap_or(Vec3::ONE);
    o.finish()?;
    check_color(&o, "radiance", radiance)?;
    Ok(radiance)
}

fn check_color(o: &Obj, field: &str, c: Vec3) -> Result<()> {
    if c.is_finite() && c.min_element() >= 0.0 { Ok(()) } else { Err(o.loc().error(format!("{}: `{field}` must be finite and >= 0, found {c:?}", o.what()))) }
}

/// A top-level emitter, appended to the scene's lights.
pub fn emitter(b: &mut Builder, el: &Element) -> Result<()> {
    let o = Obj::new(el, b.ids)?;
    let light = match o.ty {
        "point" => {
            let intensity = o.color("intensity")?.unwrap_or(Vec3::ONE);
            let position = match (o.point("position")?, o.transform("to_world")?) {
                (Some(p), None) => p,
                (None, Some(m)) => m.transform_point3(Vec3::ZERO),
                (None, None) => Vec3::ZERO,
                (Some(_), Some(_)) => return Err(o.loc().error("emitter `point`: give `position` or `to_world`, not both")),
            };
            LightDesc::Point { position, intensity }
        }
        "spot" => {
            let m = o.transform("to_world")?.unwrap_or_default();
            let cutoff_deg = o.float("cutoff_angle")?.unwrap_or(20.0);
            let beam_width_deg = o.float("beam_width")?.unwrap_or(cutoff_deg * 0.75);
            if let Some(t) = o.param("texture")? {
                return Err(t.loc.error("emitter `spot`: a projected texture is not supported"));
            }
            let intensity = o.color("intensity")?.unwrap_or(Vec3::ONE);
            let direction = m.transform_vector3(Vec3::Z).normalize_or_zero();
            LightDesc::Spot { position: m.transform_point3(Vec3::ZERO), direction, intensity, cutoff_deg, beam_width_deg }
        }
        "directional" => {
            let irradiance = o.color("irradiance")?.unwrap_or(Vec3::ONE);
            let direction = match (o.point("direction")?, o.transform("to_world")?) {
                (Some(d), None) => d,
                (None, Some(m)) => m.transform_vector3(Vec3::Z),
                (None, None) => Vec3::Z,
                (Some(_), Some(_)) => return Err(o.loc().error("emitter `directional`: give `direction` or `to_world`, not both")),
            };
            LightDesc::Directional { direction: direction.normalize_or_zero(), irradiance }
        }
        "constant" => LightDesc::Environment { radiance: o.color("radiance")?.unwrap_or(Vec3::ONE) },
        "envmap" => {
            let f = o.string("filename")?.ok_or_else(|| o.loc().error("emitter `envmap` needs a `filename`"))?;
            let path = f.loc.dir().join(&f.value);
            let image = crate::scene::texture_io::load_texture(&path, &f.value).map_err(|e| f.loc.error(format!("emitter `envmap`: {e:#}")))?;
            let scale = o.float("scale")?.unwrap_or(1.0);
            let m = o.transform("to_world")?.unwrap_or_default();
            let r = Mat3::from_mat4(m);
            let orthonormal = (r.transpose() * r).abs_diff_eq(Mat3::IDENTITY, 1e-4) && r.determinant() > 0.0;
            if !orthonormal {
                return Err(o.loc().error("emitter `envmap`: `to_world` must be a rotation (no scale, shear or mirror)"));
            }
            LightDesc::EnvironmentMap { image, scale, to_world: r, source: path.display().to_string() }
        }
        "area" => return Err(o.loc().error("emitter `area` at the top level: an area emitter goes inside the <shape> that emits")),
        other => return Err(o.loc().unsupported("emitter", other, SUPPORTED)),
    };
    o.finish()?;
    if let Err((field, msg)) = light.check() {
        return Err(o.loc().error(format!("{}: `{field}`: {msg}", o.what())));
    }
    b.desc.lights.push(light);
    Ok(())
}
