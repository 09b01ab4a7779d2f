//! Measured BRDFs: evaluating a [`MeasuredBrdf`] table, its directional albedo, and
//! tabulating any isotropic BRDF into one.
//!
//! A pair of directions maps to Rusinkiewicz's half-difference angles ([`half_diff`]): with
//! `h` the half vector, `θh = ∠(n, h)`, `θd = ∠(l, h)`, and `φd` the azimuth of `l` about `h`
//! measured from the plane of `n` and `h`, folded into `[0, π)`. The frame about `h` is
//! `e_y = n × h / |n × h|`, `e_x = e_y × h`, which is exactly MERL's two rotations (by `−φh`
//! about the normal, then by `−θh` about the bitangent) and needs no tangent: an isotropic
//! BRDF depends on none. Where `h` is the normal itself the plane is the shading frame's
//! (`n` and [`basis`]'s bitangent).
//!
//! Between samples the table is read by trilinear interpolation in its own coordinates
//! (`√(θh/(π/2))`, `θd/(π/2)` and `φd/π`, each times the grid's size), clamped at the
//! ends of `θh` and `θd` and periodic in `φd`. At a sample it gives the sample exactly, so a
//! MERL file's nearest-sample reader and this agree there.
//!
//! The measured material's response to the ambient environment is its directional albedo,
//! integrated once per table ([`derived`], 32 values of `cos θo`, kept with the table)
//! over the half vector with the table's own `√θh` spacing, so the specular peak is
//! resolved. The path tracer samples a table half by the cosine and half by GGX's visible
//! normals of an `α` fitted to the table's peak ([`sampling_alpha`]), weighing both by
//! their mixture's density.
//!
//! The family's part of every shading function is here: [`f`], the light loop's
//! [`reflected_split`], [`pdf`] and [`sample`], the parts' [`weights`] and the
//! [`ambient_split`]. The WGSL twin is `measured.wgsl` beside this file (`rd_half_diff`,
//! `rd_measured_value`, `rd_measured_albedo`, `rd_measured_split`), reading [`gpu_words`]
//! from the shading tables buffer.
//!
//! ```
//! use glam::Vec3;
//! use radiant_scene::MeasuredBrdf;
//! use radiant_shading::measured;
//!
//! // A Lambertian table of albedo 0.6: f = 0.6/π everywhere, albedo 0.6 from every side.
//! let table = MeasuredBrdf::from_fn([8, 8, 8], |_, _, _| [0.6 / std::f32::consts::PI; 3]).unwrap();
//! let (wi, wo) = (Vec3::new(0.6, 0.0, 0.8), Vec3::new(0.0, 0.28, 0.96));
//! assert!((measured::evaluate(&table, Vec3::Z, wi, wo).x - 0.6 / std::f32::consts::PI).abs() < 1e-6);
//! assert!((measured::albedo(&table, 0.5).x - 0.6).abs() < 5e-3);
//! ```

use std::f32::consts::{FRAC_PI_2, PI, TAU};

use glam::Vec3;
use radiant_scene::{Brdf, Material, MeasuredBrdf, MeasuredError};

use crate::bsdf::ShadingFrame;
use crate::color::weight;
use crate::environment::EnvironmentWeights;
use crate::metallic_roughness::{BaseSplit, sample_visible_normal, visible_normal_pdf};
use crate::optics::reflect;
use crate::sampling::{basis, cosine_hemisphere};

/// Values of `cos θo` the albedo curve holds, from 0 to 1.
pub const ALBEDO_SIZE: usize = 32;

/// Words before a table's values in [`gpu_words`]: its three sizes and a pad, the albedo
/// curve, RGB per point, then its fitted GGX `α`, its diffuse share and two pads.
pub const GPU_HEADER_WORDS: usize = 8 + 3 * ALBEDO_SIZE;

/// Half-vector samples per axis of the albedo integral (√θh and φh).
const ALBEDO_SAMPLES: usize = 96;

/// A material with the measured table its BRDF names, when it names one: what the shading
/// functions and [`Bsdf`](crate::Bsdf) evaluate. A `&Material` converts into one with no
/// table, which is all an empirical or metallic-roughness material needs; a
/// [`Brdf::Measured`] material without its table reflects nothing (only its emission, mirror
/// and glass parts remain).
#[derive(Clone, Copy, Debug)]
pub struct ResolvedMaterial<'a> {
    /// The material.
    pub material: &'a Material,
    /// The table of a [`Brdf::Measured`] material (ignored for the other families).
    pub measured: Option<&'a MeasuredBrdf>,
}

impl<'a> ResolvedMaterial<'a> {
    /// `material` with `measured`, the table its handle names (if it has been found).
    pub fn new(material: &'a Material, measured: Option<&'a MeasuredBrdf>) -> Self {
        Self { material, measured }
    }

    /// The table to evaluate, for a measured material that has it.
    pub fn table(&self) -> Option<&'a MeasuredBrdf> {
        match self.material.brdf {
            Brdf::Measured(_) => self.measured,
            _ => None,
        }
    }

    /// Whether the material's BRDF is measured (with or without its table).
    pub fn is_measured(&self) -> bool {
        matches!(self.material.brdf, Brdf::Measured(_))
    }
}

impl<'a> From<&'a Material> for ResolvedMaterial<'a> {
    fn from(material: &'a Material) -> Self {
        Self::new(material, None)
    }
}

/// The half-difference angles `[θh, θd, φd]` of incident `wi` and outgoing `wo` (unit, away
/// from the surface) about unit normal `n`; see the [module docs](self).
pub fn half_diff(n: Vec3, wi: Vec3, wo: Vec3) -> [f32; 3] {
    let h = (wi + wo).normalize_or_zero();
    if h == Vec3::ZERO {
        return [FRAC_PI_2, FRAC_PI_2, 0.0];
    }
    let theta_h = n.dot(h).clamp(-1.0, 1.0).acos();
    let theta_d = wi.dot(h).clamp(-1.0, 1.0).acos();
    let mut ey = n.cross(h);
    if ey.length_squared() < 1e-12 {
        ey = basis(n).1;
    }
    let ey = ey.normalize();
    let ex = ey.cross(h);
    let mut phi_d = wi.dot(ey).atan2(wi.dot(ex));
    if phi_d < 0.0 {
        phi_d += PI;
    }
    [theta_h, theta_d, phi_d]
}

/// Where a coordinate falls on a clamped axis of `n` samples: the lower index and the weight
/// of the next.
fn clamped(x: f32, n: u32) -> (u32, u32, f32) {
    let last = (n - 1) as f32;
    let t = if x.is_finite() {
        x.clamp(0.0, last)
    } else {
        0.0
    };
    let i0 = (t.floor() as u32).min(n - 2);
    (i0, i0 + 1, t - i0 as f32)
}

/// The same on a periodic axis.
fn periodic(x: f32, n: u32) -> (u32, u32, f32) {
    let t = if x.is_finite() {
        x.rem_euclid(n as f32)
    } else {
        0.0
    };
    let i0 = (t.floor() as u32).min(n - 1);
    (i0, (i0 + 1) % n, (t - i0 as f32).clamp(0.0, 1.0))
}

/// The table's `f` at half-difference angles `[θh, θd, φd]`, interpolated trilinearly.
pub fn lookup(table: &MeasuredBrdf, [theta_h, theta_d, phi_d]: [f32; 3]) -> Vec3 {
    let [nh, nd, np] = table.dims();
    let (h0, h1, th) = clamped((theta_h.max(0.0) / FRAC_PI_2).sqrt() * nh as f32, nh);
    let (d0, d1, td) = clamped(theta_d / FRAC_PI_2 * nd as f32, nd);
    let (p0, p1, tp) = periodic(phi_d / PI * np as f32, np);
    let at = |h, d, p| Vec3::from(table.value(h, d, p));
    let along_p = |h, d| at(h, d, p0).lerp(at(h, d, p1), tp);
    let along_d = |h| along_p(h, d0).lerp(along_p(h, d1), td);
    along_d(h0).lerp(along_d(h1), th)
}

/// The table's BRDF for `wi` and `wo` about `n`, 1/sr; zero when either is below the surface.
pub fn evaluate(table: &MeasuredBrdf, n: Vec3, wi: Vec3, wo: Vec3) -> Vec3 {
    if n.dot(wi) <= 0.0 || n.dot(wo) <= 0.0 {
        return Vec3::ZERO;
    }
    lookup(table, half_diff(n, wi, wo))
}

/// What is derived from a table once and kept with it: the directional albedo
/// `∫ f cos θi dωi` at [`ALBEDO_SIZE`] values of `cos θo` from 0 to 1, by midpoint quadrature
/// over the half vector (`√θh` and `φh` in even steps), then the [`sampling_alpha`] (in x).
pub fn derived(table: &MeasuredBrdf) -> Vec<Vec3> {
    let mut out = albedo_curve(table);
    let diffuse = diffuse_fraction(table, out[ALBEDO_SIZE - 1]);
    out.push(Vec3::new(fit_alpha(table), diffuse, 0.0));
    out
}

/// The share of the table's albedo at normal view that its diffuse floor carries: π times
/// the least value of its retro-reflection profile (`θd = 0`, as [`sampling_alpha`] reads
/// it), over the albedo, in luminance; in `[0, 1]`.
fn diffuse_fraction(table: &MeasuredBrdf, albedo: Vec3) -> f32 {
    let [nh, _, _] = table.dims();
    let floor = (0..nh)
        .map(|i| crate::luminance(Vec3::from(table.value(i, 0, 0))))
        .fold(f32::INFINITY, f32::min);
    let a = crate::luminance(albedo);
    if a > 0.0 && floor.is_finite() {
        (PI * floor / a).clamp(0.0, 1.0)
    } else {
        0.0
    }
}

/// The share of the albedo that [`environment_weights`] puts on the irradiance (see
/// `diffuse_fraction`).
pub fn diffuse_share(table: &MeasuredBrdf) -> f32 {
    table.albedo_or_init(derived)[ALBEDO_SIZE].y
}

/// The GGX `α` whose distribution of normals has the table's width: from the table's
/// retro-reflection profile (`θd = 0`), less its floor (a diffuse part), the `θh` where it
/// falls to half its peak, and the `α` for which GGX's `D(θh)/D(0)` is ½ there. The path
/// tracer samples the table by GGX's visible normals of this `α`, mixed with the cosine:
/// any `α` gives the right answer, a close one less noise. 1 for a table with no peak.
pub fn sampling_alpha(table: &MeasuredBrdf) -> f32 {
    table.albedo_or_init(derived)[ALBEDO_SIZE].x
}

fn fit_alpha(table: &MeasuredBrdf) -> f32 {
    let [nh, _, _] = table.dims();
    let g: Vec<f32> = (0..nh)
        .map(|i| {
            let v = table.value(i, 0, 0);
            crate::luminance(glam::Vec3::from(v))
        })
        .collect();
    let floor = g.iter().copied().fold(f32::INFINITY, f32::min);
    let peak = g[0] - floor;
    if peak.is_nan() || peak <= 0.0 {
        return 1.0;
    }
    let Some(i) = (1..g.len()).find(|&i| g[i] - floor <= 0.5 * peak) else {
        return 1.0;
    };
    // Between samples i − 1 and i, in θh.
    let (a, b) = (g[i - 1] - floor, g[i] - floor);
    let t = if a > b {
        (a - 0.5 * peak) / (a - b)
    } else {
        0.0
    };
    let angle = |k: f32| (k / nh as f32).powi(2) * FRAC_PI_2;
    let theta = angle(i as f32 - 1.0 + t.clamp(0.0, 1.0));
    // D(θ)/D(0) = α⁴ / (cos⁴θ (α² + tan²θ)²) = ½  ⇔  α² = s·tan²θ / (1 − s), s = cos²θ/√2.
    let (c2, t2) = (theta.cos().powi(2), theta.tan().powi(2));
    let s = c2 / std::f32::consts::SQRT_2;
    let alpha2 = s * t2 / (1.0 - s);
    alpha2.sqrt().clamp(0.02, 1.0)
}

/// The directional albedo curve alone (see [`derived`]).
fn albedo_curve(table: &MeasuredBrdf) -> Vec<Vec3> {
    let k = ALBEDO_SAMPLES;
    (0..ALBEDO_SIZE)
        .map(|j| {
            let mu = (j as f32 / (ALBEDO_SIZE - 1) as f32).max(1e-3);
            let wo = Vec3::new((1.0 - mu * mu).max(0.0).sqrt(), 0.0, mu);
            let mut sum = Vec3::ZERO;
            for a in 0..k {
                let u = (a as f32 + 0.5) / k as f32;
                let theta_h = u * u * FRAC_PI_2;
                let (sin_h, cos_h) = theta_h.sin_cos();
                // dωi = 4 (wo·h) dωh, dωh = sin θh dθh dφh, dθh = π u du.
                let jacobian = 4.0 * sin_h * PI * u;
                for b in 0..k {
                    let phi = (b as f32 + 0.5) / k as f32 * TAU;
                    let h = Vec3::new(sin_h * phi.cos(), sin_h * phi.sin(), cos_h);
                    let oh = wo.dot(h);
                    if oh <= 0.0 {
                        continue;
                    }
                    let wi = reflect(-wo, h);
                    if wi.z <= 0.0 {
                        continue;
                    }
                    sum += evaluate(table, Vec3::Z, wi, wo) * (wi.z * jacobian * oh);
                }
            }
            sum * (TAU / (k * k) as f32)
        })
        .collect()
}

/// The table's directional albedo at `cos θo = mu`, interpolated from its curve (integrated
/// on first use and kept with the table).
pub fn albedo(table: &MeasuredBrdf, mu: f32) -> Vec3 {
    let curve = &table.albedo_or_init(derived)[..ALBEDO_SIZE];
    let (i0, i1, t) = clamped(mu * (ALBEDO_SIZE - 1) as f32, ALBEDO_SIZE as u32);
    curve[i0 as usize].lerp(curve[i1 as usize], t)
}

/// The mean of the albedo curve: how much a measured part reflects, for choosing among a
/// BSDF's parts.
pub fn mean_albedo(table: &MeasuredBrdf) -> Vec3 {
    let curve = &table.albedo_or_init(derived)[..ALBEDO_SIZE];
    curve.iter().copied().sum::<Vec3>() / curve.len() as f32
}

/// The family's `f` for `l` and `v` above the surface (the caller checks): `kd` times the
/// table; zero without the table.
pub fn f(table: Option<&MeasuredBrdf>, kd: Vec3, n: Vec3, l: Vec3, v: Vec3) -> Vec3 {
    table.map_or(Vec3::ZERO, |t| kd * evaluate(t, n, l, v))
}

/// One light's reflected radiance as an affine function of the tint `kd` (all of it scales
/// `kd`), zero for `n·l ≤ 0`. The table's `n·v` is clamped at 0, as the metallic-roughness
/// BRDF's is: a vertex facing away from the eye reads the table at grazing view.
pub fn reflected_split(
    table: Option<&MeasuredBrdf>,
    n: Vec3,
    l: Vec3,
    v: Vec3,
    e_light: Vec3,
) -> BaseSplit {
    let cos_l = n.dot(l);
    if cos_l <= 0.0 {
        return BaseSplit::ZERO;
    }
    let v = v - n * n.dot(v).min(0.0);
    let f = match table {
        Some(t) if v.length_squared() > 0.0 => lookup(t, half_diff(n, l, v.normalize())),
        _ => Vec3::ZERO,
    };
    BaseSplit {
        scale: f * e_light * cos_l,
        offset: Vec3::ZERO,
    }
}

/// The weights with which a BSDF chooses between a diffuse part and the lobe: the measured
/// part is one glossy lobe, weighed by the luminance of `kd` times the table's
/// [mean albedo](mean_albedo); nothing without the table.
pub fn weights(table: Option<&MeasuredBrdf>, kd: Vec3) -> (f32, f32) {
    (0.0, table.map_or(0.0, |t| weight(kd * mean_albedo(t))))
}

/// The density with which [`sample`] picks `wi` (above the frame's normal) for `wo`: half
/// the cosine's, half that of GGX's visible normals of the table's
/// [fitted width](sampling_alpha).
pub fn pdf(table: &MeasuredBrdf, frame: &ShadingFrame, wo: Vec3, wi: Vec3) -> f32 {
    let pd = frame.n.dot(wi) / PI;
    let alpha = sampling_alpha(table);
    let pv = visible_normal_pdf(frame.to_local(wo), frame.to_local(wi), alpha);
    0.5 * (pd + pv)
}

/// A direction for `wo`: half the samples by the cosine, half by GGX's visible normals of the
/// table's fitted width (`u[0]` chooses, then is stretched back over `[0, 1)`).
pub fn sample(table: &MeasuredBrdf, frame: &ShadingFrame, wo: Vec3, u: [f32; 2]) -> Vec3 {
    let n = frame.n;
    if u[0] < 0.5 {
        return cosine_hemisphere(n, 2.0 * u[0], u[1]);
    }
    let wo_local = frame.to_local(wo);
    if wo_local.z <= 0.0 {
        return -n;
    }
    let alpha = sampling_alpha(table);
    let u = [(2.0 * u[0] - 1.0).min(1.0 - f32::EPSILON), u[1]];
    let h = frame.to_world(sample_visible_normal(wo_local, alpha, u));
    reflect(-wo, h)
}

/// The ambient response as an affine function of the tint `kd`: the table's directional
/// [albedo] at `μ = n·v`; nothing without the table.
pub fn ambient_split(table: Option<&MeasuredBrdf>, n: Vec3, v: Vec3) -> BaseSplit {
    BaseSplit {
        scale: table.map_or(Vec3::ZERO, |t| albedo(t, n.dot(v).clamp(0.0, 1.0))),
        offset: Vec3::ZERO,
    }
}

/// The weights on an environment image (see [`environment`](crate::environment)), of the
/// tint `kd`: the table's [albedo] at `μ = n·v`, its [diffuse share](diffuse_share) on the
/// irradiance and the rest on the map prefiltered at its [fitted GGX width](sampling_alpha).
/// Nothing without the table.
pub fn environment_weights(table: Option<&MeasuredBrdf>, n: Vec3, v: Vec3) -> EnvironmentWeights {
    let Some(t) = table else {
        return EnvironmentWeights::ZERO;
    };
    let a = albedo(t, n.dot(v).clamp(0.0, 1.0));
    let d = diffuse_share(t);
    EnvironmentWeights {
        diffuse: BaseSplit {
            scale: a * d,
            offset: Vec3::ZERO,
        },
        specular: BaseSplit {
            scale: a * (1.0 - d),
            offset: Vec3::ZERO,
        },
        roughness: sampling_alpha(t).sqrt(),
    }
}

/// Tabulates an isotropic BRDF `f(n, wi, wo)` (1/sr) on a grid of `dims` (θh, θd, φd): the
/// table the shipped measured assets are made with. Each sample's directions are rebuilt from
/// its angles with `φh = 0`; where one falls below the surface, `f` is evaluated with it
/// lowered to just above the horizon, so the table continues smoothly to the horizon (with
/// zeros there, interpolation near grazing angles mixes in black: on a 32 × 32 × 16 grid of
/// gold of roughness 0.5 that doubled the mean error).
pub fn tabulate(
    dims: [u32; 3],
    f: impl Fn(Vec3, Vec3, Vec3) -> Vec3,
) -> Result<MeasuredBrdf, MeasuredError> {
    MeasuredBrdf::from_fn(dims, |theta_h, theta_d, phi_d| {
        let (wi, wo) = directions(theta_h, theta_d, phi_d);
        f(Vec3::Z, above_horizon(wi), above_horizon(wo)).to_array()
    })
}

/// `w` if it is above the surface; otherwise `w` lowered onto it, just above the horizon, so
/// that a tabulated BRDF continues past the horizon and interpolation there does not mix in
/// black.
fn above_horizon(w: Vec3) -> Vec3 {
    const HORIZON: f32 = 1e-3;
    if w.z >= HORIZON {
        return w;
    }
    let flat = Vec3::new(w.x, w.y, 0.0).normalize_or(Vec3::X);
    (flat * (1.0 - HORIZON * HORIZON).sqrt() + Vec3::Z * HORIZON).normalize()
}

/// The incident and outgoing directions (about `+z`) of half-difference angles, `φh = 0`:
/// the inverse of [`half_diff`].
pub fn directions(theta_h: f32, theta_d: f32, phi_d: f32) -> (Vec3, Vec3) {
    let (sh, ch) = theta_h.sin_cos();
    let (sd, cd) = theta_d.sin_cos();
    let h = Vec3::new(sh, 0.0, ch);
    let ex = Vec3::new(ch, 0.0, -sh);
    let wi = ex * (sd * phi_d.cos()) + Vec3::Y * (sd * phi_d.sin()) + h * cd;
    (wi, reflect(-wi, h))
}

/// The table as the WGSL reads it: its three sizes (as `u32` bits) and a pad, the albedo
/// curve (RGB per point), its [fitted `α`](sampling_alpha), [diffuse share](diffuse_share)
/// and two pads, then every cell's RGB, `φd` fastest.
pub fn gpu_words(table: &MeasuredBrdf) -> Vec<f32> {
    let [nh, nd, np] = table.dims();
    let mut w = Vec::with_capacity(GPU_HEADER_WORDS + 3 * table.values().len());
    w.extend([nh, nd, np, 0].map(f32::from_bits));
    for a in &table.albedo_or_init(derived)[..ALBEDO_SIZE] {
        w.extend(a.to_array());
    }
    w.extend([sampling_alpha(table), diffuse_share(table), 0.0, 0.0]);
    for v in table.values() {
        w.extend(v);
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::GltfBrdf;

    fn unit(x: f32, y: f32, z: f32) -> Vec3 {
        Vec3::new(x, y, z).normalize()
    }

    #[test]
    fn half_diff_inverts_directions_and_ignores_the_azimuth_of_the_pair() {
        for &(th, td, pd) in &[(0.3, 0.4, 0.5), (0.05, 1.2, 2.9), (0.9, 0.2, 1.4)] {
            let (wi, wo) = directions(th, td, pd);
            let got = half_diff(Vec3::Z, wi, wo);
            for (g, w) in got.iter().zip([th, td, pd]) {
                assert!((g - w).abs() < 1e-4, "{got:?} vs {:?}", (th, td, pd));
            }
            // Turned about the normal, the pair has the same angles (isotropy).
            let r = glam::Quat::from_rotation_z(1.1);
            let turned = half_diff(Vec3::Z, r * wi, r * wo);
            for (g, w) in turned.iter().zip(got) {
                assert!((g - w).abs() < 1e-4, "{turned:?} vs {got:?}");
            }
            // And about any other normal, once the frame is carried along.
            let q = glam::Quat::from_rotation_arc(Vec3::Z, unit(0.3, -0.5, 0.8));
            let moved = half_diff(q * Vec3::Z, q * wi, q * wo);
            for (g, w) in moved.iter().zip(got) {
                assert!((g - w).abs() < 1e-3, "{moved:?} vs {got:?}");
            }
        }
        // Reciprocity: swapping the directions moves φd by π, which folds to the same cell.
        let (wi, wo) = directions(0.4, 0.7, 0.6);
        let a = half_diff(Vec3::Z, wi, wo);
        let b = half_diff(Vec3::Z, wo, wi);
        assert!((a[2] - b[2]).abs() < 1e-4, "{a:?} {b:?}");
    }

    #[test]
    fn lookup_gives_samples_exactly_and_interpolates_between() {
        let t = MeasuredBrdf::from_fn([5, 6, 7], |th, td, pd| [th, td, pd.sin()]).unwrap();
        let s = MeasuredBrdf::sample_angles([5, 6, 7], [3, 2, 4]);
        let v = lookup(&t, s);
        assert!((v - Vec3::from(t.value(3, 2, 4))).abs().max_element() < 1e-6);
        // θd is linear in its coordinate, so between samples it is exact too.
        let mid = lookup(&t, [s[0], s[1] + 0.1, s[2]]);
        assert!((mid.y - (s[1] + 0.1)).abs() < 1e-5);
        // φd wraps: just below π reads between the last sample and the first.
        let wrap = lookup(&t, [s[0], s[1], PI - 1e-3]);
        let frac = (PI - 1e-3) / PI * 7.0 - 6.0;
        let want = (6.0 * PI / 7.0).sin() * (1.0 - frac);
        assert!(
            want > 1e-4 && (wrap.z - want).abs() < 1e-5,
            "{wrap} vs {want}"
        );
        // Beyond the last θh sample it clamps.
        let far = lookup(&t, [FRAC_PI_2, 0.0, 0.0]);
        assert!((far.x - t.value(4, 0, 0)[0]).abs() < 1e-6);
        // Nothing non-finite gets in.
        assert!(lookup(&t, [f32::NAN, f32::INFINITY, f32::NAN]).is_finite());
    }

    /// The albedo of a Lambertian table is its reflectance at every angle; that of a tabulated
    /// glTF BRDF is the analytic BRDF's (by the metallic-roughness module's own quadrature).
    #[test]
    fn the_albedo_curve_is_the_integral_of_the_table() {
        let white = MeasuredBrdf::from_fn([16, 8, 8], |_, _, _| [0.8 / PI; 3]).unwrap();
        for (j, a) in albedo_curve(&white).iter().enumerate().skip(1) {
            assert!((a.x - 0.8).abs() < 4e-3, "μ index {j}: {a}");
        }
        let m = Material::metallic_roughness(Vec3::new(1.0, 0.71, 0.29), 1.0, 0.5);
        let g = GltfBrdf::of(&m).unwrap();
        let table = tabulate([64, 32, 32], |n, wi, wo| g.f(n, wi, wo)).unwrap();
        for mu in [0.2f32, 0.5, 0.9] {
            let wo = Vec3::new((1.0 - mu * mu).sqrt(), 0.0, mu);
            let want = crate::metallic_roughness::tests::albedo(&g, wo);
            let got = albedo(&table, mu);
            assert!(
                (got - want).abs().max_element() < 0.015,
                "μ {mu}: table {got}, analytic {want}"
            );
        }
    }

    #[test]
    fn a_measured_material_needs_its_table() {
        let table = MeasuredBrdf::from_fn([4, 4, 4], |_, _, _| [0.1; 3]).unwrap();
        let mut handles = radiant_scene::Assets::new();
        let h = handles.insert(table.clone());
        let m = Material::measured(h);
        assert!(ResolvedMaterial::from(&m).table().is_none());
        assert!(ResolvedMaterial::new(&m, Some(&table)).table().is_some());
        let plain = Material::default();
        assert!(
            ResolvedMaterial::new(&plain, Some(&table))
                .table()
                .is_none()
        );
    }

    #[test]
    fn the_sampling_alpha_follows_the_peak() {
        for alpha in [0.05f32, 0.2, 0.5] {
            let m = Material::metallic_roughness(Vec3::ONE, 1.0, alpha.sqrt());
            let g = GltfBrdf::of(&m).unwrap();
            let t = tabulate([90, 8, 8], |n, wi, wo| g.f(n, wi, wo)).unwrap();
            let fit = sampling_alpha(&t);
            assert!((fit / alpha - 1.0).abs() < 0.25, "α {alpha}: fitted {fit}");
        }
        let flat = MeasuredBrdf::from_fn([8, 4, 4], |_, _, _| [0.2; 3]).unwrap();
        assert_eq!(sampling_alpha(&flat), 1.0);
    }

    #[test]
    fn gpu_words_are_header_curve_and_cells() {
        let t = MeasuredBrdf::from_fn([2, 3, 4], |th, _, _| [th, 0.0, 1.0]).unwrap();
        let w = gpu_words(&t);
        assert_eq!(w.len(), GPU_HEADER_WORDS + 3 * 24);
        assert_eq!(w[0].to_bits(), 2);
        assert_eq!(w[2].to_bits(), 4);
        assert_eq!(w[GPU_HEADER_WORDS + 3 * 12], t.value(1, 0, 0)[0]);
    }
}
