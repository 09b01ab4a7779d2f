//! Light from an environment image for the passes that do not trace it: the image
//! prefiltered once into what a surface's response needs, and each family's weights on it.
//!
//! The path tracer samples the image itself, and Whitted's mirrors and glass read it exactly.
//! Everything else (the raster passes, Whitted's other surfaces) answers the image with the
//! split sum of image-based lighting, as Filament, Bevy and the glTF Sample Viewer do:
//!
//! ```text
//! L(v) ≈ D(base) · Ē(n)  +  S(base) · P(r, reflect(−v, n) leaning to n by α)
//! ```
//!
//! - `Ē(n)` ([`PrefilteredEnvironment::irradiance`]) is the irradiance about the normal over
//!   π: the cosine-weighted mean radiance of the hemisphere, so that a uniform environment of
//!   radiance 1 gives exactly 1. It is a 64 × 32 equirectangular map, each texel the exact
//!   cosine-weighted sum over the image at 128 × 64 (texel by texel, each with its solid
//!   angle), rather than nine spherical harmonics: a small sun gives SH9 rings and negative
//!   lobes, the sum gives none;
//! - `P(r, d)` ([`PrefilteredEnvironment::specular`]) is the image filtered by GGX's lobe of
//!   perceptual roughness `r` about `d`, with the split sum's assumption `n = v = d`. It is a
//!   chain of [`SPECULAR_LEVELS`] equirectangular levels, each half the width of the one
//!   before: level `k` is filtered for `r = k / (SPECULAR_LEVELS − 1)`, and a lookup
//!   interpolates between the two nearest (on the GPU, `textureSampleLevel` at `r · 6`).
//!   Level 0 is the image itself, resampled to 1024–2048 texels across. Each texel of a
//!   rougher level averages GGX samples ([`samples_at`] of them, Hammersley points), each read
//!   from a mip of the image as wide as the sample's share of the lobe (Křivánek and
//!   Colbert 2008), so that a small bright sun neither sparkles nor vanishes;
//! - `D` and `S` ([`EnvironmentWeights`], [`environment_weights`]) are the family's: the
//!   glTF BRDF's split-sum table split into its diffuse and specular parts; the empirical
//!   family's `kd` and `ks` with the lobe's equivalent GGX roughness; a measured table's
//!   albedo shared between a diffuse floor and its fitted GGX width. Under a uniform
//!   environment `D + S` is each family's directional albedo (the white furnace).
//!
//! The prefiltering is deterministic (each texel alone, on worker threads) and made once per
//! image: [`prefiltered`] keeps the results of the last images it was given, by their
//! content, so the raster passes and Whitted share one. The environment's intensity and
//! rotation are applied at lookup, so changing them filters nothing again.

use std::f32::consts::{PI, TAU};
use std::sync::{Arc, Mutex};

use glam::{Vec2, Vec3};
use radiant_scene::environment::{
    Environment, direction_to_uv, lookup, mean_radiance, uv_to_direction,
};
use radiant_scene::{ColorSpace, Texture};
use rayon::prelude::*;

use crate::brdf::Family;
use crate::measured::ResolvedMaterial;
use crate::metallic_roughness::{BaseSplit, ggx_d};
use crate::optics::reflect;
use crate::sampling::basis;

/// The prefiltered specular chain's levels: level `k` is filtered for perceptual roughness
/// `k / (SPECULAR_LEVELS − 1)`.
pub const SPECULAR_LEVELS: usize = 7;
/// GGX samples per texel of the first filtered level; each rougher level, a quarter the
/// texels of the one before, takes four times as many, up to [`MAX_SPECULAR_SAMPLES`] (see
/// [`samples_at`]).
pub const SPECULAR_SAMPLES: u32 = 64;
/// The most GGX samples per texel of any level.
pub const MAX_SPECULAR_SAMPLES: u32 = 2048;

/// GGX samples per texel of filtered level `k` (from 1): [`SPECULAR_SAMPLES`] times four per
/// level, so that each level costs about the same and a wide lobe's tail, where a small sun
/// lies, is sampled about as densely as a narrow lobe's peak. With 64, 256 and 1024 samples
/// a 1.5° sun of 400 times the sky's radiance left errors of 13 %, 7 % and 4 % at roughness
/// 0.5 (`tests/environment.rs`).
pub fn samples_at(k: usize) -> u32 {
    (SPECULAR_SAMPLES << (2 * k.saturating_sub(1).min(8))).min(MAX_SPECULAR_SAMPLES)
}
/// The narrowest level 0 (an image narrower than this is resampled up to it, so that the
/// roughest level keeps 16 texels across).
pub const MIN_BASE_WIDTH: u32 = 1024;
/// The widest level 0 (a wider image is averaged down to it).
pub const MAX_BASE_WIDTH: u32 = 2048;
/// The irradiance map's width (its height is half).
pub const IRRADIANCE_WIDTH: u32 = 64;
/// The width of the image mip that the irradiance is summed over.
const IRRADIANCE_SOURCE_WIDTH: u32 = 128;
/// How many images [`prefiltered`] keeps.
const CACHED: usize = 2;

/// An environment image prefiltered for the split sum (see the [module docs](self)). Its
/// maps are equirectangular in the image's frame, with the image's mapping; read them with a
/// direction turned into that frame ([`Environment::to_map`]).
#[derive(Clone, Debug, PartialEq)]
pub struct PrefilteredEnvironment {
    /// [`SPECULAR_LEVELS`] levels, each half as wide as the last; level `k` is filtered for
    /// roughness `k / (SPECULAR_LEVELS − 1)`, level 0 is the image.
    pub specular: Vec<Texture>,
    /// The irradiance over π, [`IRRADIANCE_WIDTH`] × half as many texels.
    pub irradiance: Texture,
    /// The image's mean radiance ([`mean_radiance`]): the constant environment of the
    /// shading that has no BRDF to filter it with.
    pub mean: Vec3,
}

impl PrefilteredEnvironment {
    /// Prefilters `map` (see [`prefiltered`], which keeps the result).
    pub fn new(map: &Texture) -> Self {
        Self::with_progress(map, |_, _| {})
    }

    /// [`new`](Self::new), telling `progress` `(done, total)` in units of work (rows of
    /// texels weighted by their samples) as it goes.
    pub fn with_progress(map: &Texture, mut progress: impl FnMut(u64, u64)) -> Self {
        let base = base_level(map);
        let pyramid = pyramid(base);
        let w0 = pyramid[0].width;
        let widths: Vec<u32> = (0..SPECULAR_LEVELS).map(|k| w0 >> k).collect();
        // Work per level: its texels times its samples; the irradiance's texels times the
        // texels it sums.
        let source = pyramid
            .iter()
            .position(|t| t.width <= IRRADIANCE_SOURCE_WIDTH)
            .unwrap_or(pyramid.len() - 1);
        let irradiance_work =
            u64::from(IRRADIANCE_WIDTH * IRRADIANCE_WIDTH / 2) * texel_count(&pyramid[source]) / 64;
        let level_work = |k: usize| {
            let w = widths[k];
            u64::from(w) * u64::from(w / 2) * u64::from(samples_at(k))
        };
        let total = (1..SPECULAR_LEVELS).map(level_work).sum::<u64>() + irradiance_work;
        let mut done = 0;
        progress(0, total);
        let mut specular = vec![pyramid[0].clone()];
        for (k, &w) in widths.iter().enumerate().skip(1) {
            let roughness = k as f32 / (SPECULAR_LEVELS - 1) as f32;
            specular.push(filter_level(
                &pyramid,
                w,
                roughness,
                samples_at(k),
                |rows| {
                    done += level_work(k) * u64::from(rows) / u64::from(w / 2);
                    progress(done, total);
                },
            ));
        }
        let irradiance = irradiance_map(&pyramid[source]);
        progress(total, total);
        Self {
            specular,
            irradiance,
            mean: mean_radiance(map),
        }
    }

    /// The specular map at perceptual roughness `roughness` (clamped to `[0, 1]`) in
    /// direction `d` of the image's frame, between the two nearest levels.
    pub fn specular(&self, d: Vec3, roughness: f32) -> Vec3 {
        let lod = roughness.clamp(0.0, 1.0) * (SPECULAR_LEVELS - 1) as f32;
        trilinear(&self.specular, direction_to_uv(d), lod)
    }

    /// The irradiance over π about unit normal `n` of the image's frame.
    pub fn irradiance(&self, n: Vec3) -> Vec3 {
        lookup(&self.irradiance, direction_to_uv(n))
    }

    /// Bytes of its maps, as the raster passes hold them (RGBA f16).
    pub fn bytes(&self) -> u64 {
        let texels: u64 =
            self.specular.iter().map(texel_count).sum::<u64>() + texel_count(&self.irradiance);
        texels * 8
    }
}

/// What [`prefiltered`] keeps: the last images' content hashes with their results.
static KEPT: Mutex<Vec<(u64, Arc<PrefilteredEnvironment>)>> = Mutex::new(Vec::new());

/// The image prefiltered (see the [module docs](self)), made the first time an image with its
/// texels is asked for and kept for the last two; `progress` hears `(done, total)` while it
/// is made, and nothing when it is kept.
pub fn prefiltered(map: &Texture, progress: impl FnMut(u64, u64)) -> Arc<PrefilteredEnvironment> {
    let key = content_hash(map);
    if let Some(p) = kept(key) {
        return p;
    }
    let made = Arc::new(PrefilteredEnvironment::with_progress(map, progress));
    if let Ok(mut kept) = KEPT.lock() {
        kept.retain(|(k, _)| *k != key);
        kept.insert(0, (key, made.clone()));
        kept.truncate(CACHED);
    }
    made
}

fn kept(key: u64) -> Option<Arc<PrefilteredEnvironment>> {
    let kept = KEPT.lock().ok()?;
    kept.iter().find(|(k, _)| *k == key).map(|(_, p)| p.clone())
}

/// FNV-1a over the image's size and texel bits.
fn content_hash(map: &Texture) -> u64 {
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    let mut eat = |x: u32| {
        for b in x.to_le_bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    };
    eat(map.width);
    eat(map.height);
    for t in &map.texels {
        for c in t {
            eat(c.to_bits());
        }
    }
    h
}

fn texel_count(t: &Texture) -> u64 {
    u64::from(t.width) * u64::from(t.height)
}

/// A linear RGBA texture of `width × height` from RGB texels.
fn texture(width: u32, height: u32, rgb: Vec<Vec3>) -> Texture {
    Texture {
        width,
        height,
        texels: rgb.into_iter().map(|c| [c.x, c.y, c.z, 1.0]).collect(),
        color_space: ColorSpace::Linear,
        sampler: Default::default(),
    }
}

/// The solid angle of row `y` of an equirectangular image `h` rows high, per texel of a row
/// `w` wide: its band's `2π (cos θ₀ − cos θ₁)` shared among the row.
fn texel_solid_angle(y: u32, w: u32, h: u32) -> f32 {
    let t0 = y as f32 / h as f32 * PI;
    let t1 = (y + 1) as f32 / h as f32 * PI;
    TAU * (t0.cos() - t1.cos()) / w as f32
}

/// A texel as radiance: negative and non-finite channels read as 0.
fn radiance(t: [f32; 4]) -> Vec3 {
    let c = Vec3::new(t[0], t[1], t[2]);
    if c.is_finite() {
        c.max(Vec3::ZERO)
    } else {
        Vec3::ZERO
    }
}

/// Level 0: the image at a power-of-two width between [`MIN_BASE_WIDTH`] and
/// [`MAX_BASE_WIDTH`], each texel the solid-angle-weighted mean of the points of the image
/// it covers (4 × 4 per texel, or as many as the image has across it).
fn base_level(map: &Texture) -> Texture {
    let w = (1u32 << (31 - map.width.max(1).leading_zeros())).clamp(MIN_BASE_WIDTH, MAX_BASE_WIDTH);
    let h = w / 2;
    let per = (map.width.div_ceil(w)).clamp(4, 8);
    // Read as radiance: a copy only if some texel is negative or not finite (the loader
    // refuses such files; an image made in code may hold them).
    let is_radiance = |t: &[f32; 4]| radiance(*t) == Vec3::new(t[0], t[1], t[2]);
    let clean = if map.texels.iter().all(is_radiance) {
        std::borrow::Cow::Borrowed(map)
    } else {
        std::borrow::Cow::Owned(Texture {
            width: map.width,
            height: map.height,
            texels: map
                .texels
                .iter()
                .map(|&t| radiance(t).extend(1.0).to_array())
                .collect(),
            color_space: map.color_space,
            sampler: map.sampler,
        })
    };
    let rows: Vec<Vec<Vec3>> = (0..h)
        .into_par_iter()
        .map(|y| {
            (0..w)
                .map(|x| {
                    let mut sum = Vec3::ZERO;
                    let mut weight = 0.0;
                    for j in 0..per {
                        let v = (y as f32 + (j as f32 + 0.5) / per as f32) / h as f32;
                        let s = (v * PI).sin();
                        for i in 0..per {
                            let u = (x as f32 + (i as f32 + 0.5) / per as f32) / w as f32;
                            sum += lookup(&clean, Vec2::new(u, v)) * s;
                            weight += s;
                        }
                    }
                    if weight > 0.0 {
                        sum / weight
                    } else {
                        Vec3::ZERO
                    }
                })
                .collect()
        })
        .collect();
    texture(w, h, rows.concat())
}

/// The image's mips down to 8 texels across, each texel the solid-angle-weighted mean of the
/// four beneath it.
fn pyramid(base: Texture) -> Vec<Texture> {
    let mut levels = vec![base];
    while levels.last().is_some_and(|t| t.width > 8) {
        let t = levels.last().expect("one level");
        let (w, h) = (t.width / 2, t.height / 2);
        let at = |x: u32, y: u32| radiance(t.texel(x, y));
        let rgb = (0..h)
            .flat_map(|y| {
                let (a, b) = (
                    texel_solid_angle(2 * y, t.width, t.height),
                    texel_solid_angle(2 * y + 1, t.width, t.height),
                );
                (0..w).map(move |x| {
                    let top = at(2 * x, 2 * y) + at(2 * x + 1, 2 * y);
                    let bottom = at(2 * x, 2 * y + 1) + at(2 * x + 1, 2 * y + 1);
                    (top * a + bottom * b) / (2.0 * (a + b))
                })
            })
            .collect();
        levels.push(texture(w, h, rgb));
    }
    levels
}

/// `levels` at `uv` and fractional level `lod`, bilinear in each of the two nearest.
fn trilinear(levels: &[Texture], uv: Vec2, lod: f32) -> Vec3 {
    let last = levels.len() - 1;
    let lod = lod.clamp(0.0, last as f32);
    let i0 = (lod.floor() as usize).min(last);
    let i1 = (i0 + 1).min(last);
    let t = lod - i0 as f32;
    let a = lookup(&levels[i0], uv);
    if t <= 0.0 {
        return a;
    }
    a * (1.0 - t) + lookup(&levels[i1], uv) * t
}

/// Point `i` of `n` of the Hammersley set.
fn hammersley(i: u32, n: u32) -> [f32; 2] {
    [
        (i as f32 + 0.5) / n as f32,
        i.reverse_bits() as f32 * (1.0 / 4_294_967_296.0),
    ]
}

/// One filtered level, `width` texels across, for perceptual `roughness`: each texel the
/// mean of the image over GGX's lobe about its direction (see the [module docs](self)),
/// `progress` hearing how many rows each batch finished.
fn filter_level(
    pyramid: &[Texture],
    width: u32,
    roughness: f32,
    count: u32,
    mut progress: impl FnMut(u32),
) -> Texture {
    let height = width / 2;
    let alpha = (roughness * roughness).max(1e-4);
    let texel = 4.0 * PI / texel_count(&pyramid[0]) as f32;
    let samples: Vec<(Vec3, f32)> = (0..count)
        .filter_map(|i| {
            let [u1, u2] = hammersley(i, count);
            let cos2 = (1.0 - u1) / (1.0 + (alpha * alpha - 1.0) * u1);
            let (c, s) = (cos2.sqrt(), (1.0 - cos2).max(0.0).sqrt());
            let phi = TAU * u2;
            let h = Vec3::new(s * phi.cos(), s * phi.sin(), c);
            // With n = v, the reflected direction and its density D/4.
            let l = reflect(-Vec3::Z, h);
            if l.z <= 0.0 {
                return None;
            }
            let pdf = ggx_d(alpha, c) / 4.0;
            let share = 1.0 / (count as f32 * pdf);
            // Křivánek and Colbert's level: half the log of the sample's solid angle over a
            // texel's, one level blurrier (a bias of 0, 2 and 3 measured worse against the
            // integral).
            let lod = (0.5 * (share / texel).log2() + 1.0).max(0.0);
            Some((l, lod))
        })
        .collect();
    let row = |y: u32| -> Vec<Vec3> {
        (0..width)
            .map(|x| {
                let uv = Vec2::new(
                    (x as f32 + 0.5) / width as f32,
                    (y as f32 + 0.5) / height as f32,
                );
                let n = uv_to_direction(uv);
                let (t, b) = basis(n);
                let mut sum = Vec3::ZERO;
                let mut weight = 0.0;
                for &(l, lod) in &samples {
                    let d = t * l.x + b * l.y + n * l.z;
                    sum += trilinear(pyramid, direction_to_uv(d), lod) * l.z;
                    weight += l.z;
                }
                if weight > 0.0 {
                    sum / weight
                } else {
                    Vec3::ZERO
                }
            })
            .collect()
    };
    let batch = height.div_ceil(16).max(1);
    let mut rgb = Vec::with_capacity((width * height) as usize);
    let mut y = 0;
    while y < height {
        let end = (y + batch).min(height);
        let rows: Vec<Vec<Vec3>> = (y..end).into_par_iter().map(row).collect();
        rgb.extend(rows.into_iter().flatten());
        progress(end - y);
        y = end;
    }
    texture(width, height, rgb)
}

/// The irradiance over π from `source`, at [`IRRADIANCE_WIDTH`] × half: per texel, the sum
/// over every texel of `source` of its radiance, cosine and solid angle, over the same sum
/// without the radiance (which is π up to the sum's own error), so that a uniform image
/// gives exactly its radiance.
fn irradiance_map(source: &Texture) -> Texture {
    let (w, h) = (IRRADIANCE_WIDTH, IRRADIANCE_WIDTH / 2);
    let texels: Vec<(Vec3, Vec3)> = (0..source.height)
        .flat_map(|y| {
            let omega = texel_solid_angle(y, source.width, source.height);
            (0..source.width).map(move |x| {
                let uv = Vec2::new(
                    (x as f32 + 0.5) / source.width as f32,
                    (y as f32 + 0.5) / source.height as f32,
                );
                (uv_to_direction(uv) * omega, radiance(source.texel(x, y)))
            })
        })
        .collect();
    let rgb: Vec<Vec3> = (0..w * h)
        .into_par_iter()
        .map(|i| {
            let uv = Vec2::new(
                ((i % w) as f32 + 0.5) / w as f32,
                ((i / w) as f32 + 0.5) / h as f32,
            );
            let n = uv_to_direction(uv);
            let mut sum = Vec3::ZERO;
            let mut weight = 0.0;
            for &(d_omega, l) in &texels {
                let c = n.dot(d_omega);
                if c > 0.0 {
                    sum += l * c;
                    weight += c;
                }
            }
            if weight > 0.0 {
                sum / weight
            } else {
                Vec3::ZERO
            }
        })
        .collect();
    texture(w, h, rgb)
}

/// How a material at a point answers an environment under the split sum (see the
/// [module docs](self)), each part affine in the base colour: the reflected radiance is
/// `diffuse.at(base) · Ē(n) + specular.at(base) · P(roughness, reflect(−v, n))`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnvironmentWeights {
    /// What the irradiance over π is multiplied by.
    pub diffuse: BaseSplit,
    /// What the prefiltered radiance is multiplied by.
    pub specular: BaseSplit,
    /// The perceptual roughness (`√α` of GGX) the prefiltered map is read at.
    pub roughness: f32,
}

impl EnvironmentWeights {
    /// No response.
    pub const ZERO: EnvironmentWeights = EnvironmentWeights {
        diffuse: BaseSplit::ZERO,
        specular: BaseSplit::ZERO,
        roughness: 1.0,
    };

    /// Both parts scaled by `k` (the material's occlusion).
    pub fn scaled(self, k: f32) -> Self {
        Self {
            diffuse: self.diffuse * Vec3::splat(k),
            specular: self.specular * Vec3::splat(k),
            ..self
        }
    }
}

/// A material's weights on the environment at unit normal `n` seen from unit `v`, scaled by
/// its occlusion: each family's own (`empirical::environment_weights`,
/// [`GltfBrdf::environment_weights`](crate::GltfBrdf::environment_weights),
/// `measured::environment_weights`).
pub fn environment_weights<'a>(
    material: impl Into<ResolvedMaterial<'a>>,
    n: Vec3,
    v: Vec3,
) -> EnvironmentWeights {
    let resolved = material.into();
    Family::of(resolved)
        .environment_weights(n, v)
        .scaled(resolved.material.occlusion)
}

/// The radiance a material at unit normal `n` reflects towards unit `v` from environment
/// `env`, prefiltered as `pre`, as an affine function of the base colour: the split sum of
/// the [module docs](self), times the environment's intensity.
pub fn environment_split<'a>(
    material: impl Into<ResolvedMaterial<'a>>,
    env: &Environment,
    pre: &PrefilteredEnvironment,
    n: Vec3,
    v: Vec3,
) -> BaseSplit {
    let w = environment_weights(material, n, v);
    let irradiance = pre.irradiance(env.to_map(n)) * env.intensity;
    let d = specular_direction(n, v, w.roughness);
    let specular = pre.specular(env.to_map(d), w.roughness) * env.intensity;
    w.diffuse * irradiance + w.specular * specular
}

/// Where the prefiltered map is read for a surface of unit normal `n` seen from unit `v` at
/// perceptual `roughness`: the mirror direction drawn towards the normal by GGX's `α`, as
/// Filament does, because a rough lobe's peak leans from the mirror direction towards the
/// normal (the off-specular peak), which the split sum's `n = v` filtering cannot show.
pub fn specular_direction(n: Vec3, v: Vec3, roughness: f32) -> Vec3 {
    let alpha = (roughness * roughness).clamp(0.0, 1.0);
    reflect(-v, n).lerp(n, alpha).normalize_or(n)
}

/// [`environment_split`] at the material's own base colour.
pub fn environment_response<'a>(
    material: impl Into<ResolvedMaterial<'a>>,
    env: &Environment,
    pre: &PrefilteredEnvironment,
    n: Vec3,
    v: Vec3,
) -> Vec3 {
    let resolved = material.into();
    environment_split(resolved, env, pre, n, v).at(resolved.material.kd)
}
