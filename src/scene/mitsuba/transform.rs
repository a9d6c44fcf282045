//! `<transform name="...">` blocks: `translate`, `rotate` (axis + angle, or `x`/`y`/`z`
//! with `angle`), `scale` (uniform or per axis), `matrix` (16 or 9 numbers, row-major) and
//! `lookat`, each applied after the ones before it (Mitsuba 3's `parser.cpp`: the block's
//! matrix is `op · matrix` for each `op` in document order).
//!
//! `lookat` is Mitsuba's camera frame: `dir = normalize(target − origin)`, `left =
//! normalize(up × dir)`, `up' = dir × left`, and the matrix has the columns `left`, `up'`,
//! `dir`, `origin` (so camera-space +x points to the image's left, +y up, +z forward).
use anyhow::Result;
use glam::{Mat3, Mat4, Vec3, Vec4};

use super::props::{numbers, vector3};
use super::xml::Element;

/// The matrix of a `<transform>` element.
pub fn parse_transform(el: &Element) -> Result<Mat4> {
    el.only_attrs(&["name"])?;
    let mut m = Mat4::IDENTITY;
    for op in &el.children {
        let step = match op.tag.as_str() {
            "translate" => {
                op.only_attrs(&["x", "y", "z", "value"])?;
                Mat4::from_translation(xyz_or_value(op, 0.0)?)
            }
            "scale" => {
                op.only_attrs(&["x", "y", "z", "value"])?;
                let s = match op.attr("value") {
                    Some(v) => {
                        let n = numbers(v)?;
                        match n[..] {
                            [s] => Vec3::splat(s),
                            [x, y, z] => Vec3::new(x, y, z),
                            _ => return Err(v.loc.error(format!("<scale value>: one number (uniform) or three, found {}", n.len()))),
                        }
                    }
                    None => xyz_or_value(op, 1.0)?,
                };
                Mat4::from_scale(s)
            }
            "rotate" => {
                op.only_attrs(&["x", "y", "z", "value", "angle"])?;
                let axis = xyz_or_value(op, 0.0)?;
                let angle = match op.attr("angle") {
                    Some(a) => one_number(a)?,
                    None => return Err(op.loc.error("<rotate> needs an `angle` (degrees)")),
                };
                if !(axis.length_squared() > 0.0) {
                    return Err(op.loc.error("<rotate>: the axis is zero (give x, y, z or value=\"x, y, z\")"));
                }
                rotate(axis, angle)
            }
            "matrix" => {
                op.only_attrs(&["value"])?;
                let v = op.required("value")?;
                let n = numbers(v)?;
                match n.len() {
                    16 => Mat4::from_cols_array(&n.try_into().unwrap_or([0.0; 16])).transpose(),
                    9 => Mat4::from_mat3(Mat3::from_cols_array(&n.try_into().unwrap_or([0.0; 9])).transpose()),
                    k => return Err(v.loc.error(format!("<matrix value>: 16 numbers (4x4, row by row) or 9 (3x3), found {k}"))),
                }
            }
            "lookat" => {
                op.only_attrs(&["origin", "target", "up"])?;
                let origin = vector3(op.required("origin")?)?;
                let target = vector3(op.required("target")?)?;
                let up = match op.attr("up") {
                    Some(u) => vector3(u)?,
                    None => Vec3::Y,
                };
                look_at(origin, target, up).ok_or_else(|| op.loc.error("<lookat>: origin equals target, or `up` is parallel to the view direction"))?
            }
            other => {
                return Err(op.loc.error(format!("unsupported transform operation <{other}> (photonlab reads: translate, rotate, scale, matrix, lookat)")));
            }
        };
        m = step * m;
    }
    if !m.is_finite() {
        return Err(el.loc.error("the transform is not finite"));
    }
    if m.row(3) != Vec4::new(0.0, 0.0, 0.0, 1.0) {
        return Err(el.loc.error("a projective transform (last row not 0 0 0 1) is not an affine placement"));
    }
    Ok(m)
}

/// Mitsuba 3's `rotate`: Rodrigues' formula c·I + s·[a]× + (1 − c)·a aᵀ with the axis
/// **as written** (Dr.Jit's `rotate` does not normalise it, so an axis such as (1, 1, 0)
/// gives a matrix that also scales; photonlab draws the same).
pub fn rotate(a: Vec3, angle_deg: f32) -> Mat4 {
    let (s, c) = angle_deg.to_radians().sin_cos();
    let k = 1.0 - c;
    Mat4::from_mat3(Mat3::from_cols(
        Vec3::new(c + k * a.x * a.x, k * a.x * a.y + s * a.z, k * a.x * a.z - s * a.y),
        Vec3::new(k * a.x * a.y - s * a.z, c + k * a.y * a.y, k * a.y * a.z + s * a.x),
        Vec3::new(k * a.x * a.z + s * a.y, k * a.y * a.z - s * a.x, c + k * a.z * a.z),
    ))
}

/// Mitsuba 3's `look_at` matrix (see the module doc).
pub fn look_at(origin: Vec3, target: Vec3, up: Vec3) -> Option<Mat4> {
    let dir = (target - origin).normalize_or_zero();
    let left = up.cross(dir).normalize_or_zero();
    if dir == Vec3::ZERO || left == Vec3::ZERO {
        return None;
    }
    let new_up = dir.cross(left);
    Some(Mat4::from_cols(left.extend(0.0), new_up.extend(0.0), dir.extend(0.0), origin.extend(1.0)))
}

fn one_number(a: &super::xml::Attr) -> Result<f32> {
    match numbers(a)?[..] {
        [x] => Ok(x),
        ref n => Err(a.loc.error(format!("`{}` takes one number, found {}", a.name, n.len()))),
    }
}

/// `x`/`y`/`z` attributes (missing ones `default`) or `value="x, y, z"`.
fn xyz_or_value(op: &Element, default: f32) -> Result<Vec3> {
    if let Some(v) = op.attr("value") {
        if ["x", "y", "z"].iter().any(|k| op.attr(k).is_some()) {
            return Err(v.loc.error(format!("<{}>: give either `value` or x/y/z, not both", op.tag)));
        }
        return vector3(v);
    }
    let c = |k: &str| op.attr(k).map_or(Ok(default), one_number);
    Ok(Vec3::new(c("x")?, c("y")?, c("z")?))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The look-at frame of Mitsuba 3 (`ScalarTransform4f().look_at(origin=[0, 0, 5],
    /// target=[0, 0, 0], up=[0, 1, 0])` prints the rows [-1 0 0 0], [0 1 0 0],
    /// [0 0 -1 5], [0 0 0 1]): camera +x is world −x, the image's left.
    #[test]
    fn look_at_is_mitsubas_frame() {
        let m = look_at(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y).unwrap();
        let want = Mat4::from_cols_array(&[-1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 5.0, 0.0, 0.0, 0.0, 1.0]).transpose();
        assert!(m.abs_diff_eq(want, 1e-6), "{m:?}");
        assert!(look_at(Vec3::ZERO, Vec3::Y, Vec3::Y).is_none());
    }

    /// A unit axis gives glam's rotation; (1, 1, 0) by 40 degrees gives the first column
    /// Mitsuba 3.9.1 prints for it (`ScalarTransform4f().rotate([1, 1, 0], 40)`:
    /// 1, 0.233956, −0.642788).
    #[test]
    fn rotate_uses_the_axis_as_written() {
        let a = Vec3::new(0.3, -0.5, 0.8).normalize();
        assert!(rotate(a, 33.0).abs_diff_eq(Mat4::from_axis_angle(a, 33f32.to_radians()), 1e-6));
        let m = rotate(Vec3::new(1.0, 1.0, 0.0), 40.0);
        assert!(m.x_axis.truncate().abs_diff_eq(Vec3::new(1.0, 0.233956, -0.642788), 1e-5), "{m:?}");
    }
}
