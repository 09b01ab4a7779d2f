//! Progressive refinement by shooting (Cohen, Chen, Wallace and Greenberg 1988), over patches
//! that shoot and elements that receive (Cohen, Greenberg, Immel and Brock 1986).
//!
//! Values are radiances: an element's `irradiance` is its incident irradiance divided by π
//! (the radiance a white Lambertian surface would reflect), its outgoing radiance is
//! `emission + ρ · irradiance`, and its `unshot` radiance is what it has received (or
//! emitted) and not yet passed on. Surfaces reflect on both sides, as in the tracers, so each
//! element keeps these per side ([`FRONT`], [`BACK`]); emission leaves the front only (the
//! side its winding faces, as the path tracer's emitters do). Each shot takes the patch side
//! with the most unshot power (summed channels × area), and every element side `i` in front
//! of it receives
//! `ΔHᵢ = F(dAᵢ → P) · Vᵢ · ΔL_P`: the exact point-to-polygon form factor
//! ([`point_to_triangle`]) times the fraction of visibility rays from the element's centre to
//! points on the patch that arrive. Storage is linear in the element count: no form factor is
//! kept.

use glam::Vec3;
use radiant_scene::LightSet;
use rayon::prelude::*;

use crate::environment::EnvironmentSource;
use crate::form_factor::point_to_triangle;

/// What lights the elements directly, before any reflection: the punctual and ambient
/// lights, and the environment image if there is one.
#[derive(Clone, Copy, Debug)]
pub struct DirectLight<'a> {
    /// The punctual lights and the ambient light.
    pub lights: &'a LightSet,
    /// The environment image, gathered with visibility.
    pub environment: Option<EnvironmentSource<'a>>,
}

impl<'a> DirectLight<'a> {
    /// The lights of `lights` alone, without an environment image.
    pub fn lights(lights: &'a LightSet) -> Self {
        Self {
            lights,
            environment: None,
        }
    }
}

/// Whether the segment between two points (already offset from their surfaces) is free.
pub trait Visibility: Sync {
    /// `true` if nothing blocks the segment from `from` to `to`.
    fn visible(&self, from: Vec3, to: Vec3) -> bool;
}

/// Nothing blocks anything: for closed convex scenes and tests.
pub struct Unoccluded;

impl Visibility for Unoccluded {
    fn visible(&self, _: Vec3, _: Vec3) -> bool {
        true
    }
}

/// A triangle that shoots: one patch of a surface, tiled by its elements.
#[derive(Clone, Debug)]
pub struct Patch {
    /// World corners.
    pub corners: [Vec3; 3],
    /// Unit normal of its front.
    pub normal: Vec3,
    /// World area.
    pub area: f32,
    /// It emits (shot with the most visibility rays).
    pub emits: bool,
    /// Its elements, indices into the solver's elements.
    pub elements: Vec<u32>,
    /// `Σ unshotₑ · Aₑ` over its elements, per side.
    unshot_power: [Vec3; 2],
}

/// The side a triangle's winding faces (its normal's).
pub const FRONT: usize = 0;
/// The other side.
pub const BACK: usize = 1;

/// A triangle that receives and reflects.
#[derive(Clone, Debug)]
pub struct Element {
    /// Its patch.
    pub patch: u32,
    /// World corners.
    pub corners: [Vec3; 3],
    /// World centre.
    pub centroid: Vec3,
    /// Unit normal of its front.
    pub normal: Vec3,
    /// World area.
    pub area: f32,
    /// Diffuse reflectance (both sides).
    pub reflectance: Vec3,
    /// Emitted radiance, from the front.
    pub emission: Vec3,
    /// It takes part in the solution (a radiosity surface); emitters of other passes only
    /// shoot.
    pub receives: bool,
    /// Incident irradiance / π so far, per side.
    pub irradiance: [Vec3; 2],
    /// The part of `irradiance` that came straight from the punctual and ambient lights.
    pub direct: [Vec3; 2],
    /// Radiance received or emitted and not shot yet, per side.
    pub unshot: [Vec3; 2],
}

impl Element {
    /// An element of `patch` with nothing received yet.
    pub fn new(
        patch: u32,
        corners: [Vec3; 3],
        normal: Vec3,
        reflectance: Vec3,
        emission: Vec3,
        receives: bool,
    ) -> Self {
        let [a, b, c] = corners;
        Self {
            patch,
            corners,
            centroid: (a + b + c) / 3.0,
            normal,
            area: (b - a).cross(c - a).length() * 0.5,
            reflectance,
            emission,
            receives,
            irradiance: [Vec3::ZERO; 2],
            direct: [Vec3::ZERO; 2],
            unshot: [Vec3::ZERO; 2],
        }
    }

    /// Outgoing radiance of `side`: emission (from the front) plus the reflected irradiance.
    pub fn radiance(&self, side: usize) -> Vec3 {
        let e = if side == FRONT {
            self.emission
        } else {
            Vec3::ZERO
        };
        e + self.reflectance * self.irradiance[side]
    }

    /// The unit normal of `side`.
    pub fn side_normal(&self, side: usize) -> Vec3 {
        if side == FRONT {
            self.normal
        } else {
            -self.normal
        }
    }
}

/// How far shooting goes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Convergence {
    /// Stop once the unshot power is below this fraction of all the power put in.
    pub tolerance: f32,
    /// Stop after this many shots whatever is left.
    pub max_shots: usize,
    /// Visibility rays per receiver for a patch that is not near (more than 2 patch sizes
    /// away); 4 nearer, and 16 from emitting patches (their shadows are the sharpest). 0
    /// casts none (every pair visible).
    pub far_rays: u32,
}

impl Default for Convergence {
    fn default() -> Self {
        Self {
            tolerance: 0.01,
            max_shots: 200_000,
            far_rays: 1,
        }
    }
}

/// What a run of shots did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ShotStats {
    /// Patches shot.
    pub shots: usize,
    /// Visibility rays cast.
    pub rays: u64,
    /// Unshot power left, as a fraction of all the power put in.
    pub unshot: f32,
}

/// The patches and elements of a scene, and their radiances so far.
#[derive(Clone, Debug, Default)]
pub struct Solver {
    /// The patches.
    pub patches: Vec<Patch>,
    /// The elements.
    pub elements: Vec<Element>,
    /// Power put in so far (emission, direct light, and the magnitudes of later changes):
    /// what the tolerance is a fraction of.
    injected: f32,
    /// How far off surfaces visibility rays start (a small fraction of the scene's size).
    pub epsilon: f32,
    /// Power shot so far by patches that do not emit (`[0]`), and the part of it that
    /// receiving elements caught (`[1]`): the share of reflected light that stays in the scene,
    /// which the ambient term assumes of what is unshot.
    reflected_capture: [f32; 2],
    /// The same over every shot, for an ambient term before any reflector has shot.
    capture: [f32; 2],
}

/// A colour's weight when choosing what to shoot: the sum of the channels' magnitudes, so
/// that negative power (a light turned down) is shot as surely as positive.
fn power(c: Vec3) -> f32 {
    c.abs().element_sum()
}

/// The 16 points a patch is sampled at: the centres of its triangles after two midpoint
/// subdivisions (the first 1 and 4 of them are the centre and the four quarter centres).
fn sample_points(corners: [Vec3; 3]) -> [Vec3; 16] {
    let quarters = |[a, b, c]: [Vec3; 3]| {
        let (ab, bc, ca) = ((a + b) * 0.5, (b + c) * 0.5, (c + a) * 0.5);
        [[ab, bc, ca], [a, ab, ca], [ab, b, bc], [ca, bc, c]]
    };
    let centre = |[a, b, c]: [Vec3; 3]| (a + b + c) / 3.0;
    let mut out = [Vec3::ZERO; 16];
    out[0] = centre(corners);
    let q = quarters(corners);
    for k in 1..4 {
        out[k] = centre(q[k]);
    }
    // The remaining 12: the three outer sub-quarters of each quarter.
    let mut i = 4;
    for quarter in q {
        for sub in &quarters(quarter)[1..] {
            out[i] = centre(*sub);
            i += 1;
        }
    }
    out
}

/// The order in which the 16 shares of a patch's unshot power are sampled: a prefix of 2^m
/// of them takes one from each of 2^m equal slices (the first the middle one), as the bit
/// reversal of the index, offset by a half, gives.
fn share(i: usize) -> f32 {
    let reversed = (i as u32).reverse_bits() >> 28;
    (((reversed + 8) % 16) as f32 + 0.5) / 16.0
}

/// The 16 points a shot's visibility rays aim at: sample `i` lies in the element holding the
/// `share(i)` quantile of the patch's unshot power on that side (its elements in order), at
/// that element's next [`sample_points`] position. Light leaves a patch where its power is:
/// the part of a floor's patch under a box, which received nothing, is not sampled, so that
/// the box's closed inside sees none of it. A patch of one element (or of even power) is
/// sampled at the points [`sample_points`] spreads over it.
fn power_samples(elements: &[Element], members: &[u32], side: usize) -> [Vec3; 16] {
    let weight = |e: &Element| power(e.unshot[side]) * e.area;
    let total: f32 = members.iter().map(|&i| weight(&elements[i as usize])).sum();
    let mut out = [Vec3::ZERO; 16];
    if total.is_nan() || total <= 0.0 || members.is_empty() {
        return out;
    }
    let mut taken = vec![0usize; members.len()];
    let mut points: Vec<Option<[Vec3; 16]>> = vec![None; members.len()];
    for (i, o) in out.iter_mut().enumerate() {
        let target = share(i) * total;
        let mut sum = 0.0;
        let mut k = members.len() - 1;
        for (j, &m) in members.iter().enumerate() {
            let w = weight(&elements[m as usize]);
            sum += w;
            if w > 0.0 && sum > target {
                k = j;
                break;
            }
        }
        // Rounding can leave the last element weightless: take the last one with weight.
        while weight(&elements[members[k] as usize]) <= 0.0 && k > 0 {
            k -= 1;
        }
        let e = &elements[members[k] as usize];
        let pts = points[k].get_or_insert_with(|| sample_points(e.corners));
        *o = pts[taken[k] % 16];
        taken[k] += 1;
    }
    out
}

impl Solver {
    /// An empty solver whose visibility rays start `epsilon` off their surfaces.
    pub fn new(epsilon: f32) -> Self {
        Self {
            epsilon,
            ..Self::default()
        }
    }

    /// Adds a patch and returns its index.
    pub fn add_patch(&mut self, corners: [Vec3; 3], normal: Vec3, emits: bool) -> u32 {
        let [a, b, c] = corners;
        self.patches.push(Patch {
            corners,
            normal,
            area: (b - a).cross(c - a).length() * 0.5,
            emits,
            elements: Vec::new(),
            unshot_power: [Vec3::ZERO; 2],
        });
        self.patches.len() as u32 - 1
    }

    /// Adds an element (of an existing patch) with its emission as unshot radiance.
    pub fn add_element(&mut self, mut e: Element) -> u32 {
        e.unshot = [e.emission, Vec3::ZERO];
        let i = self.elements.len() as u32;
        let p = &mut self.patches[e.patch as usize];
        p.elements.push(i);
        p.unshot_power[FRONT] += e.emission * e.area;
        self.injected += power(e.emission) * e.area;
        self.elements.push(e);
        i
    }

    /// Adds `delta` to every receiving element's incident irradiance / π, as direct light:
    /// its reflection becomes unshot.
    fn add_direct(&mut self, delta: &[[Vec3; 2]]) {
        for (e, d) in self.elements.iter_mut().zip(delta) {
            if !e.receives {
                continue;
            }
            for side in [FRONT, BACK] {
                let d = d[side];
                if d == Vec3::ZERO {
                    continue;
                }
                e.direct[side] += d;
                e.irradiance[side] += d;
                let u = e.reflectance * d;
                e.unshot[side] += u;
                self.patches[e.patch as usize].unshot_power[side] += u * e.area;
                self.injected += power(u) * e.area;
            }
        }
    }

    /// The direct irradiance / π at each element side's centre from `light`: the punctual
    /// lights (shadow rays for those that cast shadows), the ambient light (unoccluded,
    /// `La`) and the environment image (gathered with visibility, see
    /// [`environment`](crate::environment)); what [`shoot_direct`](Self::shoot_direct) adds.
    pub fn direct_from(
        &self,
        light: &DirectLight<'_>,
        vis: &impl Visibility,
        far: f32,
    ) -> (Vec<[Vec3; 2]>, u64) {
        let rays = std::sync::atomic::AtomicU64::new(0);
        let d = self
            .elements
            .par_iter()
            .enumerate()
            .map(|(i, e)| {
                if !e.receives {
                    return [Vec3::ZERO; 2];
                }
                [FRONT, BACK].map(|side| {
                    let n = e.side_normal(side);
                    let from = e.centroid + n * self.epsilon;
                    let mut h = self.punctual_at(e, n, light.lights, vis, far, &rays);
                    if let Some(source) = &light.environment {
                        let stream = (i * 2 + side) as u64;
                        let (sky, cast) = source.irradiance(from, n, stream, far, vis);
                        rays.fetch_add(cast, std::sync::atomic::Ordering::Relaxed);
                        h += sky;
                    }
                    h
                })
            })
            .collect();
        (d, rays.into_inner())
    }

    /// The irradiance / π of the punctual and ambient lights on the side of `e` facing `n`.
    fn punctual_at(
        &self,
        e: &Element,
        n: Vec3,
        lights: &LightSet,
        vis: &impl Visibility,
        far: f32,
        rays: &std::sync::atomic::AtomicU64,
    ) -> Vec3 {
        let mut h = lights.ambient;
        let from = e.centroid + n * self.epsilon;
        for (i, light) in lights.lights.iter().enumerate() {
            let Some(inc) = radiant_shading::incident(light, e.centroid) else {
                continue;
            };
            let cos = n.dot(inc.direction);
            if cos <= 0.0 {
                continue;
            }
            if lights.casts_shadows(i) {
                let to = light.position().unwrap_or(from + inc.direction * far);
                rays.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                if !vis.visible(from, to) {
                    continue;
                }
            }
            h += inc.irradiance * cos / std::f32::consts::PI;
        }
        h
    }

    /// Shoots the direct light of `light` (see [`direct_from`](Self::direct_from)).
    pub fn shoot_direct(
        &mut self,
        light: &DirectLight<'_>,
        vis: &impl Visibility,
        far: f32,
    ) -> u64 {
        let (d, rays) = self.direct_from(light, vis, far);
        self.add_direct(&d);
        rays
    }

    /// Replaces the direct light by that of `light`: the difference is added, and its
    /// reflection (negative where light went away) becomes unshot. What an edited light or
    /// environment re-shoots.
    pub fn relight(&mut self, light: &DirectLight<'_>, vis: &impl Visibility, far: f32) -> u64 {
        let (d, rays) = self.direct_from(light, vis, far);
        let delta: Vec<[Vec3; 2]> = d
            .iter()
            .zip(&self.elements)
            .map(|(n, e)| [n[FRONT] - e.direct[FRONT], n[BACK] - e.direct[BACK]])
            .collect();
        self.add_direct(&delta);
        rays
    }

    /// Changes element `i`'s emission: the difference becomes unshot.
    pub fn set_emission(&mut self, i: usize, emission: Vec3) {
        let e = &mut self.elements[i];
        let delta = emission - e.emission;
        if delta == Vec3::ZERO {
            return;
        }
        e.emission = emission;
        e.unshot[FRONT] += delta;
        self.patches[e.patch as usize].unshot_power[FRONT] += delta * e.area;
        self.injected += power(delta) * e.area;
    }

    /// The unshot power left, as a fraction of all that was put in.
    pub fn unshot_fraction(&self) -> f32 {
        if self.injected <= 0.0 {
            return 0.0;
        }
        let left: f32 = self
            .patches
            .iter()
            .map(|p| power(p.unshot_power[FRONT]) + power(p.unshot_power[BACK]))
            .sum();
        left / self.injected
    }

    /// Shoots patches until `convergence` is met. `progress` hears the unshot fraction after
    /// every few shots.
    pub fn converge(
        &mut self,
        convergence: &Convergence,
        vis: &impl Visibility,
        mut progress: impl FnMut(&ShotStats),
    ) -> ShotStats {
        let mut stats = ShotStats {
            unshot: self.unshot_fraction(),
            ..ShotStats::default()
        };
        let goal = convergence.tolerance.max(0.0) * self.injected;
        while stats.shots < convergence.max_shots {
            let Some((best, left)) = self.most_unshot() else {
                break;
            };
            if left <= goal || left <= 0.0 {
                break;
            }
            stats.rays += self.shoot(best.0, best.1, convergence.far_rays, vis);
            stats.shots += 1;
            if stats.shots.is_multiple_of(16) {
                stats.unshot = self.unshot_fraction();
                progress(&stats);
            }
        }
        stats.unshot = self.unshot_fraction();
        progress(&stats);
        stats
    }

    /// The patch side with the most unshot power, and the total unshot power.
    fn most_unshot(&self) -> Option<((usize, usize), f32)> {
        let mut best = None;
        let mut most = 0.0f32;
        let mut total = 0.0;
        for (i, p) in self.patches.iter().enumerate() {
            for side in [FRONT, BACK] {
                let w = power(p.unshot_power[side]);
                total += w;
                if w > most {
                    most = w;
                    best = Some((i, side));
                }
            }
        }
        best.map(|b| (b, total))
    }

    /// Shoots side `side` of patch `p`'s unshot radiance to every element side in front of
    /// it. Returns the rays cast.
    fn shoot(&mut self, p: usize, side: usize, far_rays: u32, vis: &impl Visibility) -> u64 {
        let patch = &self.patches[p];
        let radiance = patch.unshot_power[side] / patch.area;
        let shot = power(patch.unshot_power[side]);
        let normal = if side == FRONT {
            patch.normal
        } else {
            -patch.normal
        };
        let centre = patch.corners.iter().sum::<Vec3>() / 3.0;
        let size = patch.area.sqrt();
        let eps = self.epsilon;
        let to = power_samples(&self.elements, &patch.elements, side).map(|s| s + normal * eps);
        let (corners, emits) = (patch.corners, patch.emits);
        let received: Vec<([Vec3; 2], u32)> = self
            .elements
            .par_iter()
            .map(|e| {
                let mut got = ([Vec3::ZERO; 2], 0);
                // Only what lies in front of the shooting side receives, on the sides of it
                // that see the patch (the form factor clips the patch to each side's half).
                if !e.receives || e.patch as usize == p || normal.dot(e.centroid - centre) <= eps {
                    return got;
                }
                let d = e.centroid.distance(centre);
                let k = if far_rays == 0 {
                    0
                } else if emits {
                    16
                } else if d < 2.0 * size {
                    4
                } else {
                    far_rays.min(16) as usize
                };
                for r in [FRONT, BACK] {
                    let n = e.side_normal(r);
                    let f = point_to_triangle(e.centroid, n, &corners) as f32;
                    if f <= 0.0 {
                        continue;
                    }
                    let seen = if k == 0 {
                        1.0
                    } else {
                        // The form factor is of the part of the patch in front of this side:
                        // visibility is the fraction of the sample points there that are
                        // seen (a patch cut by the receiver's plane is not dimmed twice).
                        let from = e.centroid + n * eps;
                        let samples = &to[..k];
                        let in_front = |t: &&Vec3| n.dot(**t - e.centroid) > 0.0;
                        let front = samples.iter().filter(in_front).count();
                        let seen = |t: &&Vec3| vis.visible(from, **t);
                        let (count, visible) = if front > 0 {
                            let v = samples.iter().filter(in_front).filter(seen).count();
                            (front, v)
                        } else {
                            (k, samples.iter().filter(seen).count())
                        };
                        got.1 += count as u32;
                        visible as f32 / count as f32
                    };
                    got.0[r] = radiance * (f * seen);
                }
                got
            })
            .collect();
        let shooter = std::mem::take(&mut self.patches[p].elements);
        for &i in &shooter {
            self.elements[i as usize].unshot[side] = Vec3::ZERO;
        }
        self.patches[p].elements = shooter;
        self.patches[p].unshot_power[side] = Vec3::ZERO;
        let mut rays = 0;
        let mut caught = 0.0;
        for (e, (dh, r)) in self.elements.iter_mut().zip(received) {
            rays += r as u64;
            for s in [FRONT, BACK] {
                if dh[s] == Vec3::ZERO {
                    continue;
                }
                caught += power(dh[s]) * e.area;
                e.irradiance[s] += dh[s];
                let u = e.reflectance * dh[s];
                e.unshot[s] += u;
                self.patches[e.patch as usize].unshot_power[s] += u * e.area;
            }
        }
        self.capture[0] += shot;
        self.capture[1] += caught;
        if !emits {
            self.reflected_capture[0] += shot;
            self.reflected_capture[1] += caught;
        }
        rays
    }

    /// The share of shot power that receiving elements caught: over the reflectors' shots
    /// where any has shot, else over every shot, else 1 (a closed room's); at most 1. Light
    /// that leaves an open scene (a floor under a lamp) is not caught.
    pub fn capture_ratio(&self) -> f32 {
        let ratio = |[shot, caught]: [f32; 2]| (shot > 0.0).then(|| caught / shot);
        ratio(self.reflected_capture)
            .or(ratio(self.capture))
            .unwrap_or(1.0)
            .clamp(0.0, 1.0)
    }

    /// Cohen et al.'s ambient term, for a scene that keeps only the share `c` of the light
    /// it reflects ([`capture_ratio`](Self::capture_ratio)): the irradiance / π that the
    /// unshot power would add once reflected to convergence, spread evenly,
    /// `Σ unshot·A / ΣA · c / (1 − ρ̄ c)`. Added to the displayed irradiance, it makes an
    /// unconverged solution's mean right. Cohen's own term is `c = 1`, a closed room's: on a
    /// floor under a lamp, which catches none of its own reflection, it made the floor 42 %
    /// too bright at albedo 0.875 (the unshot 5 % times 1 / (1 − 0.875)).
    pub fn ambient(&self) -> Vec3 {
        let (mut area, mut rho, mut unshot) = (0.0, Vec3::ZERO, Vec3::ZERO);
        for e in self.elements.iter().filter(|e| e.receives) {
            area += e.area;
            rho += e.reflectance * e.area;
        }
        for p in &self.patches {
            unshot += p.unshot_power[FRONT] + p.unshot_power[BACK];
        }
        if area <= 0.0 {
            return Vec3::ZERO;
        }
        let rho = (rho / area).min(Vec3::splat(0.999));
        let c = self.capture_ratio();
        unshot / area * c / (Vec3::ONE - rho * c)
    }

    /// Bytes the solver holds: what grows with the element count.
    pub fn memory_bytes(&self) -> usize {
        self.elements.len() * std::mem::size_of::<Element>()
            + self.patches.len() * std::mem::size_of::<Patch>()
            + self.elements.len() * 4
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use radiant_scene::WorldLight;

    /// The inside of an axis-aligned box of size `s`, each face split in `n × n` patches of one
    /// element pair, every element emitting `e` and reflecting `rho`.
    fn furnace(s: Vec3, n: usize, e: Vec3, rho: Vec3) -> Solver {
        let mut solver = Solver::new(1e-5);
        // (origin, u, v) with u × v pointing inside.
        let faces = [
            (Vec3::ZERO, Vec3::Z * s.z, Vec3::X * s.x),
            (Vec3::Y * s.y, Vec3::X * s.x, Vec3::Z * s.z),
            (Vec3::ZERO, Vec3::Y * s.y, Vec3::Z * s.z),
            (Vec3::X * s.x, Vec3::Z * s.z, Vec3::Y * s.y),
            (Vec3::ZERO, Vec3::X * s.x, Vec3::Y * s.y),
            (Vec3::Z * s.z, Vec3::Y * s.y, Vec3::X * s.x),
        ];
        for (o, u, v) in faces {
            grid(&mut solver, (o, u, v), n, (rho, e, true));
        }
        solver
    }

    /// Adds the parallelogram at `o` spanned by `u` and `v` (facing `u × v`) as `n × n`
    /// squares of two triangles, each a patch of one element reflecting `rho` and emitting
    /// `e` (its patch flagged emitting where `emits`).
    fn grid(
        solver: &mut Solver,
        (o, u, v): (Vec3, Vec3, Vec3),
        n: usize,
        (rho, e, emits): (Vec3, Vec3, bool),
    ) {
        let normal = u.cross(v).normalize();
        for i in 0..n {
            for j in 0..n {
                let p =
                    |a: usize, b: usize| o + u * (a as f32 / n as f32) + v * (b as f32 / n as f32);
                for tri in [
                    [p(i, j), p(i + 1, j), p(i + 1, j + 1)],
                    [p(i, j), p(i + 1, j + 1), p(i, j + 1)],
                ] {
                    let patch = solver.add_patch(tri, normal, emits);
                    solver.add_element(Element::new(patch, tri, normal, rho, e, true));
                }
            }
        }
    }

    #[test]
    fn a_closed_emitting_box_converges_to_e_over_one_minus_rho() {
        let (e, rho) = (Vec3::new(1.0, 0.5, 2.0), Vec3::new(0.5, 0.8, 0.3));
        let mut s = furnace(Vec3::new(1.0, 0.7, 1.4), 4, e, rho);
        let c = Convergence {
            tolerance: 1e-4,
            far_rays: 0,
            ..Convergence::default()
        };
        let stats = s.converge(&c, &Unoccluded, |_| {});
        assert!(stats.unshot <= 1e-4);
        let exact = e / (Vec3::ONE - rho);
        for el in &s.elements {
            let l = el.radiance(FRONT);
            let err = ((l - exact) / exact).abs().max_element();
            // Point-to-patch factors at element centres: the rows sum to 1 only on average.
            assert!(err < 0.01, "radiance {l} against {exact}");
        }
        let mean: Vec3 = s
            .elements
            .iter()
            .map(|e| e.radiance(FRONT) * e.area)
            .sum::<Vec3>()
            / s.elements.iter().map(|e| e.area).sum::<f32>();
        assert!(
            ((mean - exact) / exact).abs().max_element() < 0.005,
            "mean {mean}"
        );
    }

    #[test]
    fn the_ambient_term_fills_in_what_is_unshot() {
        let (e, rho) = (Vec3::ONE, Vec3::splat(0.7));
        let mut s = furnace(Vec3::ONE, 3, e, rho);
        let c = Convergence {
            tolerance: 0.2,
            far_rays: 0,
            ..Convergence::default()
        };
        s.converge(&c, &Unoccluded, |_| {});
        let exact = 1.0 / 0.3;
        let amb = s.ambient();
        let mean = |extra: Vec3| {
            s.elements
                .iter()
                .map(|el| {
                    (el.emission + el.reflectance * (el.irradiance[FRONT] + extra)).x * el.area
                })
                .sum::<f32>()
                / s.elements.iter().map(|e| e.area).sum::<f32>()
        };
        let (without, with) = (mean(Vec3::ZERO), mean(amb));
        assert!(
            (with - exact).abs() < (without - exact).abs() * 0.25,
            "{without} → {with}, exact {exact}"
        );
        assert!(
            (with - exact).abs() / exact < 0.03,
            "{with} against {exact}"
        );
    }

    /// A floor under a lamp, open to the sky: the floor catches none of its own reflection, so
    /// what it has not shot adds nothing, and the ambient term must add little. Cohen's
    /// closed-room term added the unshot power / (1 − ρ̄): 42 % too bright at ρ = 0.875 in
    /// the differential test's seed 56, and 19 times the direct light in the third case here.
    /// Where the floor is never shot (the lamp high above it, so that what it holds is under
    /// the tolerance), the share comes from the lamp's shot, the floor's 3 % of its light.
    #[test]
    fn the_ambient_term_adds_nothing_that_leaves_an_open_scene() {
        for (rho, lamp_height, n) in [(0.875, 1.0, 6), (0.3, 0.4, 4), (0.95, 3.0, 8)] {
            let mut s = Solver::new(1e-5);
            // The floor faces up (z × x = +y); the lamp, a fifth of its width, faces down.
            let floor = Vec3::splat(rho);
            grid(
                &mut s,
                (Vec3::ZERO, Vec3::Z, Vec3::X),
                n,
                (floor, Vec3::ZERO, false),
            );
            let lamp_at = Vec3::new(0.4, lamp_height, 0.4);
            let lamp = (lamp_at, Vec3::X * 0.2, Vec3::Z * 0.2);
            grid(&mut s, lamp, 1, (Vec3::ZERO, Vec3::ONE, true));
            let c = Convergence {
                tolerance: 0.05,
                far_rays: 0,
                ..Convergence::default()
            };
            s.converge(&c, &Unoccluded, |_| {});
            // What the floor received is the lamp's direct light alone: its mean.
            let floor_elements = || s.elements.iter().filter(|e| e.emission == Vec3::ZERO);
            let area: f32 = floor_elements().map(|e| e.area).sum();
            let direct = floor_elements()
                .map(|e| e.irradiance[FRONT].x * e.area)
                .sum::<f32>()
                / area;
            let ambient = s.ambient().x;
            assert!(
                s.capture_ratio() < 0.05,
                "ρ {rho}: capture {}",
                s.capture_ratio()
            );
            assert!(
                ambient < 0.05 * direct,
                "ρ {rho}, lamp at {lamp_height}: ambient {ambient} against the direct {direct}"
            );
        }
    }

    #[test]
    fn relighting_shoots_only_the_difference() {
        // A floor under a point light, then the light made twice as bright: the result
        // equals a solve from scratch with the bright light.
        let light = |i: f32| LightSet {
            lights: vec![WorldLight::Point {
                position: Vec3::new(0.5, 1.0, 0.5),
                light: radiant_scene::PointLight::new(i),
            }],
            shadows: vec![false],
            ..LightSet::default()
        };
        let c = Convergence {
            tolerance: 1e-5,
            far_rays: 0,
            ..Convergence::default()
        };
        let mut a = furnace(Vec3::ONE, 3, Vec3::ZERO, Vec3::splat(0.5));
        a.shoot_direct(&DirectLight::lights(&light(1.0)), &Unoccluded, 10.0);
        a.converge(&c, &Unoccluded, |_| {});
        a.relight(&DirectLight::lights(&light(2.0)), &Unoccluded, 10.0);
        let again = a.converge(&c, &Unoccluded, |_| {});
        assert!(again.shots > 0);
        let mut b = furnace(Vec3::ONE, 3, Vec3::ZERO, Vec3::splat(0.5));
        b.shoot_direct(&DirectLight::lights(&light(2.0)), &Unoccluded, 10.0);
        b.converge(&c, &Unoccluded, |_| {});
        for (x, y) in a.elements.iter().zip(&b.elements) {
            let (x, y) = (x.radiance(FRONT), y.radiance(FRONT));
            assert!(
                (x - y).abs().max_element() <= 1e-3 * y.max_element().max(1e-3),
                "{x} against {y}"
            );
        }
    }

    #[test]
    fn sample_points_lie_inside_and_average_to_the_centre() {
        let tri = [Vec3::ZERO, Vec3::X * 2.0, Vec3::Z * 3.0];
        let pts = sample_points(tri);
        let mean = pts.iter().sum::<Vec3>() / 16.0;
        assert!(mean.distance(tri.iter().sum::<Vec3>() / 3.0) < 1e-5);
        let first4 = pts[..4].iter().sum::<Vec3>() / 4.0;
        assert!(first4.distance(mean) < 1e-5);
        for p in pts {
            assert!(p.x >= 0.0 && p.z >= 0.0 && p.x / 2.0 + p.z / 3.0 <= 1.0);
        }
    }
}
