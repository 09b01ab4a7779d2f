//! The integrators: Whitted ray tracing (the textbook's section 5.4) and path tracing (the
//! reference for global illumination), and the shading they share. Both see a material only
//! through radiant-shading's [`Bsdf`]: its `f`, `pdf` and `sample_f`, its specular split and
//! its local light model.

use glam::Vec3;
use radiant_scene::{Shading, WorldLight};
use radiant_shading::{
    BaseSplit, Bsdf, HairBsdf, HairFrame, KajiyaKay, Surface, ambient_response, incident, sanitize,
    shade_split,
};

use crate::hair::exit_point;
use crate::layer::Segment;
use crate::ray::{ErrPoint, Ray, RayCone, spawn_ray, spawn_ray_between, spawn_ray_to};
use crate::sampling::{Sampler, Sampling, power_heuristic, triangle_point};
use crate::scene::{FibreHit, Instance, Interaction, MAX_CUT_OUTS, TraceScene};

/// Settings shared by the integrators.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TraceSettings {
    /// The most bounces after the primary hit (Whitted: reflection and refraction depth).
    pub max_depth: u32,
    /// Samples per pixel (path tracer).
    pub spp: u32,
    /// Random seed (path tracer). The image is a function of the seed alone, whatever the
    /// number of threads.
    pub seed: u64,
    /// Radiance seen by primary rays that leave the scene, in both tracers; `None` shows the
    /// environment. Every other ray that leaves the scene sees the environment, the ambient
    /// light's uniform radiance `La`.
    pub background: Option<Vec3>,
    /// A Whitted path stops once its remaining weight falls below this.
    pub cutoff: f32,
    /// Where the path tracer's numbers come from.
    pub sampler: Sampling,
    /// Whether the path tracer samples the environment image as a light (next-event
    /// estimation, combined with BSDF sampling by multiple importance sampling). Off, the
    /// image is found only by paths that escape: the same mean, more noise
    /// (`tests/environment.rs` measures how much).
    pub sample_environment: bool,
}

impl Default for TraceSettings {
    fn default() -> Self {
        Self {
            max_depth: 8,
            spp: 64,
            seed: 0,
            background: None,
            cutoff: 1e-3,
            sampler: Sampling::default(),
            sample_environment: true,
        }
    }
}

/// Rays cast, by kind.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RayCounts {
    /// Camera rays.
    pub primary: u64,
    /// Visibility rays towards lights.
    pub shadow: u64,
    /// Mirror and Fresnel reflection rays.
    pub reflection: u64,
    /// Refraction rays.
    pub refraction: u64,
    /// Path-tracer bounce rays (sampled from the BRDF).
    pub bounce: u64,
}

impl RayCounts {
    /// All rays.
    pub fn total(&self) -> u64 {
        self.primary + self.shadow + self.reflection + self.refraction + self.bounce
    }

    /// Adds `other` to these counts.
    pub fn add(&mut self, other: &RayCounts) {
        self.primary += other.primary;
        self.shadow += other.shadow;
        self.reflection += other.reflection;
        self.refraction += other.refraction;
        self.bounce += other.bounce;
    }
}

/// Where a ray's counts go, and where asked for its segment (for [`TracedLayer`]).
///
/// [`TracedLayer`]: crate::TracedLayer
pub(crate) struct Tally<'a> {
    pub(crate) rays: &'a mut RayCounts,
    pub(crate) segments: Option<&'a mut Vec<Segment>>,
}

impl<'a> Tally<'a> {
    /// Counts only.
    pub(crate) fn counting(rays: &'a mut RayCounts) -> Self {
        Self {
            rays,
            segments: None,
        }
    }

    /// Notes that `ray` was cast up to parameter `t`.
    fn record(&mut self, ray: &Ray, t: f32) {
        if let Some(s) = self.segments.as_deref_mut() {
            s.push(Segment {
                o: ray.o,
                d: ray.d,
                t,
            });
        }
    }
}

/// The normals facing the side the ray came from: `(geometric, shading)`.
fn facing(it: &Interaction) -> (Vec3, Vec3) {
    if it.front {
        (it.ng, it.ns)
    } else {
        (-it.ng, -it.ns)
    }
}

/// The radiance a raster pass would give this hit: the entity's own model, evaluated at the hit
/// as the GPU evaluates it per fragment (or per face or vertex), seen from the ray's origin,
/// with each shadow-casting light scaled by a shadow ray from the hit itself, as the raster
/// passes scale it by their shadow maps per fragment. This is how non-ray-traced entities look
/// in reflections and with `--backend cpu`, so both agree with the raster image.
pub fn raster_equivalent(
    scene: &TraceScene,
    inst: &Instance,
    it: &Interaction,
    eye: Vec3,
    counts: &mut RayCounts,
) -> Vec3 {
    shade_as_raster(scene, inst, it, eye, &mut Tally::counting(counts))
}

/// [`raster_equivalent`], its shadow rays told to `tally`.
fn shade_as_raster(
    scene: &TraceScene,
    inst: &Instance,
    it: &Interaction,
    eye: Vec3,
    tally: &mut Tally<'_>,
) -> Vec3 {
    // The material with its maps read at the hit (Phong); flat and Gouraud shading read the
    // maps they light with where the GPU's passes do: at the face's centroid and at each
    // vertex, at level 0. Each model's split is taken with the material's own base-colour
    // factor, as on the GPU (`Instance::material_for_lighting_at`).
    let m = &inst.material_at(it);
    let lights: &radiant_scene::LightSet = &lights_through_shadows(scene, inst, it, tally);
    let flip = if it.front { 1.0 } else { -1.0 };
    // The base colour is multiplied in per pixel in every lit pass, as the GPU does it: the
    // flat and Gouraud passes interpolate the two parts of the lighting (what the base colour
    // multiplies and the rest), and the texture is read at the pixel's own uv: `m.kd`, which
    // `material_at` read there.
    let base = m.kd;
    // The lit models read the environment image through its prefiltered maps where they
    // evaluate the BRDF, as the GPU does.
    let lit_split = |s: &Surface, lit: &radiant_scene::Material| {
        let v = (eye - s.position).normalize_or_zero();
        shade_split(s, eye, inst.resolved(lit), lights)
            + environment_split(scene, inst.resolved(lit), s.normal, v)
    };
    let split = match inst.shading {
        Shading::Unlit => return sanitize(m.emission + m.ka * scene.constant_ambient()),
        // The baked mesh's vertex colours hold the irradiance / π, already in `m.kd`; the
        // emission leaves the front only, as in the solve and the path tracer (the GPU's
        // radiosity pass draws both sides too, and does the same).
        Shading::Radiosity => {
            let emission = if it.front { m.emission } else { Vec3::ZERO };
            return sanitize(m.kd + emission);
        }
        Shading::Flat => {
            let c = (it.corners[0] + it.corners[1] + it.corners[2]) / 3.0;
            let s = Surface {
                position: c,
                normal: it.ng * flip,
            };
            let lit = inst.material_for_lighting_at(m, Some(it.centroid_uvs()));
            lit_split(&s, &lit)
        }
        Shading::Gouraud => {
            let b = gouraud_weights(it);
            (0..3)
                .map(|k| {
                    let s = Surface {
                        position: it.corners[k],
                        normal: it.vertex_normals[k] * flip,
                    };
                    let lit = inst.material_for_lighting_at(m, Some(it.corner_uvs[k]));
                    lit_split(&s, &lit) * Vec3::splat(b[k])
                })
                .fold(BaseSplit::ZERO, |a, b| a + b)
        }
        Shading::Phong | Shading::RayTraced => {
            let s = Surface {
                position: it.p.p,
                normal: it.ns * flip,
            };
            let lit = inst.material_for_lighting_at(m, None);
            lit_split(&s, &lit)
        }
    };
    sanitize(split.at(base))
}

/// The environment image's split sum at a point of unit normal `n` seen from unit `v`
/// ([`radiant_shading::environment_split`], on the maps it shares with the raster passes);
/// nothing without an image.
fn environment_split(
    scene: &TraceScene,
    material: radiant_shading::ResolvedMaterial<'_>,
    n: Vec3,
    v: Vec3,
) -> BaseSplit {
    scene.environment.as_ref().map_or(BaseSplit::ZERO, |e| {
        radiant_shading::environment_split(material, &e.environment, e.prefiltered(), n, v)
    })
}

/// The scene's lights as they reach hit `it` of `inst`: each shadow-casting light scaled by
/// the visibility of its shadow ray from the hit (the lighting is linear in each light's
/// strength, so this is shading with the shadow applied per light). Unchanged for an instance
/// that receives no shadows, or an unlit one.
fn lights_through_shadows<'s>(
    scene: &'s TraceScene,
    inst: &Instance,
    it: &Interaction,
    tally: &mut Tally<'_>,
) -> std::borrow::Cow<'s, radiant_scene::LightSet> {
    // Copied only once some light is (partly) blocked: a lit hit allocates nothing.
    let mut lights = std::borrow::Cow::Borrowed(&scene.lights);
    if !inst.receives_shadows || matches!(inst.shading, Shading::Unlit | Shading::Radiosity) {
        return lights;
    }
    for (i, light) in scene.lights.lights.iter().enumerate() {
        if !scene.lights.casts_shadows(i) {
            continue;
        }
        let Some(inc) = incident(light, it.p.p) else {
            continue;
        };
        let n = if it.ng.dot(inc.direction) >= 0.0 {
            it.ng
        } else {
            -it.ng
        };
        let v = visibility(scene, &it.p, n, light, inc.direction, tally);
        if v < 1.0 {
            scale_light(&mut lights.to_mut().lights[i], v);
        }
    }
    lights
}

/// Scales `light`'s strength (intensity or irradiance) by `f`.
fn scale_light(light: &mut WorldLight, f: f32) {
    match light {
        WorldLight::Point { light, .. } => light.intensity *= f,
        WorldLight::Spot { light, .. } => light.intensity *= f,
        WorldLight::Directional { irradiance, .. } => *irradiance *= f,
    }
}

/// Barycentric weights of the hit point in its triangle (recovered from the world corners).
fn gouraud_weights(it: &Interaction) -> [f32; 3] {
    let [a, b, c] = it.corners;
    let v0 = b - a;
    let v1 = c - a;
    let v2 = it.p.p - a;
    let d00 = v0.dot(v0);
    let d01 = v0.dot(v1);
    let d11 = v1.dot(v1);
    let d20 = v2.dot(v0);
    let d21 = v2.dot(v1);
    let denom = d00 * d11 - d01 * d01;
    if denom.abs() < f32::MIN_POSITIVE || !denom.is_finite() {
        return [1.0, 0.0, 0.0];
    }
    let v = ((d11 * d20 - d01 * d21) / denom).clamp(0.0, 1.0);
    let w = ((d00 * d21 - d01 * d20) / denom).clamp(0.0, 1.0 - v);
    [1.0 - v - w, v, w]
}

/// How much of `light` reaches `p` along a shadow ray: 0 where it is blocked, less than 1
/// behind blended surfaces ([`TraceScene::transmittance`]).
fn visibility(
    scene: &TraceScene,
    p: &ErrPoint,
    n: Vec3,
    light: &WorldLight,
    l: Vec3,
    tally: &mut Tally<'_>,
) -> f32 {
    tally.rays.shadow += 1;
    let ray = match light.position() {
        Some(position) => spawn_ray_to(p, n, position),
        None => spawn_ray(p, n, l),
    };
    // Blocked or not, the whole ray is what the answer depends on.
    tally.record(&ray, ray.t_max);
    scene.transmittance(&ray)
}

/// A point being shaded: where, which way it faces, and towards where it reflects.
struct ShadingPoint {
    p: ErrPoint,
    /// Geometric normal on the side the ray came from.
    n_geo: Vec3,
    /// Shading normal on that side.
    n_sh: Vec3,
    /// Unit vector towards the viewer.
    wo: Vec3,
    /// Whether shadows fall here ([`Instance::receives_shadows`]): where not, no shadow ray is
    /// cast and every light arrives whole.
    receives: bool,
}

/// Direct light from the point, spot and directional lights at a hit, with shadow rays:
/// `bsdf`'s normalised BRDF (`normalized_only`, the path tracer's rule) or its textbook local
/// model in the material's own form (Whitted).
fn direct_delta(
    scene: &TraceScene,
    bsdf: &Bsdf<'_>,
    sp: &ShadingPoint,
    tally: &mut Tally<'_>,
    normalized_only: bool,
) -> Vec3 {
    let ShadingPoint {
        p,
        n_geo,
        n_sh,
        wo,
        receives,
    } = sp;
    let (n_geo, n_sh, wo) = (*n_geo, *n_sh, *wo);
    let mut sum = Vec3::ZERO;
    for (i, light) in scene.lights.lights.iter().enumerate() {
        let Some(inc) = incident(light, p.p) else {
            continue;
        };
        let l = inc.direction;
        if n_sh.dot(l) <= 0.0 || n_geo.dot(l) <= 0.0 {
            continue;
        }
        let f = if normalized_only {
            bsdf.f(wo, l) * inc.irradiance * n_sh.dot(l)
        } else {
            bsdf.reflected(wo, l, inc.irradiance)
        };
        if f.max_element() <= 0.0 {
            continue;
        }
        // A light marked NoShadows, or a receiver that opts out, casts no shadow ray.
        let v = if *receives && scene.lights.casts_shadows(i) {
            visibility(scene, p, n_geo, light, l, tally)
        } else {
            1.0
        };
        if v > 0.0 {
            sum += f * v;
        }
    }
    sum
}

/// A ray leaving fibre hit `fh` towards `target` (a light's position) or, without one, along
/// unit `l`: it starts just outside the fibre on the side it leaves by.
fn fibre_ray(fh: &FibreHit, l: Vec3, target: Option<Vec3>) -> Ray {
    let o = exit_point(fh.axis, fh.radius, fh.tangent, l, fh.normal);
    match target {
        Some(q) => Ray {
            o,
            d: q - o,
            t_max: 1.0 - 1e-4,
        },
        None => Ray::new(o, l),
    }
}

/// How much of `light` (unit direction `l` from the fibre) reaches fibre hit `fh`.
fn fibre_visibility(
    scene: &TraceScene,
    fh: &FibreHit,
    light: &WorldLight,
    l: Vec3,
    tally: &mut Tally<'_>,
) -> f32 {
    tally.rays.shadow += 1;
    let ray = fibre_ray(fh, l, light.position());
    tally.record(&ray, ray.t_max);
    scene.transmittance(&ray)
}

/// The direct light from the point, spot and directional lights at fibre hit `fh`, each
/// light's irradiance (on a surface facing it) through `response(l, E)`, with shadow rays.
fn fibre_direct(
    scene: &TraceScene,
    inst: &Instance,
    fh: &FibreHit,
    tally: &mut Tally<'_>,
    response: impl Fn(Vec3, Vec3) -> Vec3,
) -> Vec3 {
    let mut sum = Vec3::ZERO;
    for (i, light) in scene.lights.lights.iter().enumerate() {
        let Some(inc) = incident(light, fh.p.p) else {
            continue;
        };
        let f = response(inc.direction, inc.irradiance);
        if f.max_element() <= 0.0 {
            continue;
        }
        let v = if inst.receives_shadows && scene.lights.casts_shadows(i) {
            fibre_visibility(scene, fh, light, inc.direction, tally)
        } else {
            1.0
        };
        sum += f * v;
    }
    sum
}

/// Kajiya-Kay at fibre hit `fh` seen from unit `wo`: the ambient light on its diffuse
/// colour and every light through shadow rays (as the raster hair pass lights it, with its
/// shadow maps).
fn kajiya_kay_lit(
    scene: &TraceScene,
    inst: &Instance,
    fh: &FibreHit,
    wo: Vec3,
    tally: &mut Tally<'_>,
) -> Vec3 {
    let kk = KajiyaKay::new(&fh.fibre, fh.color);
    let ambient = kk.diffuse * scene.constant_ambient();
    ambient
        + fibre_direct(scene, inst, fh, tally, |l, e| {
            kk.reflected(fh.tangent, l, wo, e)
        })
}

/// Russian roulette once a path is long enough to matter little: `beta` reweighted, or
/// `None` where the path ends.
fn roulette(beta: Vec3, depth: u32, rng: &mut impl Sampler) -> Option<Vec3> {
    if depth < 3 {
        return Some(beta);
    }
    let q = (1.0 - beta.max_element()).max(0.05);
    if rng.next_1d() < q {
        return None;
    }
    Some(beta / (1.0 - q))
}

/// The Whitted integrator.
pub struct Whitted<'a> {
    /// The scene.
    pub scene: &'a TraceScene,
    /// Settings.
    pub settings: &'a TraceSettings,
}

/// Where a Whitted ray is in its tree: its depth (reflections and refractions so far), the
/// weight it carries to the pixel, the blended surfaces it has passed at this depth, and its
/// cone (for mip levels), if it has one.
#[derive(Clone, Copy)]
struct Step {
    depth: u32,
    weight: f32,
    layers: usize,
    cone: Option<RayCone>,
}

impl Step {
    /// A reflected or refracted ray of weight `w` leaving a hit `distance` along this one.
    fn bounce(self, w: f32, distance: f32) -> Self {
        Self {
            depth: self.depth + 1,
            weight: self.weight * w,
            layers: 0,
            cone: self.cone.map(|c| c.continued(distance)),
        }
    }
}

impl Whitted<'_> {
    /// Radiance along `ray`. Ray-traced entities get shadows, mirror reflection and Fresnel-split
    /// refraction; every other entity is shaded with its own model ([`raster_equivalent`]).
    /// Maps are read at level 0; [`radiance_in_cone`](Self::radiance_in_cone) picks levels.
    pub fn radiance(&self, ray: &Ray, counts: &mut RayCounts) -> Vec3 {
        self.radiance_of(ray, None, &mut Tally::counting(counts))
    }

    /// [`radiance`](Self::radiance) of a ray with footprint `cone`: maps are read at the mip
    /// level its width calls for at each hit, reflected and refracted rays continuing it.
    pub fn radiance_in_cone(&self, ray: &Ray, cone: RayCone, counts: &mut RayCounts) -> Vec3 {
        self.radiance_of(ray, Some(cone), &mut Tally::counting(counts))
    }

    /// [`radiance_in_cone`](Self::radiance_in_cone), with every ray it casts (closest-hit and
    /// shadow rays alike) appended to `segments` as far as it went: what this pixel's value
    /// depends on, for [`TracedLayer`](crate::TracedLayer).
    pub fn radiance_recorded(
        &self,
        ray: &Ray,
        cone: RayCone,
        counts: &mut RayCounts,
        segments: &mut Vec<Segment>,
    ) -> Vec3 {
        let mut tally = Tally {
            rays: counts,
            segments: Some(segments),
        };
        self.radiance_of(ray, Some(cone), &mut tally)
    }

    fn radiance_of(&self, ray: &Ray, cone: Option<RayCone>, tally: &mut Tally<'_>) -> Vec3 {
        let step = Step {
            depth: 0,
            weight: 1.0,
            layers: 0,
            cone,
        };
        sanitize(self.trace(ray, step, tally))
    }

    /// The radiance along `ray`; a blended hit gives `coverage · surface + (1 − coverage) ·
    /// what is behind it`, the ray continued at the same depth, and a culled back face
    /// ([`Instance::culls`]) what is behind it.
    fn trace(&self, ray: &Ray, step: Step, tally: &mut Tally<'_>) -> Vec3 {
        let scene = self.scene;
        let hit = scene.intersect(ray);
        tally.record(ray, hit.map_or(ray.t_max, |h| h.t));
        let Some(hit) = hit else {
            // What a ray leaving the scene sees: the ambient lights and the environment image
            // in its direction (exactly, so that mirrors and glass show it).
            let sky = scene.lights.ambient
                + scene
                    .environment
                    .as_ref()
                    .map_or(Vec3::ZERO, |s| s.radiance(ray.d));
            return match step.depth {
                0 => self.settings.background.unwrap_or(sky),
                _ => sky,
            };
        };
        let it = scene.interaction_in_cone(ray, &hit, step.cone);
        let inst = scene.instance(hit.instance);
        // A culled back face is passed as a surface of no coverage.
        let (surface, a) = if inst.culls(&it) {
            (Vec3::ZERO, 0.0)
        } else {
            (
                self.surface(ray, &hit, &it, inst, step, tally),
                inst.coverage_at(hit.prim, hit.b),
            )
        };
        let through = step.weight * (1.0 - a);
        if a >= 1.0 || step.layers >= MAX_CUT_OUTS || through <= self.settings.cutoff {
            return surface * a;
        }
        tally.rays.refraction += 1;
        let (n_geo, _) = facing(&it);
        let behind = spawn_ray(&it.p, -n_geo, ray.d);
        let distance = (it.p.p - ray.o).length();
        let next = Step {
            weight: through,
            layers: step.layers + 1,
            cone: step.cone.map(|c| c.continued(distance)),
            ..step
        };
        surface * a + self.trace(&behind, next, tally) * (1.0 - a)
    }

    /// The radiance leaving the surface at `it` towards the ray's origin.
    fn surface(
        &self,
        ray: &Ray,
        hit: &crate::Hit,
        it: &Interaction,
        inst: &Instance,
        step: Step,
        tally: &mut Tally<'_>,
    ) -> Vec3 {
        let scene = self.scene;
        let it = *it;
        if let Some(fh) = scene.fibre_at(hit, &it) {
            return kajiya_kay_lit(scene, inst, &fh, -ray.d.normalize(), tally);
        }
        if inst.shading != Shading::RayTraced {
            return shade_as_raster(scene, inst, &it, ray.o, tally);
        }
        let m = &inst.material_at(&it);
        let wo = -ray.d.normalize();
        let (n_geo, n_sh) = facing(&it);
        // The uniform ambient light, and the environment image by its prefiltered maps as
        // the raster passes read it (the mirror and glass parts below see it exactly).
        let mut l = ambient_response(inst.resolved(m), n_sh, wo) * scene.lights.ambient
            + environment_split(scene, inst.resolved(m), n_sh, wo).at(m.kd);
        if it.front {
            l += m.emission;
        }
        let sp = ShadingPoint {
            p: it.p,
            n_geo,
            n_sh,
            wo,
            receives: inst.receives_shadows,
        };
        let bsdf = Bsdf::new(inst.resolved(m), it.frame(n_sh), n_geo, it.front);
        l += direct_delta(scene, &bsdf, &sp, tally, false);
        if step.depth >= self.settings.max_depth {
            return l;
        }
        let distance = (it.p.p - ray.o).length();
        let split = bsdf.specular_split(wo);
        if let Some((t, w)) = split.transmission
            && step.weight * w.max_element() > self.settings.cutoff
        {
            tally.rays.refraction += 1;
            let r = spawn_ray(&it.p, n_geo, t);
            l += w * self.trace(&r, step.bounce(w.max_element(), distance), tally);
        }
        let rw = split.reflection_weight;
        if step.weight * rw.max_element() > self.settings.cutoff {
            tally.rays.reflection += 1;
            let r = spawn_ray(&it.p, n_geo, split.reflection);
            l += rw * self.trace(&r, step.bounce(rw.max_element(), distance), tally);
        }
        l
    }
}

/// The path tracer: unbiased global illumination with the normalised BRDFs.
pub struct PathTracer<'a> {
    /// The scene.
    pub scene: &'a TraceScene,
    /// Settings.
    pub settings: &'a TraceSettings,
}

impl PathTracer<'_> {
    /// One sample of the radiance along `ray`, its maps read at level 0.
    pub fn radiance(&self, ray: &Ray, rng: &mut impl Sampler, counts: &mut RayCounts) -> Vec3 {
        sanitize(self.trace(*ray, None, rng, &mut Tally::counting(counts)))
    }

    /// [`radiance`](Self::radiance) of a ray with footprint `cone`: maps are read at the mip
    /// level its width calls for at each hit. Every bounce continues the cone as a mirror would
    /// (a rough bounce's wider footprint is not modelled, so deeper hits read finer levels than
    /// they could, which adds noise but no blur).
    pub fn radiance_in_cone(
        &self,
        ray: &Ray,
        cone: RayCone,
        rng: &mut impl Sampler,
        counts: &mut RayCounts,
    ) -> Vec3 {
        sanitize(self.trace(*ray, Some(cone), rng, &mut Tally::counting(counts)))
    }

    fn trace(
        &self,
        mut ray: Ray,
        mut cone: Option<RayCone>,
        rng: &mut impl Sampler,
        tally: &mut Tally<'_>,
    ) -> Vec3 {
        let scene = self.scene;
        let env = scene.lights.ambient;
        let sky = scene.environment.as_deref();
        let mut l = Vec3::ZERO;
        let mut beta = Vec3::ONE;
        let mut specular = true;
        let mut prev_pdf = 0.0f32;
        // The normals (geometric, shading) of the last vertex if it sampled the environment
        // image (next-event estimation), so that a ray escaping from it in a direction that
        // sampling could have drawn is weighted against that sample.
        let mut sky_sampled: Option<(Vec3, Vec3)> = None;
        let mut prev_p = ray.o;
        let mut layers = 0;
        let mut depth = 0;
        while depth <= self.settings.max_depth {
            let Some(hit) = scene.intersect(&ray) else {
                let image = sky.map_or(Vec3::ZERO, |s| {
                    let w = match sky_sampled {
                        Some((n_geo, n_sh))
                            if !specular && n_geo.dot(ray.d) > 0.0 && n_sh.dot(ray.d) > 0.0 =>
                        {
                            power_heuristic(prev_pdf, s.pdf(ray.d))
                        }
                        _ => 1.0,
                    };
                    s.radiance(ray.d) * w
                });
                l += beta
                    * match depth {
                        0 => self.settings.background.unwrap_or(env + image),
                        _ => env + image,
                    };
                break;
            };
            let it = scene.interaction_in_cone(&ray, &hit, cone);
            cone = cone.map(|c| c.continued((it.p.p - ray.o).length()));
            let inst = scene.instance(hit.instance);
            // A blended surface is passed with probability 1 − coverage, the path unchanged
            // (at the same depth, up to MAX_CUT_OUTS times).
            let a = inst.coverage_at(hit.prim, hit.b);
            if a < 1.0 && layers < MAX_CUT_OUTS && rng.next_1d() >= a {
                layers += 1;
                tally.rays.refraction += 1;
                let (n_geo, _) = facing(&it);
                ray = spawn_ray(&it.p, -n_geo, ray.d);
                continue;
            }
            let m = &inst.material_at(&it);
            // Emission, weighted against light sampling unless the last bounce was specular.
            if it.front && m.emission.max_element() > 0.0 {
                let w = if specular {
                    1.0
                } else {
                    match scene.emitter_of.get(&(hit.instance, hit.prim)) {
                        Some(&e) => {
                            let em = &scene.emitters[e as usize];
                            let to = it.p.p - prev_p;
                            let d2 = to.length_squared();
                            let cos_l = em.n.dot(-to.normalize_or_zero()).abs();
                            let light_pdf = scene.emitter_probability(e as usize) * d2
                                / (cos_l * em.area).max(1e-20);
                            power_heuristic(prev_pdf, light_pdf)
                        }
                        None => 1.0,
                    }
                };
                l += beta * m.emission * w;
            }
            if depth == self.settings.max_depth {
                break;
            }
            let wo = -ray.d.normalize();
            if let Some(fh) = scene.fibre_at(&hit, &it) {
                let (direct, next) = self.fibre_vertex(inst, &fh, wo, rng, tally);
                l += beta * direct;
                let Some((weight, pdf, next)) = next else {
                    break;
                };
                tally.rays.bounce += 1;
                let Some(b) = roulette(beta * weight, depth, rng) else {
                    break;
                };
                beta = b;
                if !beta.is_finite() || beta.max_element() <= 0.0 {
                    break;
                }
                (specular, prev_pdf, prev_p, ray) = (false, pdf, it.p.p, next);
                sky_sampled = None;
                depth += 1;
                continue;
            }
            let (n_geo, n_sh) = facing(&it);
            let bsdf = Bsdf::new(inst.resolved(m), it.frame(n_sh), n_geo, it.front);
            if bsdf.is_black() {
                break;
            }

            // Next-event estimation: every delta light, and one emitter chosen by power.
            if bsdf.has_density() {
                let sp = ShadingPoint {
                    p: it.p,
                    n_geo,
                    n_sh,
                    wo,
                    receives: inst.receives_shadows,
                };
                l += beta * direct_delta(scene, &bsdf, &sp, tally, true);
                // One pair picks the emitter and the point on it.
                let [ue, u2] = rng.next_2d();
                if let Some((e, u1)) = scene.sample_emitter(ue) {
                    let em = &scene.emitters[e];
                    let (q, b) = triangle_point(&em.p, u1, u2);
                    let to = q - it.p.p;
                    let d2 = to.length_squared();
                    let wi = to / d2.sqrt();
                    let cos_l = em.n.dot(-wi);
                    let cos_s = n_sh.dot(wi);
                    if cos_l > 0.0 && cos_s > 0.0 && n_geo.dot(wi) > 0.0 && d2 > 0.0 {
                        let f = bsdf.f(wo, wi) * cos_s;
                        if f.max_element() > 0.0 {
                            let light_pdf = scene.emitter_probability(e) * d2 / (cos_l * em.area);
                            tally.rays.shadow += 1;
                            let target = ErrPoint {
                                p: q,
                                err: q.abs() * crate::ray::gamma(7),
                            };
                            let r = spawn_ray_between(&it.p, n_geo, &target, em.n);
                            let v = scene.transmittance(&r);
                            if v > 0.0 {
                                let w = power_heuristic(light_pdf, bsdf.pdf(wo, wi));
                                let radiance = scene.emitter_radiance(em, b);
                                l += beta * f * radiance * (w * v / light_pdf);
                            }
                        }
                    }
                }
                // The environment image: one direction in proportion to its luminance.
                if let Some(s) = sky.filter(|_| self.settings.sample_environment) {
                    l += beta * s.direct(scene, &bsdf, &it.p, (n_geo, n_sh), wo, rng, tally);
                }
            }
            sky_sampled = (sky.is_some() && self.settings.sample_environment && bsdf.has_density())
                .then_some((n_geo, n_sh));

            // Sample the BSDF: one number chooses the part, two the direction.
            let (uc, u) = (rng.next_1d(), rng.next_2d());
            let Some(sample) = bsdf.sample_f(wo, uc, u) else {
                break;
            };
            beta *= sample.weight;
            let wi = sample.wi;
            specular = sample.kind.is_specular();
            if specular {
                prev_pdf = 0.0;
                if wi.dot(n_geo) < 0.0 {
                    tally.rays.refraction += 1;
                } else {
                    tally.rays.reflection += 1;
                }
            } else {
                prev_pdf = sample.pdf;
                tally.rays.bounce += 1;
            }
            let Some(b) = roulette(beta, depth, rng) else {
                break;
            };
            beta = b;
            if !beta.is_finite() || beta.max_element() <= 0.0 {
                break;
            }
            prev_p = it.p.p;
            ray = spawn_ray(&it.p, n_geo, wi);
            depth += 1;
        }
        l
    }

    /// A path's vertex on fibre hit `fh`, seen from unit `wo`, with Chiang et al.'s BSDF:
    /// the direct light (every delta light, and one emitter sampled with MIS), and the next
    /// direction's weight `f / pdf`, its density and its ray, unless the sample failed.
    fn fibre_vertex(
        &self,
        inst: &Instance,
        fh: &FibreHit,
        wo: Vec3,
        rng: &mut impl Sampler,
        tally: &mut Tally<'_>,
    ) -> (Vec3, Option<(Vec3, f32, Ray)>) {
        let scene = self.scene;
        let frame = HairFrame::new(fh.tangent, wo);
        let h = frame.to_local(fh.normal).y;
        let bsdf = HairBsdf::new(&fh.fibre, fh.color, h);
        let wo_l = frame.to_local(wo);
        let mut direct = fibre_direct(scene, inst, fh, tally, |l, e| {
            bsdf.f(wo_l, frame.to_local(l)) * e
        });
        let [ue, u2] = rng.next_2d();
        if let Some((e, u1)) = scene.sample_emitter(ue) {
            let em = &scene.emitters[e];
            let (q, b) = triangle_point(&em.p, u1, u2);
            let to = q - fh.p.p;
            let d2 = to.length_squared();
            let wi = to / d2.sqrt();
            let cos_l = em.n.dot(-wi);
            if cos_l > 0.0 && d2 > 0.0 {
                let wi_l = frame.to_local(wi);
                let f = bsdf.f(wo_l, wi_l);
                if f.max_element() > 0.0 {
                    let light_pdf = scene.emitter_probability(e) * d2 / (cos_l * em.area);
                    tally.rays.shadow += 1;
                    let v = scene.transmittance(&fibre_ray(fh, wi, Some(q)));
                    if v > 0.0 {
                        let w = power_heuristic(light_pdf, bsdf.pdf(wo_l, wi_l));
                        direct += f * scene.emitter_radiance(em, b) * (w * v / light_pdf);
                    }
                }
            }
        }
        let (uc, u) = (rng.next_1d(), rng.next_2d());
        let next = bsdf.sample_f(wo_l, uc, u).map(|s| {
            let wi = frame.to_world(s.wi).normalize();
            (s.f / s.pdf, s.pdf, fibre_ray(fh, wi, None))
        });
        (direct, next)
    }
}
