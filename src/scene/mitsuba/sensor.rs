//! The camera and the rendering hints: `perspective` sensor → [`CameraDesc`] with a
//! [`Projection::PerspectiveAxis`]; its `hdrfilm` (width, height, reconstruction
//! filter) and sampler (`sample_count`) → [`crate::scene::RenderHints`]; the
//! `integrator` is read and reported, never required (photonlab's stages choose the
//! algorithm).
//!
//! Camera frame (Mitsuba 3's): camera space looks along +z with +y up and **+x to the
//! image's left**; `to_world` places it. A `lookat` therefore gives the camera at
//! `origin` looking at `target` with `up` up, as photonlab's own look-at camera does.
//! Mitsuba refuses scale in a camera's `to_world`; photonlab also refuses a mirroring one
//! (its image would be flipped left-right).
use anyhow::Result;
use glam::{Mat3, Vec3};

use super::Builder;
use super::props::Obj;
use super::xml::Element;
use crate::scene::desc::{CameraDesc, FovAxis, Projection};

/// The sensor types photonlab reads.
pub const SUPPORTED: &[&str] = &["perspective"];

/// Reads a `<sensor>` into the scene's camera and hints.
pub fn sensor(b: &mut Builder, el: &Element) -> Result<()> {
    let o = Obj::new(el, b.ids)?;
    if o.ty != "perspective" {
        return Err(o.loc().unsupported("sensor", o.ty, SUPPORTED));
    }
    let fov = o.float("fov")?;
    let focal = o.string("focal_length")?;
    let (fov_deg, fov_axis) = match (fov, focal) {
        (Some(_), Some(f)) => return Err(f.loc.error("sensor `perspective`: give `fov` or `focal_length`, not both")),
        (Some(f), None) => {
            let axis = match o.string("fov_axis")? {
                None => FovAxis::X,
                Some(a) => match a.value.to_ascii_lowercase().as_str() {
                    "x" => FovAxis::X,
                    "y" => FovAxis::Y,
                    "diagonal" => FovAxis::Diagonal,
                    "smaller" => FovAxis::Smaller,
                    "larger" => FovAxis::Larger,
                    v => return Err(a.loc.error(format!("unknown fov_axis `{v}` (Mitsuba's: x, y, diagonal, smaller, larger)"))),
                },
            };
            (f, axis)
        }
        (None, focal) => {
            // Mitsuba: a 35 mm film-equivalent focal length (default 50mm) is a diagonal fov.
            let (text, loc) = focal.map_or(("50mm".to_string(), o.loc().clone()), |f| (f.value.clone(), f.loc.clone()));
            let mm: f64 =
                text.trim().trim_end_matches("mm").parse().map_err(|_| loc.error(format!("focal_length `{text}`: expected a length such as 50mm")))?;
            if !(mm > 0.0) {
                return Err(loc.error(format!("focal_length `{text}` must be positive")));
            }
            ((2.0 * ((36.0f64 * 36.0 + 24.0 * 24.0).sqrt() / (2.0 * mm)).atan()).to_degrees() as f32, FovAxis::Diagonal)
        }
    };
    if !(fov_deg > 0.0 && fov_deg < 180.0) {
        return Err(o.loc().error(format!("sensor `perspective`: fov {fov_deg} must be in (0, 180) degrees")));
    }
    let near_clip = o.float("near_clip")?.unwrap_or(1e-2);
    if !(near_clip > 0.0) {
        return Err(o.loc().error("sensor `perspective`: near_clip must be > 0"));
    }
    if let Some(far) = o.float("far_clip")? {
        b.warn(format!("{}: sensor `perspective`: far_clip {far} is not applied (photonlab's camera rays are unbounded)", o.loc().short()));
    }
    for p in ["principal_point_offset_x", "principal_point_offset_y"] {
        if o.float(p)?.is_some_and(|v| v != 0.0) {
            return Err(o.loc().error(format!("sensor `perspective`: a non-zero {p} is not supported")));
        }
    }
    let m = o.transform("to_world")?.unwrap_or_default();
    let r = Mat3::from_mat4(m);
    if !(r.transpose() * r).abs_diff_eq(Mat3::IDENTITY, 1e-3) {
        return Err(o.loc().error("sensor `perspective`: `to_world` has scale or shear (Mitsuba refuses scale in a camera's transform too)"));
    }
    if r.determinant() < 0.0 {
        return Err(o.loc().error("sensor `perspective`: a mirroring `to_world` is not supported"));
    }
    let position = m.transform_point3(Vec3::ZERO);
    let forward = r * Vec3::Z;
    b.desc.camera =
        CameraDesc { position, look_at: position + forward, up: r * Vec3::Y, projection: Projection::PerspectiveAxis { fov_deg, fov_axis, near_clip } };
    if let Some(film) = o.child("film")? {
        self::film(b, film)?;
    } else {
        b.warn(format!("{}: no <film>: Mitsuba's default hdrfilm (768 x 576, gaussian filter)", o.loc().short()));
        b.desc.hints.resolution = Some((768, 576));
    }
    if let Some(s) = o.child("sampler")? {
        sampler(b, s)?;
    }
    o.finish()
}

fn film(b: &mut Builder, el: &Element) -> Result<()> {
    let o = Obj::new(el, b.ids)?;
    if o.ty != "hdrfilm" {
        return Err(o.loc().unsupported("film", o.ty, &["hdrfilm"]));
    }
    let dim = |name: &'static str, default: i64| -> Result<u32> {
        let v = o.int(name)?.unwrap_or(default);
        u32::try_from(v).ok().filter(|&v| (1..=1 << 15).contains(&v)).ok_or_else(|| o.loc().error(format!("film `hdrfilm`: {name} {v} must be in 1..=32768")))
    };
    let (w, h) = (dim("width", 768)?, dim("height", 576)?);
    for p in ["crop_offset_x", "crop_offset_y", "crop_width", "crop_height"] {
        if o.int(p)?.is_some() {
            return Err(o.loc().error(format!("film `hdrfilm`: {p} (a crop window) is not supported")));
        }
    }
    let mut output = Vec::new();
    for p in ["pixel_format", "component_format", "file_format"] {
        if let Some(v) = o.string(p)? {
            output.push(format!("{p}={}", v.value));
        }
    }
    for p in ["banner", "sample_border"] {
        if let Some(v) = o.boolean(p)? {
            output.push(format!("{p}={v}"));
        }
    }
    if !output.is_empty() {
        b.warn(format!("{}: film `hdrfilm`: {} ignored (photonlab writes linear RGB EXR and sRGB PNG)", o.loc().short(), output.join(", ")));
    }
    match o.child("rfilter")? {
        Some(f) => {
            let fo = Obj::new(f, b.ids)?;
            if fo.ty != "box" {
                b.warn(format!("{}: rfilter `{}` approximated by a box filter (photonlab's film is box-filtered)", fo.loc().short(), fo.ty));
                let _ = fo.float("radius")?;
                let _ = fo.float("stddev")?;
                let _ = fo.float("B")?;
                let _ = fo.float("C")?;
                let _ = fo.int("lobes")?;
            }
            fo.finish()?;
        }
        None => b.warn(format!("{}: film `hdrfilm` without an rfilter: Mitsuba's default gaussian approximated by a box filter", o.loc().short())),
    }
    b.desc.hints.resolution = Some((w, h));
    o.finish()
}

fn sampler(b: &mut Builder, el: &Element) -> Result<()> {
    let o = Obj::new(el, b.ids)?;
    const SAMPLERS: &[&str] = &["independent", "stratified", "multijitter", "orthogonal", "ldsampler"];
    if !SAMPLERS.contains(&o.ty) {
        return Err(o.loc().unsupported("sampler", o.ty, SAMPLERS));
    }
    let n = o.int("sample_count")?.unwrap_or(4);
    let spp = u32::try_from(n).ok().filter(|&n| n >= 1).ok_or_else(|| o.loc().error(format!("sampler: sample_count {n} must be >= 1")))?;
    let _ = o.int("seed")?;
    let _ = o.boolean("jitter")?;
    let _ = o.int("strength")?;
    b.warn(format!("{}: sampler `{}` ({spp} samples per pixel): its count is the spp hint; photonlab's shaders draw their own samples", o.loc().short(), o.ty));
    b.desc.hints.spp = Some(spp);
    o.finish()
}

/// Reads an `<integrator>` for the report: its type and `max_depth`; every other
/// parameter is listed as not applied.
pub fn integrator(b: &mut Builder, el: &Element) -> Result<()> {
    let o = Obj::new(el, b.ids)?;
    let depth = match (o.ty, o.int("max_depth")?) {
        (_, Some(d)) => Some(d),
        ("path" | "volpath" | "volpathmis" | "direct", None) => Some(-1),
        _ => None,
    };
    let rest: Vec<String> =
        el.children.iter().filter_map(|c| c.attr("name").map(|n| n.value.clone()).or(Some(format!("<{}>", c.tag)))).filter(|n| n != "max_depth").collect();
    let depth_text = depth.map_or(String::new(), |d| format!(", max_depth {d}"));
    let rest_text = if rest.is_empty() { String::new() } else { format!("; not applied: {}", rest.join(", ")) };
    b.warn(format!("{}: integrator `{}`{depth_text} read: photonlab's stages choose the algorithm{rest_text}", o.loc().short(), o.ty));
    b.desc.hints.integrator = Some(o.ty.to_string());
    b.desc.hints.max_depth = depth.and_then(|d| i32::try_from(d).ok());
    Ok(())
}
