//! The built scene that rendering reads: primitives in a BVH, materials, textures, lights,
//! camera, backdrop, and what features the scene has (for the schedule builder).
use super::desc::{Albedo, MaterialDesc, SceneDesc, Texture};
use crate::geometry::{Bvh, Hit, Primitive, Shape};
use crate::material::bsdf::resolve_surface;
use crate::material::light_sources::LightSources;
use crate::material::{Bsdf, Lights, SpecularLobe, phong_exponent};
use glam::{Vec2, Vec3};
use serde::Serialize;

/// What a scene contains, so stages can say whether they are needed.
#[derive(Clone, Debug, Default, Serialize)]
pub struct SceneFeatures {
    pub primitives: usize,
    pub emissive_triangles: usize,
    pub lights: usize,
    /// Some surface has a mirror, glossy, glass or metal lobe (caustics possible).
    pub has_specular: bool,
    /// Some surface transmits light (a dielectric): a caustic through glass is possible.
    pub has_transmission: bool,
    /// Some surface has a Dirac-delta lobe (a mirror, smooth glass, a smooth metal), which
    /// no light sample can go through.
    pub has_delta_lobe: bool,
    /// The scene has a point, spot or directional light.
    pub has_delta_light: bool,
    /// Some surface has a diffuse lobe (photons can be stored). Emitters count: the photon
    /// tracer stores photons on any diffuse surface, an emitting one too (the white
    /// furnace is nothing but emitting diffuse walls).
    pub has_diffuse: bool,
    pub has_textures: bool,
    /// Total area of all surfaces (for photon densities).
    pub surface_area: f64,
    /// A specular surface can receive light straight from a light (see [`super::needs`]).
    pub caustic_reachable: bool,
    /// Some surface may shadow another (see [`super::needs`]).
    pub has_occluder: bool,
    /// Some diffuse surface may light another diffuse surface (see [`super::needs`]).
    pub diffuse_interreflection: bool,
    /// Textures the file loaded that no primitive's material uses (dropped at build).
    pub unused_textures: usize,
}

pub struct Scene {
    pub name: String,
    pub bvh: Bvh,
    pub materials: Vec<MaterialDesc>,
    /// Per material: Phong exponent (None = mirror).
    exponents: Vec<Option<f32>>,
    /// Per material: the non-Lambertian lobe and its albedo hint, resolved for a hit on
    /// the back (`[0]`) and on the front (`[1]`) of the surface.
    lobes: Vec<[(SpecularLobe, Vec3); 2]>,
    pub textures: Vec<Texture>,
    pub camera: super::desc::CameraDesc,
    pub background: Vec3,
    pub lights: Lights,
    /// Delta lights and the environment, and the choice of a light by power.
    pub sources: LightSources,
    pub features: SceneFeatures,
    pub warnings: Vec<String>,
}

impl Scene {
    pub fn build(desc: SceneDesc) -> Scene {
        let mut prims = Vec::with_capacity(desc.triangles.len() + desc.spheres.len() + 4 * desc.rings.len());
        let mut warnings = desc.warnings.clone();
        // Loaders skip degenerate faces already; a scene built in code may still hold
        // some, and a zero-area face has no normal (NaN shading) and no emission pdf.
        let mut dropped = 0usize;
        for t in &desc.triangles {
            if t.is_degenerate() || !t.p.iter().all(|p| p.is_finite()) {
                dropped += 1;
                continue;
            }
            // Light enters a dielectric through one side and leaves through the other, so a
            // transmitting face is hit from both sides whatever the file says.
            let transmits = desc.materials.get(t.material as usize).is_some_and(|m| m.surface.transmits());
            prims.push(Primitive { shape: Shape::Triangle { p: t.p, uv: t.uv, two_sided: t.two_sided || transmits }, material: t.material });
        }
        for s in &desc.spheres {
            if !(s.center.is_finite() && s.radius.is_finite() && s.radius > 0.0) {
                dropped += 1;
                continue;
            }
            prims.push(Primitive { shape: Shape::Sphere { center: s.center, radius: s.radius }, material: s.material });
        }
        if dropped > 0 {
            warnings.push(format!("{}: skipped {dropped} degenerate primitive(s) (zero area, zero radius or non-finite coordinates)", desc.name));
        }
        for r in &desc.rings {
            let (y0, y1) = (r.center.y - 0.5 * r.height, r.center.y + 0.5 * r.height);
            let m = r.material;
            prims.push(Primitive { shape: Shape::Cylinder { axis: r.center, radius: r.r_out, y0, y1, inward: false }, material: m });
            prims.push(Primitive { shape: Shape::Cylinder { axis: r.center, radius: r.r_in, y0, y1, inward: true }, material: m });
            let top = Vec3::new(r.center.x, y1, r.center.z);
            let bot = Vec3::new(r.center.x, y0, r.center.z);
            prims.push(Primitive { shape: Shape::Annulus { axis: top, r_in: r.r_in, r_out: r.r_out, up: true }, material: m });
            prims.push(Primitive { shape: Shape::Annulus { axis: bot, r_in: r.r_in, r_out: r.r_out, up: false }, material: m });
        }
        for (i, m) in desc.materials.iter().enumerate() {
            if m.emitted.max_element() > 0.0 && prims.iter().any(|p| p.material == i as u32 && !matches!(p.shape, Shape::Triangle { .. })) {
                warnings.push(format!("material {i} is emissive but used by a sphere or ring: only faces emit (docs/seed_format.md)"));
            }
        }
        let bvh = Bvh::build(prims);
        let materials = desc.materials.clone();
        // The primitives in scene order (the BVH stores them in its leaf order): lights are
        // grouped and listed in this order, so a different tree gives the same lights.
        let mut scene_order: Vec<usize> = (0..bvh.prims().len()).collect();
        scene_order.sort_unstable_by_key(|&i| bvh.scene_index(i as u32));
        let light_groups = group_lights(bvh.prims(), &scene_order, &materials);
        let lights = Lights::build(bvh.prims(), &scene_order, |m| materials.get(m as usize).map_or(Vec3::ZERO, |m| m.emitted), |i| light_groups[i]);
        let (center, radius) = bounding_sphere(&bvh);
        let sources = LightSources::build(&desc.lights, center, radius, lights.total_power, lights.num_lights);
        let used = |pred: &dyn Fn(&MaterialDesc) -> bool| bvh.prims().iter().any(|p| materials.get(p.material as usize).is_some_and(pred));
        let features = SceneFeatures {
            primitives: bvh.prims().len(),
            emissive_triangles: lights.tris.len(),
            lights: sources.count(),
            has_specular: used(&is_specular),
            has_transmission: used(&|m| m.surface.transmits()),
            has_delta_lobe: used(&has_delta_lobe),
            has_delta_light: !sources.deltas.is_empty(),
            has_diffuse: used(&|m| albedo_nonzero(&m.diffuse, &desc.textures)),
            has_textures: used(&|m| matches!(m.diffuse, Albedo::Texture(_))),
            surface_area: bvh.prims().iter().map(|p| crate::geometry::shapes::area(&p.shape) as f64).filter(|a| a.is_finite()).sum(),
            ..SceneFeatures::default()
        };
        let mut features = features;
        let material = |m: u32| materials.get(m as usize);
        let needs = super::needs::analyse(
            bvh.prims(),
            &|i| lights.tri_of_prim(i as u32).is_some(),
            &|m| material(m).is_some_and(is_specular),
            &|m| material(m).is_some_and(|m| albedo_nonzero(&m.diffuse, &desc.textures)),
            !sources.area_only(),
        );
        features.caustic_reachable = needs.caustic_reachable;
        features.has_occluder = needs.has_occluder;
        features.diffuse_interreflection = needs.diffuse_interreflection;
        let exponents = materials.iter().map(|m| phong_exponent(m.roughness)).collect();
        let lobes = materials.iter().map(|m| [resolve_surface(&m.surface, false), resolve_surface(&m.surface, true)]).collect();
        // Textures of materials no primitive uses are never looked up: drop them.
        let mut textures = desc.textures;
        if !features.has_textures {
            features.unused_textures = textures.len();
            textures = Vec::new();
        }
        Scene {
            name: desc.name,
            bvh,
            materials,
            exponents,
            lobes,
            textures,
            camera: desc.camera,
            background: desc.background,
            lights,
            sources,
            features,
            warnings,
        }
    }

    /// The BSDF at a hit (texture looked up at its uv; a one-sided material is black
    /// from behind; a dielectric's index ratio oriented by the side hit).
    pub fn bsdf(&self, hit: &Hit) -> Bsdf {
        let i = hit.material as usize;
        let Some(m) = self.materials.get(i) else { return Bsdf::BLACK };
        if m.front_only && !hit.front {
            return Bsdf::BLACK;
        }
        let exponent = self.exponents.get(i).copied().flatten();
        let kd = self.albedo(&m.diffuse, hit.uv);
        let (specular, hint) = self.lobes.get(i).map_or((SpecularLobe::Seed, Vec3::ZERO), |l| l[hit.front as usize]);
        let ks = if matches!(specular, SpecularLobe::Seed) { m.reflective } else { hint };
        Bsdf { kd, ks, exponent, specular }
    }

    fn albedo(&self, a: &Albedo, uv: Vec2) -> Vec3 {
        match a {
            Albedo::Constant(c) => *c,
            Albedo::Texture(t) => self.textures.get(*t as usize).map_or(Vec3::ZERO, |t| t.lookup(uv)),
        }
    }

    /// Radiance along a ray that leaves the scene in direction `d`: the environment's, or
    /// the backdrop colour when there is no environment light.
    #[inline]
    pub fn miss_radiance(&self, d: Vec3) -> Vec3 {
        match &self.sources.environment {
            Some(env) => env.radiance(d),
            None => self.background,
        }
    }

    /// Whether rays that leave the scene see a light (an environment) rather than a
    /// backdrop.
    pub fn has_environment(&self) -> bool {
        self.sources.environment.is_some()
    }

    /// Radiance emitted toward the ray at a hit: faces emit from their front side only.
    pub fn emitted(&self, hit: &Hit) -> Vec3 {
        if !hit.front {
            return Vec3::ZERO;
        }
        if self.lights.tri_of_prim(hit.prim).is_none() {
            return Vec3::ZERO;
        }
        self.materials.get(hit.material as usize).map_or(Vec3::ZERO, |m| m.emitted)
    }
}

/// The material has a Dirac-delta lobe: the seed's mirror (roughness 0), smooth glass or a
/// thin sheet, a smooth conductor.
fn has_delta_lobe(m: &MaterialDesc) -> bool {
    use super::Surface as S;
    match &m.surface {
        S::Seed => m.reflective.max_element() > 0.0 && phong_exponent(m.roughness).is_none(),
        S::Dielectric(_) | S::ThinDielectric(_) => true,
        S::RoughDielectric { alpha, .. } => *alpha < crate::material::microfacet::SMOOTH_ALPHA,
        S::Conductor(c) => c.alpha < crate::material::microfacet::SMOOTH_ALPHA,
    }
}

/// The sphere around the scene's geometry (centre, radius), for lights at infinity.
fn bounding_sphere(bvh: &Bvh) -> (Vec3, f32) {
    let b = bvh.bounds();
    if !(b.min.is_finite() && b.max.is_finite()) || bvh.prims().is_empty() {
        return (Vec3::ZERO, 1.0);
    }
    let c = (b.min + b.max) * 0.5;
    (c, ((b.max - c).length() * (1.0 + 1e-4)).max(1e-6))
}

/// The material has a lobe besides the Lambertian one: the seed's mirror or Phong lobe
/// with non-zero reflectance, glass or metal.
pub fn is_specular(m: &MaterialDesc) -> bool {
    m.reflective.max_element() > 0.0 || m.surface != super::Surface::Seed
}

fn albedo_nonzero(a: &Albedo, textures: &[Texture]) -> bool {
    match a {
        Albedo::Constant(c) => c.max_element() > 0.0,
        Albedo::Texture(t) => textures.get(*t as usize).is_some_and(|t| t.texels.iter().any(|c| c.max_element() > 0.0)),
    }
}

/// Groups emissive triangles into light sources: triangles of one material that share a
/// vertex belong to one source (a seed quad is two triangles, one light).
fn group_lights(prims: &[Primitive], order: &[usize], materials: &[MaterialDesc]) -> Vec<u16> {
    let emissive: Vec<usize> = order
        .iter()
        .copied()
        .filter(|&i| {
            matches!(prims[i].shape, Shape::Triangle { .. }) && materials.get(prims[i].material as usize).is_some_and(|m| m.emitted.max_element() > 0.0)
        })
        .collect();
    let mut parent: Vec<usize> = (0..emissive.len()).collect();
    fn find(parent: &mut [usize], mut i: usize) -> usize {
        while parent[i] != i {
            parent[i] = parent[parent[i]];
            i = parent[i];
        }
        i
    }
    let mut by_vertex: std::collections::HashMap<(u32, [u32; 3]), usize> = std::collections::HashMap::new();
    for (k, &i) in emissive.iter().enumerate() {
        if let Shape::Triangle { p, .. } = prims[i].shape {
            for v in p {
                let key = (prims[i].material, [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()]);
                match by_vertex.get(&key) {
                    Some(&other) => {
                        let (a, b) = (find(&mut parent, k), find(&mut parent, other));
                        parent[a] = b;
                    }
                    None => {
                        by_vertex.insert(key, k);
                    }
                }
            }
        }
    }
    let mut ids = vec![0u16; prims.len()];
    let mut root_id: std::collections::HashMap<usize, u16> = std::collections::HashMap::new();
    for (k, &i) in emissive.iter().enumerate() {
        let r = find(&mut parent, k);
        let n = root_id.len() as u16;
        ids[i] = *root_id.entry(r).or_insert(n);
    }
    ids
}
