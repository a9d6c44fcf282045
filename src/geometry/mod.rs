//! Geometry: rays, shapes and their intersection, the BVH.
//!
//! The BVH's ray queries run on an 8-wide tree on CPUs with AVX2 and on a 4-wide SSE tree
//! elsewhere (or with `PHOTONLAB_BVH=sse4`); docs/bvh.md describes both. Layouts measured
//! against them and not used (quantised nodes, `tri8`, the greedy collapse, the binary
//! traversal) are built only with the `bvh-experiments` feature, for
//! `benches/bvh_layouts.rs`.
//!
//! Conventions every stage relies on:
//! - `Ray::d` is unit length.
//! - [`Hit::ng`] is the unit geometric normal turned to face the incoming ray
//!   (`ng · ray.d < 0`); [`Hit::front`] says whether that is the surface's own outward side.
//! - Faces marked one-sided are invisible from behind for every ray (docs/seed_format.md).
//! - New rays leave a surface from [`offset_ray_origin`], never from `p + ε·d`.
use glam::{Vec2, Vec3};

pub mod aabb;
pub mod bvh;
pub mod bvh4;
mod bvh4_build;
pub mod bvh8;
#[cfg(feature = "bvh-experiments")]
pub mod bvh8q;
#[cfg(feature = "bvh-experiments")]
pub mod bvh_binary;
mod bvh_build;
pub mod huge_pages;
pub mod offset;
pub mod quadrics;
pub mod shapes;
#[cfg(test)]
mod test_util;
pub mod tri4;
#[cfg(feature = "bvh-experiments")]
pub mod tri8;
pub mod triangle;

pub use aabb::Aabb;
pub use bvh::WidePath;
pub use bvh::{Bvh, TraversalStats};
pub use offset::offset_ray_origin;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    pub o: Vec3,
    /// Unit direction.
    pub d: Vec3,
}

impl Ray {
    pub fn new(o: Vec3, d: Vec3) -> Ray {
        Ray { o, d }
    }
    pub fn at(&self, t: f32) -> Vec3 {
        self.o + self.d * t
    }
}

/// The surface shapes the scene formats produce. A seed ring becomes two cylinders and
/// two annuli.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// Geometric normal `normalize((p1-p0) × (p2-p1))`.
    Triangle {
        p: [Vec3; 3],
        uv: [Vec2; 3],
        two_sided: bool,
    },
    Sphere {
        center: Vec3,
        radius: f32,
    },
    /// Finite vertical cylinder wall around the axis through (axis.x, axis.z), spanning
    /// y0..y1; outward normal unless `inward`.
    Cylinder {
        axis: Vec3,
        radius: f32,
        y0: f32,
        y1: f32,
        inward: bool,
    },
    /// Horizontal annulus at height `axis.y`, radii r_in..r_out around the vertical axis
    /// through (axis.x, axis.z); normal +y if `up`, else −y.
    Annulus {
        axis: Vec3,
        r_in: f32,
        r_out: f32,
        up: bool,
    },
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Primitive {
    pub shape: Shape,
    pub material: u32,
}

/// A ray–surface intersection.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    pub t: f32,
    pub p: Vec3,
    /// Unit geometric normal facing the incoming ray.
    pub ng: Vec3,
    /// True when the ray hit the side the surface's own normal points to.
    pub front: bool,
    pub uv: Vec2,
    pub material: u32,
    /// Index into [`Bvh::prims`] (BVH order).
    pub prim: u32,
}
