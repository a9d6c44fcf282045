//! Mitsuba 3 shapes → photonlab triangles and spheres, in world space.
//!
//! - `obj`, `ply` (see [`super::mesh`]), `rectangle`, `cube`: triangles as the file or
//!   Mitsuba defines them; `disk` and `cylinder` tessellated finely (photonlab has no
//!   analytic disk, and its analytic cylinder is the seed ring's, y-axis only), with exact
//!   shading normals and a note.
//! - `sphere` (`center`, `radius`, `to_world`): photonlab's analytic sphere when the
//!   placement is a similarity and nothing needs Mitsuba's own parameterisation or a
//!   surface light; otherwise (non-uniform scale, a texture, an area emitter, which
//!   photonlab spheres never carry, `flip_normals`) a fine triangle sphere with a warning.
//! - `shapegroup` + `instance`: flattened (every instance's shapes are copied with the
//!   instance's `to_world` applied after their own).
//!
//! Mitsuba's geometry blocks rays from both sides, so every triangle is `two_sided`; which
//! side scatters is the BSDF's ([`crate::scene::MaterialDesc::front_only`]). Winding:
//! the geometric normal is (p1 − p0) × (p2 − p0) of the vertices as given, after the
//! transform (so a mirroring `to_world` turns faces around, as in Mitsuba); `flip_normals`
//! reverses it and negates the shading normals. `face_normals="true"` drops the shading
//! normals; without it, a mesh without normals gets Mitsuba's: each vertex the
//! angle-weighted mean of its faces' normals (Thürmer & Wüthrich 1998).
use anyhow::Result;
use glam::{Mat3, Mat4, Vec3};

use super::Builder;
use super::props::Obj;
use super::tessellate::{self, Mesh};
use super::xml::Element;
use crate::scene::desc::{Albedo, SphereDesc, TriangleDesc};

/// The shape types photonlab reads.
pub const SUPPORTED: &[&str] = &["obj", "ply", "sphere", "rectangle", "cube", "disk", "cylinder", "shapegroup", "instance"];

/// Tessellation of shapes photonlab has no analytic form for.
const SPHERE_RINGS: u32 = 64;
const SPHERE_SEGMENTS: u32 = 128;
const DISK_RINGS: u32 = 16;
const ROUND_SEGMENTS: u32 = 256;

/// A shape directly in `<scene>` (a `shapegroup` there is only a template for instances).
pub fn top_level_shape(b: &mut Builder, el: &Element) -> Result<()> {
    if el.attr("type").is_some_and(|t| t.value == "shapegroup") {
        return check_group(b, el);
    }
    shape(b, el, Mat4::IDENTITY, false)
}

fn check_group(b: &Builder, el: &Element) -> Result<()> {
    let o = Obj::new(el, b.ids)?;
    for s in o.children("shape")? {
        match s.attr("type").map(|t| t.value.as_str()) {
            Some("shapegroup" | "instance") => return Err(s.loc.error("a shapegroup cannot hold shape groups or instances")),
            _ => {
                if s.children.iter().any(|c| c.tag == "emitter") {
                    return Err(s.loc.error("shapes in a shapegroup cannot emit light (Mitsuba refuses emitters in instances too)"));
                }
            }
        }
    }
    o.finish()
}

fn shape(b: &mut Builder, el: &Element, parent: Mat4, in_group: bool) -> Result<()> {
    let o = Obj::new(el, b.ids)?;
    let to_world = parent * o.transform("to_world")?.unwrap_or_default();
    if o.ty == "instance" {
        if in_group {
            return Err(o.loc().error("an instance inside a shapegroup is not supported"));
        }
        let group = o.child("shape")?.ok_or_else(|| o.loc().error("shape `instance` needs a <ref id=\"...\"/> to a shapegroup"))?;
        if group.attr("type").map(|t| t.value.as_str()) != Some("shapegroup") {
            return Err(o.loc().error("shape `instance` refers to a shape that is not a `shapegroup`"));
        }
        check_group(b, group)?;
        for s in &group.children {
            if s.tag == "shape" || s.tag == "ref" {
                let s = o.resolve(s, "shape")?;
                shape(b, s, to_world, true)?;
            }
        }
        return o.finish();
    }
    if o.ty == "shapegroup" {
        return Err(o.loc().error("a shapegroup belongs at the top level of <scene>, with an id for its instances"));
    }
    if !SUPPORTED.contains(&o.ty) {
        return Err(o.loc().unsupported("shape", o.ty, SUPPORTED));
    }
    let bsdf = o.child("bsdf")?;
    let emitted = match o.child("emitter")? {
        Some(e) => super::emitters::area_radiance(b, e)?,
        None => Vec3::ZERO,
    };
    let material = b.material(bsdf, emitted)?;
    let flip = o.boolean("flip_normals")?.unwrap_or(false);
    let face_normals = o.boolean("face_normals")?.unwrap_or(false);
    let mut place = Placement { to_world, material, flip, face_normals };
    let mesh = match o.ty {
        "obj" | "ply" => {
            let f = o.string("filename")?.ok_or_else(|| o.loc().error(format!("shape `{}` needs a `filename`", o.ty)))?;
            let path = f.loc.dir().join(&f.value);
            let flip_tex = o.boolean("flip_tex_coords")?.unwrap_or(o.ty == "obj");
            if o.ty == "obj" { super::mesh::load_obj(&path, flip_tex, f)? } else { super::mesh::load_ply(&path, flip_tex, f)? }
        }
        "rectangle" => tessellate::rectangle(),
        "cube" => tessellate::cube(),
        "disk" => {
            note_tessellated(b, &o, "disk", tessellate::area(&tessellate::disk(DISK_RINGS, ROUND_SEGMENTS)) / std::f32::consts::PI);
            tessellate::disk(DISK_RINGS, ROUND_SEGMENTS)
        }
        "cylinder" => {
            let radius = o.float("radius")?.unwrap_or(1.0);
            let p0 = o.point("p0")?.unwrap_or(Vec3::ZERO);
            let p1 = o.point("p1")?.unwrap_or(Vec3::Z);
            let axis = p1 - p0;
            if !(radius > 0.0) || axis.length() <= 0.0 {
                return Err(o.loc().error("shape `cylinder`: radius must be > 0 and p0 != p1"));
            }
            place.to_world = to_world * Mat4::from_translation(p0) * frame_to(axis.normalize()) * Mat4::from_scale(Vec3::new(radius, radius, axis.length()));
            let m = tessellate::cylinder(ROUND_SEGMENTS);
            note_tessellated(b, &o, "cylinder", tessellate::area(&m) / std::f32::consts::TAU);
            m
        }
        "sphere" => {
            let center = o.point("center")?.unwrap_or(Vec3::ZERO);
            let radius = o.float("radius")?.unwrap_or(1.0);
            place.to_world = to_world * Mat4::from_translation(center) * Mat4::from_scale(Vec3::splat(radius));
            match sphere_or_reason(b, &place) {
                Ok(s) => {
                    b.desc.spheres.push(s);
                    return o.finish();
                }
                Err(reason) => {
                    let m = tessellate::sphere(SPHERE_RINGS, SPHERE_SEGMENTS);
                    let ratio = tessellate::area(&m) / (4.0 * std::f32::consts::PI);
                    b.warn(format!(
                        "{}: shape `sphere` tessellated into {} triangles ({reason}); its area is {ratio:.5} of the sphere's",
                        o.loc().short(),
                        m.faces.len()
                    ));
                    m
                }
            }
        }
        other => return Err(o.loc().unsupported("shape", other, SUPPORTED)),
    };
    o.finish()?;
    push_mesh(b, &mesh, &place, el);
    Ok(())
}

fn note_tessellated(b: &mut Builder, o: &Obj, what: &str, area_ratio: f32) {
    b.warn(format!("{}: shape `{what}` tessellated (photonlab has no analytic {what} in any orientation), with exact shading normals; area {area_ratio:.5} of the exact shape's", o.loc().short()));
}

/// Where a shape's object-space mesh goes.
struct Placement {
    to_world: Mat4,
    material: u32,
    flip: bool,
    face_normals: bool,
}

/// photonlab's analytic sphere for a placed unit sphere, or why it cannot stand in.
fn sphere_or_reason(b: &Builder, p: &Placement) -> Result<SphereDesc, &'static str> {
    let l = Mat3::from_mat4(p.to_world);
    let r = l.x_axis.length();
    let similar = [l.y_axis.length(), l.z_axis.length()].iter().all(|s| (s - r).abs() <= 1e-4 * r)
        && [l.x_axis.dot(l.y_axis), l.y_axis.dot(l.z_axis), l.x_axis.dot(l.z_axis)].iter().all(|d| d.abs() <= 1e-4 * r * r);
    let m = &b.desc.materials[p.material as usize];
    if !(similar && r > 0.0) {
        Err("its to_world is not a uniform scale")
    } else if m.emitted.max_element() > 0.0 {
        Err("photonlab spheres do not emit")
    } else if matches!(m.diffuse, Albedo::Texture(_)) {
        Err("its texture needs Mitsuba's sphere parameterisation")
    } else if p.flip || l.determinant() < 0.0 {
        Err("its normals point inward")
    } else {
        Ok(SphereDesc { center: p.to_world.transform_point3(Vec3::ZERO), radius: r, material: p.material })
    }
}

/// Mitsuba's `to_frame(Frame(d))`: columns s, t, d with s, t from its branchless
/// orthonormal basis (Duff et al. 2017), so a cylinder's uv seam is where Mitsuba's is.
fn frame_to(d: Vec3) -> Mat4 {
    let sign = 1f32.copysign(d.z);
    let a = -1.0 / (sign + d.z);
    let b = d.x * d.y * a;
    let s = Vec3::new(1.0 + sign * d.x * d.x * a, sign * b, -sign * d.x);
    let t = Vec3::new(b, sign + d.y * d.y * a, -d.y);
    Mat4::from_mat3(Mat3::from_cols(s, t, d))
}

/// Appends a placed mesh's triangles (see the module doc for winding and normals).
fn push_mesh(b: &mut Builder, mesh: &Mesh, p: &Placement, el: &Element) {
    let pos: Vec<Vec3> = mesh.positions.iter().map(|&v| p.to_world.transform_point3(v)).collect();
    let normal_matrix = Mat3::from_mat4(p.to_world).inverse().transpose();
    let normals: Vec<Vec3> = if p.face_normals || mesh.flat {
        Vec::new()
    } else if mesh.normals.len() == pos.len() {
        mesh.normals.iter().map(|&n| (normal_matrix * n).normalize_or_zero()).collect()
    } else {
        angle_weighted_normals(&pos, &mesh.faces)
    };
    let uv = |i: usize| mesh.uvs.get(i).copied().unwrap_or_default();
    let mut degenerate = 0usize;
    b.desc.triangles.reserve(mesh.faces.len());
    for f in &mesh.faces {
        let [i0, i1, i2] = f.map(|i| i as usize);
        let order = if p.flip { [i0, i2, i1] } else { [i0, i1, i2] };
        let sign = if p.flip { -1.0 } else { 1.0 };
        let shading = (!normals.is_empty()).then(|| order.map(|i| normals[i] * sign)).filter(|n| n.iter().all(|n| n.length_squared() > 0.5));
        let tri = TriangleDesc { p: order.map(|i| pos[i]), uv: order.map(uv), material: p.material, two_sided: true, normals: shading };
        if tri.is_degenerate() || !tri.p.iter().all(|v| v.is_finite()) {
            degenerate += 1;
        } else {
            b.desc.triangles.push(tri);
        }
    }
    if degenerate > 0 {
        b.warn(format!("{}: skipped {degenerate} degenerate triangle(s)", el.loc.short()));
    }
}

/// Mitsuba's vertex normals for a mesh without them: each face's unit normal added to its
/// corners weighted by the corner's interior angle, then normalised.
fn angle_weighted_normals(pos: &[Vec3], faces: &[[u32; 3]]) -> Vec<Vec3> {
    let mut acc = vec![Vec3::ZERO; pos.len()];
    for f in faces {
        let p = f.map(|i| pos[i as usize]);
        let n = (p[1] - p[0]).cross(p[2] - p[0]).normalize_or_zero();
        for k in 0..3 {
            let angle = (p[(k + 1) % 3] - p[k]).normalize_or_zero().angle_between((p[(k + 2) % 3] - p[k]).normalize_or_zero());
            if angle.is_finite() {
                acc[f[k] as usize] += n * angle;
            }
        }
    }
    acc.into_iter().map(|n| n.normalize_or_zero()).collect()
}
