//! The integrators: Whitted ray tracing (the textbook's section 5.4) and path tracing (the
//! reference for global illumination), and the shading they share.

use glam::Vec3;
use radiant_scene::{Material, Shading, WorldLight};
use radiant_shading::{
    Lobe, Surface, brdf, fresnel_dielectric, incident, reflect, refract, sanitize, shade,
};

use crate::ray::{ErrPoint, Ray, spawn_ray, spawn_ray_between, spawn_ray_to};
use crate::sampling::{
    INV_PI, Rng, cosine_hemisphere, power_cosine, power_cosine_pdf, power_heuristic, triangle_point,
};
use crate::scene::{Instance, Interaction, TraceScene};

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
    /// Radiance seen by Whitted rays that leave the scene. (The path tracer sees the ambient
    /// light as its environment instead.)
    pub background: Vec3,
    /// A Whitted path stops once its remaining weight falls below this.
    pub cutoff: f32,
}

impl Default for TraceSettings {
    fn default() -> Self {
        Self {
            max_depth: 8,
            spp: 64,
            seed: 0,
            background: Vec3::ZERO,
            cutoff: 1e-3,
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
/// without shadows. This is how non-ray-traced entities look in reflections and with
/// `--backend cpu`, so both agree with the raster image.
pub fn raster_equivalent(scene: &TraceScene, inst: &Instance, it: &Interaction, eye: Vec3) -> Vec3 {
    let m = &inst.material;
    let lights = &scene.lights;
    let flip = if it.front { 1.0 } else { -1.0 };
    match inst.shading {
        Shading::Unlit => sanitize(m.emission + m.ka * lights.ambient),
        Shading::Flat => {
            let c = (it.corners[0] + it.corners[1] + it.corners[2]) / 3.0;
            let s = Surface {
                position: c,
                normal: it.ng * flip,
            };
            shade(&s, eye, m, m.lobe, lights)
        }
        Shading::Gouraud => {
            let b = gouraud_weights(it);
            (0..3)
                .map(|k| {
                    let s = Surface {
                        position: it.corners[k],
                        normal: it.vertex_normals[k] * flip,
                    };
                    shade(&s, eye, m, m.lobe, lights) * b[k]
                })
                .sum()
        }
        Shading::Phong | Shading::RayTraced => {
            let s = Surface {
                position: it.p.p,
                normal: it.ns * flip,
            };
            shade(&s, eye, m, m.lobe, lights)
        }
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

/// Whether a shadow ray from `p` towards `light` is blocked.
fn shadowed(
    scene: &TraceScene,
    p: &ErrPoint,
    n: Vec3,
    light: &WorldLight,
    l: Vec3,
    counts: &mut RayCounts,
) -> bool {
    counts.shadow += 1;
    let ray = match light {
        WorldLight::Point { position, .. } | WorldLight::Spot { position, .. } => {
            spawn_ray_to(p, n, *position)
        }
        WorldLight::Directional { .. } => spawn_ray(p, n, l),
    };
    scene.occluded(&ray)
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
}

/// Direct light from the point, spot and directional lights at a hit, with shadow rays.
/// `normalized_only` ignores the material's classic form (the path tracer's rule).
fn direct_delta(
    scene: &TraceScene,
    m: &Material,
    lobe: Lobe,
    sp: &ShadingPoint,
    counts: &mut RayCounts,
    normalized_only: bool,
) -> Vec3 {
    let ShadingPoint { p, n_geo, n_sh, wo } = sp;
    let (n_geo, n_sh, wo) = (*n_geo, *n_sh, *wo);
    let mut sum = Vec3::ZERO;
    for light in &scene.lights.lights {
        let Some(inc) = incident(light, p.p) else {
            continue;
        };
        let l = inc.direction;
        if n_sh.dot(l) <= 0.0 || n_geo.dot(l) <= 0.0 {
            continue;
        }
        let f = if normalized_only {
            brdf(m, lobe, n_sh, l, wo) * inc.irradiance * n_sh.dot(l)
        } else {
            radiant_shading::reflected(m, lobe, n_sh, l, wo, inc.irradiance)
        };
        if f.max_element() <= 0.0 {
            continue;
        }
        if !shadowed(scene, p, n_geo, light, l, counts) {
            sum += f;
        }
    }
    sum
}

/// The Whitted integrator.
pub struct Whitted<'a> {
    /// The scene.
    pub scene: &'a TraceScene,
    /// Settings.
    pub settings: &'a TraceSettings,
}

impl Whitted<'_> {
    /// Radiance along `ray`. Ray-traced entities get shadows, mirror reflection and Fresnel-split
    /// refraction; every other entity is shaded with its own model ([`raster_equivalent`]).
    pub fn radiance(&self, ray: &Ray, counts: &mut RayCounts) -> Vec3 {
        sanitize(self.trace(ray, 0, 1.0, counts))
    }

    fn trace(&self, ray: &Ray, depth: u32, weight: f32, counts: &mut RayCounts) -> Vec3 {
        let scene = self.scene;
        let Some(hit) = scene.intersect(ray) else {
            return self.settings.background;
        };
        let it = scene.interaction(ray, &hit);
        let inst = scene.instance(hit.instance);
        if inst.shading != Shading::RayTraced {
            return raster_equivalent(scene, inst, &it, ray.o);
        }
        let m = &inst.material;
        let d = ray.d.normalize();
        let wo = -d;
        let (n_geo, n_sh) = facing(&it);
        let mut l = m.ka * scene.lights.ambient;
        if it.front {
            l += m.emission;
        }
        let sp = ShadingPoint {
            p: it.p,
            n_geo,
            n_sh,
            wo,
        };
        l += direct_delta(scene, m, m.lobe, &sp, counts, false);
        if depth >= self.settings.max_depth {
            return l;
        }
        let mirror_dir = {
            let r = reflect(d, n_sh);
            if r.dot(n_geo) > 0.0 {
                r
            } else {
                reflect(d, n_geo)
            }
        };
        let mut reflect_weight = m.kr;
        if m.kt.max_element() > 0.0 {
            let eta_rel = if it.front { 1.0 / m.ior } else { m.ior };
            let cos_i = wo.dot(n_sh).clamp(0.0, 1.0);
            let f = fresnel_dielectric(cos_i, 1.0 / eta_rel);
            match refract(d, n_sh, eta_rel).filter(|t| t.dot(n_geo) < 0.0) {
                Some(t) => {
                    reflect_weight += m.kt * f;
                    let w = m.kt * (1.0 - f);
                    if weight * w.max_element() > self.settings.cutoff {
                        counts.refraction += 1;
                        let r = spawn_ray(&it.p, n_geo, t);
                        l += w * self.trace(&r, depth + 1, weight * w.max_element(), counts);
                    }
                }
                None => reflect_weight += m.kt,
            }
        }
        if weight * reflect_weight.max_element() > self.settings.cutoff {
            counts.reflection += 1;
            let r = spawn_ray(&it.p, n_geo, mirror_dir);
            l += reflect_weight
                * self.trace(&r, depth + 1, weight * reflect_weight.max_element(), counts);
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

/// Luminance weights for choosing a lobe.
fn weight(c: Vec3) -> f32 {
    (0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z).max(0.0)
}

struct Lobes {
    diffuse: f32,
    glossy: f32,
    mirror: f32,
    glass: f32,
    total: f32,
}

impl Lobes {
    fn of(m: &Material) -> Self {
        let (diffuse, glossy, mirror, glass) =
            (weight(m.kd), weight(m.ks), weight(m.kr), weight(m.kt));
        Self {
            diffuse,
            glossy,
            mirror,
            glass,
            total: diffuse + glossy + mirror + glass,
        }
    }

    /// The density of sampling `wi` through the continuous lobes (including choosing them).
    fn pdf(&self, m: &Material, lobe: Lobe, n: Vec3, wo: Vec3, wi: Vec3) -> f32 {
        if self.total <= 0.0 {
            return 0.0;
        }
        let cos = n.dot(wi);
        if cos <= 0.0 {
            return 0.0;
        }
        let e = m.shininess.max(0.0);
        let pd = cos * INV_PI;
        let pg = match lobe {
            Lobe::Phong => power_cosine_pdf(e, reflect(-wo, n).dot(wi)),
            Lobe::BlinnPhong => {
                let h = (wo + wi).normalize_or_zero();
                let woh = wo.dot(h);
                if woh <= 0.0 {
                    0.0
                } else {
                    power_cosine_pdf(e, n.dot(h)) / (4.0 * woh)
                }
            }
        };
        (self.diffuse * pd + self.glossy * pg) / self.total
    }
}

impl PathTracer<'_> {
    /// One sample of the radiance along `ray`.
    pub fn radiance(&self, ray: &Ray, rng: &mut Rng, counts: &mut RayCounts) -> Vec3 {
        sanitize(self.trace(*ray, rng, counts))
    }

    fn trace(&self, mut ray: Ray, rng: &mut Rng, counts: &mut RayCounts) -> Vec3 {
        let scene = self.scene;
        let env = scene.lights.ambient;
        let mut l = Vec3::ZERO;
        let mut beta = Vec3::ONE;
        let mut specular = true;
        let mut prev_pdf = 0.0f32;
        let mut prev_p = ray.o;
        for depth in 0..=self.settings.max_depth {
            let Some(hit) = scene.intersect(&ray) else {
                l += beta * env;
                break;
            };
            let it = scene.interaction(&ray, &hit);
            let inst = scene.instance(hit.instance);
            let m = &inst.material;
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
            let d = ray.d.normalize();
            let wo = -d;
            let (n_geo, n_sh) = facing(&it);
            let lobe = m.lobe;
            let lobes = Lobes::of(m);
            if lobes.total <= 0.0 {
                break;
            }

            // Next-event estimation: every delta light, and one emitter chosen by power.
            if lobes.diffuse + lobes.glossy > 0.0 {
                let sp = ShadingPoint {
                    p: it.p,
                    n_geo,
                    n_sh,
                    wo,
                };
                l += beta * direct_delta(scene, m, lobe, &sp, counts, true);
                if let Some(e) = scene.sample_emitter(rng.f32()) {
                    let em = &scene.emitters[e];
                    let (q, _) = triangle_point(&em.p, rng.f32(), rng.f32());
                    let to = q - it.p.p;
                    let d2 = to.length_squared();
                    let wi = to / d2.sqrt();
                    let cos_l = em.n.dot(-wi);
                    let cos_s = n_sh.dot(wi);
                    if cos_l > 0.0 && cos_s > 0.0 && n_geo.dot(wi) > 0.0 && d2 > 0.0 {
                        let f = brdf(m, lobe, n_sh, wi, wo) * cos_s;
                        if f.max_element() > 0.0 {
                            let light_pdf = scene.emitter_probability(e) * d2 / (cos_l * em.area);
                            counts.shadow += 1;
                            let target = ErrPoint {
                                p: q,
                                err: q.abs() * crate::ray::gamma(7),
                            };
                            let r = spawn_ray_between(&it.p, n_geo, &target, em.n);
                            if !scene.occluded(&r) {
                                let w =
                                    power_heuristic(light_pdf, lobes.pdf(m, lobe, n_sh, wo, wi));
                                l += beta * f * em.radiance * (w / light_pdf);
                            }
                        }
                    }
                }
            }

            // Sample the BRDF.
            let u = rng.f32() * lobes.total;
            let (wi, is_specular) = if u < lobes.diffuse + lobes.glossy {
                let wi = if u < lobes.diffuse {
                    cosine_hemisphere(n_sh, rng.f32(), rng.f32())
                } else {
                    let e = m.shininess.max(0.0);
                    match lobe {
                        Lobe::Phong => power_cosine(reflect(d, n_sh), e, rng.f32(), rng.f32()),
                        Lobe::BlinnPhong => {
                            let h = power_cosine(n_sh, e, rng.f32(), rng.f32());
                            reflect(d, h)
                        }
                    }
                };
                let pdf = lobes.pdf(m, lobe, n_sh, wo, wi);
                let cos = n_sh.dot(wi);
                if pdf <= 0.0 || cos <= 0.0 || n_geo.dot(wi) <= 0.0 {
                    break;
                }
                let f = brdf(m, lobe, n_sh, wi, wo);
                beta *= f * (cos / pdf);
                prev_pdf = pdf;
                (wi, false)
            } else if u < lobes.diffuse + lobes.glossy + lobes.mirror {
                let r = reflect(d, n_sh);
                let r = if r.dot(n_geo) > 0.0 {
                    r
                } else {
                    reflect(d, n_geo)
                };
                beta *= m.kr * (lobes.total / lobes.mirror);
                (r, true)
            } else {
                let eta_rel = if it.front { 1.0 / m.ior } else { m.ior };
                let cos_i = wo.dot(n_sh).clamp(0.0, 1.0);
                let f = fresnel_dielectric(cos_i, 1.0 / eta_rel);
                let t = refract(d, n_sh, eta_rel).filter(|t| t.dot(n_geo) < 0.0);
                let wi = match t {
                    Some(t) if rng.f32() >= f => t,
                    _ => reflect(d, n_sh),
                };
                beta *= m.kt * (lobes.total / lobes.glass);
                (wi, true)
            };
            specular = is_specular;
            if is_specular {
                prev_pdf = 0.0;
                if wi.dot(n_geo) < 0.0 {
                    counts.refraction += 1;
                } else {
                    counts.reflection += 1;
                }
            } else {
                counts.bounce += 1;
            }
            // Russian roulette once the path is long enough to matter little.
            if depth >= 3 {
                let q = (1.0 - beta.max_element()).max(0.05);
                if rng.f32() < q {
                    break;
                }
                beta /= 1.0 - q;
            }
            if !beta.is_finite() || beta.max_element() <= 0.0 {
                break;
            }
            prev_p = it.p.p;
            ray = spawn_ray(&it.p, n_geo, wi);
        }
        l
    }
}
