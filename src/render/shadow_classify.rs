//! Shadow-photon classification of a shading point, per light (Jensen & Christensen 1995,
//! "Efficiently Rendering Shadows Using the Photon Map"; seed paper §3.2).
//!
//! Photons gathered near the point tell whether a light is fully visible there (only
//! direct photons of that light: *lit*), fully hidden (only shadow photons: *shadowed*),
//! or partly (both: *penumbra*). Only the penumbra needs the usual shadow rays; a lit
//! light is added with its samples taken as visible, a shadowed one is skipped. The seed
//! counted all lights together and noted that counting per light would multiply the
//! savings in scenes with several lights; here every light id is classified on its own
//! (a gather filtered on the photon's light).
//!
//! The `no_direct` variant (seed §3.2, Figure 4) stores no direct photons, so "lit"
//! cannot be seen directly: a light counts as lit where its shadow photons are fewer than
//! `threshold` of the photons gathered (its shadow photons plus the global map's indirect
//! photons), and everything else is penumbra.
use super::photon_maps::{GatherRes, Gatherer, PhotonMaps, flags};
use crate::ecs::RayCounters;
use crate::photon_map::{GatherScratch, PhotonFilter, PhotonTree, QueryStats};
use bevy_ecs::prelude::*;
use glam::Vec3;
use serde::{Deserialize, Serialize};
use std::cell::RefCell;

/// Lights beyond this many ids are never classified (always penumbra: shadow rays as
/// usual), so the per-point classes live in a fixed array on the stack.
pub const MAX_CLASSIFIED_LIGHTS: usize = 32;

/// Which shadow-photon test the shading stage applies (the `shadow_test` slot).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ShadowTestMode {
    /// Always cast shadow rays (the baseline).
    #[default]
    Off,
    /// Count direct and shadow photons per light (Jensen & Christensen 1995).
    Full,
    /// Shadow photons only, lit below a fraction of the photons gathered (seed Figure 4).
    NoDirect,
}

/// The run's shadow test, inserted by the `shadow_test` slot. Absent = `Off`.
#[derive(Resource, Clone, Copy, Debug, PartialEq)]
pub struct ShadowTest {
    pub mode: ShadowTestMode,
    /// `no_direct`: lit when shadow photons < `threshold` × photons gathered.
    pub threshold: f32,
}

impl ShadowTest {
    pub const OFF: ShadowTest = ShadowTest { mode: ShadowTestMode::Off, threshold: 0.25 };

    /// Does the shadow-photon map also hold the direct photons (the `full` test)?
    pub fn needs_direct_photons(&self) -> bool {
        self.mode == ShadowTestMode::Full
    }
}

/// What the photons near a point say about one light.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LightClass {
    /// Fully visible: add the light with no shadow ray.
    Lit,
    /// Fully occluded: add nothing.
    Shadowed,
    /// Partly visible (or unknown): cast the usual shadow rays.
    Penumbra,
}

/// The classes of every light at one point.
pub type LightClasses = [LightClass; MAX_CLASSIFIED_LIGHTS];

/// Everything a shading pass needs to classify points: the test and the maps.
#[derive(Clone)]
pub struct ShadowClassifier<'a> {
    pub test: ShadowTest,
    /// Direct (for `full`) and shadow photons of every light.
    pub shadow: Option<&'a dyn PhotonTree>,
    /// The global map (its indirect photons are the `no_direct` denominator).
    pub global: Option<&'a dyn PhotonTree>,
    /// The run's gatherer with its automatic radii resolved for the maps' density.
    pub gatherer: Option<std::sync::Arc<dyn Gatherer>>,
    pub num_lights: usize,
}

impl<'a> ShadowClassifier<'a> {
    /// A classifier that says "penumbra" everywhere (shadow rays as usual).
    pub fn off() -> ShadowClassifier<'static> {
        ShadowClassifier { test: ShadowTest::OFF, shadow: None, global: None, gatherer: None, num_lights: 0 }
    }

    /// The classifier of a run: `Off` unless the test is on and the shadow-photon stage
    /// built its map.
    pub fn new(test: Option<&ShadowTest>, maps: Option<&'a PhotonMaps>, gather: Option<&'a GatherRes>, num_lights: usize) -> ShadowClassifier<'a> {
        let test = test.copied().unwrap_or(ShadowTest::OFF);
        let (Some(maps), Some(gather)) = (maps, gather) else { return ShadowClassifier::off() };
        if test.mode == ShadowTestMode::Off || !maps.shadow_built {
            return ShadowClassifier::off();
        }
        // Direct + shadow photons are about as dense as the global map's photons.
        let density = maps.global_density.max(maps.caustic_density);
        ShadowClassifier { test, shadow: maps.shadow.as_deref(), global: maps.global.as_deref(), gatherer: Some(gather.0.resolved(density)), num_lights }
    }

    pub fn is_off(&self) -> bool {
        self.test.mode == ShadowTestMode::Off
    }

    /// Classifies every light at `p` (normal `n`, facing the viewer) into `out`, and
    /// counts the classes in `c`. With the test off, everything is penumbra and nothing
    /// is counted.
    pub fn classify(&self, p: Vec3, n: Vec3, c: &mut RayCounters, out: &mut LightClasses) {
        *out = [LightClass::Penumbra; MAX_CLASSIFIED_LIGHTS];
        let Some(gatherer) = self.gatherer.as_deref() else { return };
        if self.is_off() {
            return;
        }
        thread_local!(static SCRATCH: RefCell<[GatherScratch; 2]> = RefCell::new([GatherScratch::new(), GatherScratch::new()]));
        SCRATCH.with(|s| {
            let mut guard = s.borrow_mut();
            let [a, b] = &mut *guard;
            for (light, class) in out.iter_mut().enumerate().take(self.num_lights.min(MAX_CLASSIFIED_LIGHTS)) {
                *class = match self.test.mode {
                    ShadowTestMode::Full => self.full(gatherer, p, n, light as u16, a, c),
                    ShadowTestMode::NoDirect => self.no_direct(gatherer, p, n, light as u16, a, b, c),
                    ShadowTestMode::Off => LightClass::Penumbra,
                };
                match *class {
                    LightClass::Lit => c.points_lit_by_photons += 1,
                    LightClass::Shadowed => c.points_shadowed_by_photons += 1,
                    LightClass::Penumbra => c.points_in_penumbra += 1,
                }
            }
        });
    }

    /// `full`: the k nearest direct-or-shadow photons of `light` on this surface.
    fn full(&self, g: &dyn Gatherer, p: Vec3, n: Vec3, light: u16, scratch: &mut GatherScratch, c: &mut RayCounters) -> LightClass {
        let Some(tree) = self.shadow else {
            // Neither a direct nor a shadow photon anywhere: nothing is known.
            return LightClass::Penumbra;
        };
        let filter = PhotonFilter::ALL.with_light(light).with_normal(n, PhotonFilter::DEFAULT_MIN_COS);
        let found = gather(g, tree, p, &filter, scratch, c);
        let photons = tree.photons();
        let (mut direct, mut shadow) = (0u32, 0u32);
        for nb in found.photons {
            let ph = photons.photon(nb.index as usize);
            if ph.has(flags::SHADOW) {
                shadow += 1;
            } else if ph.has(flags::DIRECT) {
                direct += 1;
            }
        }
        match (direct, shadow) {
            (0, 0) => LightClass::Penumbra,
            (_, 0) => LightClass::Lit,
            (0, _) => LightClass::Shadowed,
            _ => LightClass::Penumbra,
        }
    }

    /// `no_direct`: the fraction of `light`'s shadow photons among the photons gathered
    /// (its shadow photons and the global map's indirect photons). The two maps are
    /// gathered separately and counted inside the smaller of the two radii, which holds
    /// the nearest photons of their union.
    #[allow(clippy::too_many_arguments)]
    fn no_direct(&self, g: &dyn Gatherer, p: Vec3, n: Vec3, light: u16, sa: &mut GatherScratch, sb: &mut GatherScratch, c: &mut RayCounters) -> LightClass {
        let Some(global) = self.global else { return LightClass::Penumbra };
        let Some(tree) = self.shadow else {
            // The stage ran and stored no shadow photon: nothing occludes any light.
            return LightClass::Lit;
        };
        let on_surface = PhotonFilter::ALL.with_normal(n, PhotonFilter::DEFAULT_MIN_COS);
        let shadow = gather(g, tree, p, &on_surface.with_light(light).with_flags(flags::SHADOW, flags::SHADOW), sa, c);
        let indirect = gather(g, global, p, &on_surface.with_flags(flags::DIRECT, 0), sb, c);
        let r2 = shadow.r2.min(indirect.r2);
        let ns = shadow.photons.iter().filter(|nb| nb.dist2 <= r2).count();
        // Antiphoton casting leaves indirect photons in ±pairs wherever a bounced path
        // crossed a surface behind its first hit; such a pair is no light. So the indirect
        // photons are counted net: an antiphoton takes one photon away (with standard
        // casting there are none). Counted gross, the pairs inside a closed object made
        // the shadow photons there look few, and the light leaked in.
        let photons = global.photons();
        let (mut plus, mut minus) = (0usize, 0usize);
        for nb in indirect.photons.iter().filter(|nb| nb.dist2 <= r2) {
            if photons.photon(nb.index as usize).has(flags::ANTI) {
                minus += 1;
            } else {
                plus += 1;
            }
        }
        let ni = plus.saturating_sub(minus);
        let total = ns + ni;
        if total == 0 {
            return LightClass::Penumbra;
        }
        if (ns as f32) < self.test.threshold * total as f32 { LightClass::Lit } else { LightClass::Penumbra }
    }
}

/// One gather, its work counted like the density estimates'.
fn gather<'s>(
    g: &dyn Gatherer,
    tree: &dyn PhotonTree,
    p: Vec3,
    filter: &PhotonFilter,
    scratch: &'s mut GatherScratch,
    c: &mut RayCounters,
) -> crate::photon_map::Gathered<'s> {
    let mut st = QueryStats::default();
    let found = g.gather(tree, p, filter, scratch, &mut st);
    c.gather_queries += 1;
    c.tree_nodes_visited += st.nodes_visited;
    c.photons_tested += st.photons_tested;
    found
}

/// Inserted by the shadow-photon stage once it has run: the photon-tree stage then builds
/// the `shadow` map (possibly empty) in [`PhotonMaps`].
#[derive(Resource, Clone, Copy, Debug, Default)]
pub struct ShadowPhotonsCast;

/// Why a `shadow_test` variant has nothing to classify with, or nobody to ask it, if so:
/// asked of the chosen photon and shading variants' capabilities.
pub fn shadow_test_skip_reason(ctx: &crate::ecs::PlanContext) -> Option<String> {
    let deposits = ctx.caps("photons").stores_shadow_photons && !ctx.is_skipped("photons");
    if ctx.is_skipped("shadow_photons") && !deposits {
        return Some("no shadow photons are cast (the shadow_photons stage is left out): shadow rays everywhere".into());
    }
    if !ctx.caps("shade").consults_shadow_test {
        return Some(format!("shade variant `{}` does not consult the shadow test", ctx.name_of("shade")));
    }
    None
}
