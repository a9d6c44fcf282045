//! The seed's perspective and orthographic cameras, and Mitsuba 3's `perspective` sensor
//! (field of view along a chosen image axis, a near clipping plane).
use super::desc::{CameraDesc, FovAxis, Projection};
use crate::geometry::Ray;
use glam::{Vec2, Vec3};

#[derive(Clone, Copy, Debug)]
pub struct Camera {
    pub position: Vec3,
    forward: Vec3,
    right: Vec3,
    up: Vec3,
    /// Half extents of the image plane at distance 1 (perspective) or in world units
    /// (orthographic).
    half: Vec2,
    ortho: bool,
    /// Camera rays start where they cross the plane at this depth along `forward` (0: at
    /// the eye).
    near_clip: f32,
    width: u32,
    height: u32,
}

impl Camera {
    /// `angle` / `size` span the **smaller** image dimension (docs/seed_format.md).
    pub fn new(desc: &CameraDesc, width: u32, height: u32) -> Camera {
        let mut forward = (desc.look_at - desc.position).normalize_or(-Vec3::Z);
        if !forward.is_finite() {
            forward = -Vec3::Z;
        }
        let mut right = forward.cross(desc.up);
        if right.length_squared() < 1e-12 {
            // up parallel to the view direction: pick any perpendicular.
            right = forward.any_orthonormal_vector();
        }
        let right = right.normalize();
        let up = right.cross(forward).normalize();
        let (w, h) = (width.max(1) as f32, height.max(1) as f32);
        let small = w.min(h);
        let (half, ortho, near_clip) = match desc.projection {
            Projection::Perspective { fov_deg } => {
                let half_small = (fov_deg.clamp(1e-3, 179.0).to_radians() * 0.5).tan();
                (Vec2::new(half_small * w / small, half_small * h / small), false, 0.0)
            }
            Projection::Orthographic { size } => {
                let half_small = size.abs().max(1e-12) * 0.5;
                (Vec2::new(half_small * w / small, half_small * h / small), true, 0.0)
            }
            Projection::PerspectiveAxis { fov_deg, fov_axis, near_clip } => {
                let half_x = (x_fov_deg(fov_deg as f64, fov_axis, w as f64 / h as f64).clamp(1e-3, 179.0).to_radians() * 0.5).tan() as f32;
                let near = if near_clip.is_finite() { near_clip.max(0.0) } else { 0.0 };
                (Vec2::new(half_x, half_x * h / w), false, near)
            }
        };
        Camera { position: desc.position, forward, right, up, half, ortho, near_clip, width: width.max(1), height: height.max(1) }
    }

    /// The ray through film position (x + u.x, y + u.y), with y = 0 the top row.
    pub fn generate_ray(&self, x: u32, y: u32, u: Vec2) -> Ray {
        let sx = (2.0 * ((x as f32 + u.x) / self.width as f32) - 1.0) * self.half.x;
        let sy = (1.0 - 2.0 * ((y as f32 + u.y) / self.height as f32)) * self.half.y;
        if self.ortho {
            Ray::new(self.position + self.right * sx + self.up * sy, self.forward)
        } else if self.near_clip > 0.0 {
            // The direction's depth along `forward` is 1 before normalising, so the near
            // plane is `near_clip` along the unnormalised direction.
            let d = self.forward + self.right * sx + self.up * sy;
            Ray::new(self.position + d * self.near_clip, d.normalize())
        } else {
            Ray::new(self.position, (self.forward + self.right * sx + self.up * sy).normalize())
        }
    }

    /// Projects a world point to film coordinates (pixels), if it is in front of the camera.
    pub fn project(&self, p: Vec3) -> Option<Vec2> {
        let v = p - self.position;
        let z = v.dot(self.forward);
        let (sx, sy) = if self.ortho {
            (v.dot(self.right), v.dot(self.up))
        } else {
            if z <= 1e-9 {
                return None;
            }
            (v.dot(self.right) / z, v.dot(self.up) / z)
        };
        let fx = (sx / self.half.x + 1.0) * 0.5 * self.width as f32;
        let fy = (1.0 - sy / self.half.y) * 0.5 * self.height as f32;
        Some(Vec2::new(fx, fy))
    }
}

/// The horizontal field of view of a `fov` given along `axis` for an image of aspect
/// `width / height`, as Mitsuba 3 converts it (`parse_fov` in its `sensor.cpp`): `smaller`
/// and `larger` pick x or y by the aspect; y and the diagonal go through the tangent of the
/// half angle.
pub fn x_fov_deg(fov_deg: f64, axis: FovAxis, aspect: f64) -> f64 {
    let axis = match axis {
        FovAxis::Smaller if aspect > 1.0 => FovAxis::Y,
        FovAxis::Smaller => FovAxis::X,
        FovAxis::Larger if aspect > 1.0 => FovAxis::X,
        FovAxis::Larger => FovAxis::Y,
        a => a,
    };
    let half_tan = (0.5 * fov_deg.to_radians()).tan();
    match axis {
        FovAxis::Y => (2.0 * (half_tan * aspect).atan()).to_degrees(),
        FovAxis::Diagonal => {
            let width = 2.0 * half_tan / (1.0 + 1.0 / (aspect * aspect)).sqrt();
            (2.0 * (0.5 * width).atan()).to_degrees()
        }
        _ => fov_deg,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn centre_ray_looks_at_target_and_project_inverts() {
        let d = CameraDesc { position: Vec3::new(0.0, 0.0, 5.0), look_at: Vec3::ZERO, up: Vec3::Y, projection: Projection::Perspective { fov_deg: 30.0 } };
        let c = Camera::new(&d, 200, 100);
        let r = c.generate_ray(100, 50, Vec2::ZERO);
        assert!((r.d - (-Vec3::Z)).length() < 1e-5);
        // Top edge of the smaller (vertical) dimension is at 15 degrees.
        let top = c.generate_ray(100, 0, Vec2::ZERO);
        let ang = top.d.angle_between(-Vec3::Z).to_degrees();
        assert!((ang - 15.0).abs() < 1e-3, "{ang}");
        let p = r.at(3.0) + Vec3::new(0.2, 0.1, 0.0);
        let f = c.project(p).unwrap();
        let back = c.generate_ray(f.x.floor() as u32, f.y.floor() as u32, f - f.floor());
        let q = back.at((p - c.position).length());
        assert!((q - p).length() < 1e-3);
        // Right of the image is +x for this camera.
        assert!(c.generate_ray(199, 50, Vec2::ZERO).d.x > 0.0);
    }

    /// Pinned against Mitsuba 3.9.1 itself (`scalar_rgb`): `p = mi.Properties();
    /// p['fov'] = 35.0; p['fov_axis'] = 'y'; mi.parse_fov(p, aspect)` for aspects 0.5, 1,
    /// 1.5, and `'diagonal'` at aspect 1.
    #[test]
    fn fov_axes_convert_as_mitsuba() {
        for (aspect, want) in [(0.5, 17.917_821_883_261_62), (1.0, 35.0), (1.5, 50.623_446_197_844_41)] {
            let got = x_fov_deg(35.0, FovAxis::Y, aspect);
            assert!((got - want).abs() < 1e-4, "aspect {aspect}: {got} vs {want}");
        }
        assert!((x_fov_deg(35.0, FovAxis::Diagonal, 1.0) - 25.137_066_138_321_68).abs() < 1e-4);
        assert_eq!(x_fov_deg(35.0, FovAxis::Smaller, 0.5), 35.0);
        assert!((x_fov_deg(35.0, FovAxis::Smaller, 2.0) - x_fov_deg(35.0, FovAxis::Y, 2.0)).abs() < 1e-12);
        assert!((x_fov_deg(35.0, FovAxis::Larger, 0.5) - x_fov_deg(35.0, FovAxis::Y, 0.5)).abs() < 1e-12);
    }

    /// Mitsuba's perspective camera: the near plane moves every camera ray's origin to
    /// camera-space depth `near_clip`, and the x fov spans the width.
    #[test]
    fn mitsuba_perspective_spans_x_and_clips_near() {
        let d = CameraDesc {
            position: Vec3::ZERO,
            look_at: -Vec3::Z,
            up: Vec3::Y,
            projection: Projection::PerspectiveAxis { fov_deg: 90.0, fov_axis: FovAxis::X, near_clip: 0.5 },
        };
        let c = Camera::new(&d, 200, 100);
        let edge = c.generate_ray(0, 50, Vec2::new(0.0, 0.0));
        assert!((edge.d.angle_between(-Vec3::Z).to_degrees() - 45.0).abs() < 1e-3);
        assert!((edge.o.z + 0.5).abs() < 1e-6, "origin at depth 0.5: {:?}", edge.o);
        assert!(edge.o.x < 0.0, "the left edge of the image is -x");
    }
}
