//! The seed's perspective and orthographic cameras.
use super::desc::{CameraDesc, Projection};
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
        let (half_small, ortho) = match desc.projection {
            Projection::Perspective { fov_deg } => ((fov_deg.clamp(1e-3, 179.0).to_radians() * 0.5).tan(), false),
            Projection::Orthographic { size } => (size.abs().max(1e-12) * 0.5, true),
        };
        let half = Vec2::new(half_small * w / small, half_small * h / small);
        Camera { position: desc.position, forward, right, up, half, ortho, width: width.max(1), height: height.max(1) }
    }

    /// The ray through film position (x + u.x, y + u.y), with y = 0 the top row.
    pub fn generate_ray(&self, x: u32, y: u32, u: Vec2) -> Ray {
        let sx = (2.0 * ((x as f32 + u.x) / self.width as f32) - 1.0) * self.half.x;
        let sy = (1.0 - 2.0 * ((y as f32 + u.y) / self.height as f32)) * self.half.y;
        if self.ortho {
            Ray::new(self.position + self.right * sx + self.up * sy, self.forward)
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
}
