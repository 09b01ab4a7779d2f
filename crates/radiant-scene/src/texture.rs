//! Textures as assets: decoded images in linear light, their colour space and sampler, and
//! how a [`Material`](crate::Material) refers to them.
//!
//! The texture type lives here, below the material, as Bevy's `Image` sits below its
//! `StandardMaterial`: a material holds [`TextureSlot`]s (a texture handle, the UV set and its
//! transform) and any renderer can follow them through
//! [`RenderAssets::textures`](crate::RenderAssets::textures). Decoding files into textures is
//! radiant-assets' job.

use crate::asset::Handle;

/// How the texture's stored values map to linear values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ColorSpace {
    /// sRGB-encoded colour (glTF base colour and emissive textures); decoded to linear on load.
    Srgb,
    /// Linear data (normal, metallic-roughness and occlusion textures); stored as is.
    Linear,
}

/// The sRGB transfer function (linear → encoded, IEC 61966-2-1), for `x` in `[0, 1]` (clamped
/// there). The WGSL twin is `srgb` in radiant-raster's `tonemap.wgsl`.
pub fn linear_to_srgb(x: f32) -> f32 {
    let x = x.clamp(0.0, 1.0);
    if x <= 0.003_130_8 {
        12.92 * x
    } else {
        (1.055 * x.powf(1.0 / 2.4) - 0.055).min(1.0)
    }
}

/// The inverse of [`linear_to_srgb`] (encoded → linear): how an sRGB texture's texels are
/// decoded on load.
pub fn srgb_to_linear(x: f32) -> f32 {
    let x = x.clamp(0.0, 1.0);
    if x <= 0.040_45 {
        x / 12.92
    } else {
        ((x + 0.055) / 1.055).powf(2.4)
    }
}

/// Texture coordinate wrapping, as glTF samplers define it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Wrap {
    /// Repeat (the glTF default).
    #[default]
    Repeat,
    /// Clamp to the edge.
    ClampToEdge,
    /// Mirrored repeat.
    MirroredRepeat,
}

/// Texture filtering.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Filter {
    /// Nearest texel.
    Nearest,
    /// Linear interpolation (the default when a file does not say).
    #[default]
    Linear,
}

/// A sampler: how a texture is meant to be read. Recorded for the texture-mapping passes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct Sampler {
    /// Wrapping along u.
    pub wrap_u: Wrap,
    /// Wrapping along v.
    pub wrap_v: Wrap,
    /// Magnification filter.
    pub mag: Filter,
    /// Minification filter.
    pub min: Filter,
    /// Whether the minification filter uses mipmaps.
    pub mipmaps: bool,
}

/// The most probes an anisotropic lookup takes along its footprint (the GPU passes ask their
/// samplers for the same clamp, where the adapter filters anisotropically).
pub const MAX_ANISOTROPY: u32 = 16;

impl Sampler {
    /// Whether the sampler may filter anisotropically: linear magnification and minification
    /// with mipmaps (wgpu's rule for a sampler's anisotropy clamp; the others filter
    /// isotropically on the GPU and in the tracers alike).
    pub fn allows_anisotropy(&self) -> bool {
        self.mag == Filter::Linear && self.min == Filter::Linear && self.mipmaps
    }
}

/// Where a lookup reads a texture: a point in UV units and the footprint around it, an
/// ellipse given by its two axes (full widths, in UV units). A zero footprint reads level 0.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Footprint {
    /// The centre.
    pub uv: [f32; 2],
    /// One axis of the ellipse, across its whole width.
    pub axis_a: [f32; 2],
    /// The other axis.
    pub axis_b: [f32; 2],
}

impl Footprint {
    /// A point read at level 0, with no footprint.
    pub fn point(uv: [f32; 2]) -> Self {
        Self {
            uv,
            ..Self::default()
        }
    }
}

/// A decoded texture: linear RGBA in f32, row by row from the top.
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// `width × height` linear RGBA texels.
    pub texels: Vec<[f32; 4]>,
    /// The colour space the image was stored in (already decoded).
    pub color_space: ColorSpace,
    /// How it is meant to be sampled.
    pub sampler: Sampler,
}

impl Texture {
    /// The texel at column `x`, row `y` (from the top), clamped to the image; transparent
    /// black for an empty texture.
    pub fn texel(&self, x: u32, y: u32) -> [f32; 4] {
        if self.width == 0 || self.height == 0 {
            return [0.0; 4];
        }
        let (x, y) = (x.min(self.width - 1), y.min(self.height - 1));
        self.texels
            .get((y * self.width + x) as usize)
            .copied()
            .unwrap_or([0.0; 4])
    }

    /// The mean of every texel, per channel (transparent black for an empty texture).
    pub fn mean(&self) -> [f32; 4] {
        if self.texels.is_empty() {
            return [0.0; 4];
        }
        let mut sum = [0f64; 4];
        for t in &self.texels {
            for (s, v) in sum.iter_mut().zip(t) {
                *s += *v as f64;
            }
        }
        sum.map(|s| (s / self.texels.len() as f64) as f32)
    }
}

/// One level of a texture's mip chain: linear RGBA texels, row by row from the top.
#[derive(Clone, Debug, PartialEq)]
pub struct MipLevel {
    /// Width in texels (at least 1).
    pub width: u32,
    /// Height in texels (at least 1).
    pub height: u32,
    /// `width × height` linear RGBA texels.
    pub texels: Vec<[f32; 4]>,
}

/// The weights with which `n0` source texels fall into `n` texels of a coarser level, for
/// each coarse texel: `(first source texel, weights)`, each coarse texel covering
/// `n0 / n` source texels exactly (a box filter, fractional at the ends).
fn box_weights(n0: u32, n: u32) -> Vec<(usize, Vec<f32>)> {
    let scale = n0 as f64 / n as f64;
    (0..n)
        .map(|i| {
            let (lo, hi) = (i as f64 * scale, (i + 1) as f64 * scale);
            let first = lo.floor() as usize;
            let last = (hi.ceil() as usize).min(n0 as usize);
            let weights = (first..last)
                .map(|k| ((hi.min(k as f64 + 1.0) - lo.max(k as f64)) / scale) as f32)
                .collect();
            (first, weights)
        })
        .collect()
}

impl MipLevel {
    /// `self` halved exactly in both directions (or kept where a side is 1): each texel the
    /// mean of the 2 × 2 (or 2 × 1) it covers.
    fn halved(&self, width: u32, height: u32) -> MipLevel {
        let (w0, sx, sy) = (
            self.width as usize,
            (self.width / width) as usize,
            (self.height / height) as usize,
        );
        let scale = 1.0 / (sx * sy) as f32;
        let mut texels = Vec::with_capacity((width * height) as usize);
        for y in 0..height as usize {
            for x in 0..width as usize {
                let mut acc = [0.0f32; 4];
                for dy in 0..sy {
                    let row = &self.texels[(y * sy + dy) * w0 + x * sx..][..sx];
                    for t in row {
                        for c in 0..4 {
                            acc[c] += t[c];
                        }
                    }
                }
                texels.push(acc.map(|a| a * scale));
            }
        }
        MipLevel {
            width,
            height,
            texels,
        }
    }

    /// `self` box-filtered to `width × height`: each texel is the exact, area-weighted mean of
    /// the texels it covers (rows, then columns; the filter is separable).
    fn box_filtered(&self, width: u32, height: u32) -> MipLevel {
        let (w0, h0) = (self.width as usize, self.height as usize);
        let columns = box_weights(self.width, width);
        let mut rows = vec![[0.0f32; 4]; width as usize * h0];
        for y in 0..h0 {
            for (x, (first, weights)) in columns.iter().enumerate() {
                let mut acc = [0.0f32; 4];
                for (k, w) in weights.iter().enumerate() {
                    let t = self.texels[y * w0 + first + k];
                    for c in 0..4 {
                        acc[c] += t[c] * w;
                    }
                }
                rows[y * width as usize + x] = acc;
            }
        }
        let lines = box_weights(self.height, height);
        let mut texels = vec![[0.0f32; 4]; (width * height) as usize];
        for (y, (first, weights)) in lines.iter().enumerate() {
            for x in 0..width as usize {
                let mut acc = [0.0f32; 4];
                for (k, w) in weights.iter().enumerate() {
                    let t = rows[(first + k) * width as usize + x];
                    for c in 0..4 {
                        acc[c] += t[c] * w;
                    }
                }
                texels[y * width as usize + x] = acc;
            }
        }
        MipLevel {
            width,
            height,
            texels,
        }
    }
}

impl Texture {
    /// The number of levels in a full mip chain: down to 1 × 1, halving (rounding down) each
    /// step, as wgpu and glTF viewers count them.
    pub fn mip_count(&self) -> u32 {
        32 - self.width.max(self.height).max(1).leading_zeros()
    }

    /// The full mip chain, level 0 first, averaged in linear light (so sRGB textures darken
    /// nothing). Level `l` is `max(1, w >> l) × max(1, h >> l)`, and each of its texels is
    /// the exact box filter of the level-0 texels it covers, also for sizes that are not powers
    /// of two: a level is made from the previous one where that halves exactly, else from
    /// level 0.
    pub fn mip_chain(&self) -> Vec<MipLevel> {
        let (w, h) = (self.width.max(1), self.height.max(1));
        let base = MipLevel {
            width: w,
            height: h,
            texels: if self.texels.len() == (w * h) as usize {
                self.texels.clone()
            } else {
                vec![[0.0; 4]; (w * h) as usize]
            },
        };
        let mut levels = vec![base];
        for l in 1..self.mip_count() {
            let (lw, lh) = ((w >> l).max(1), (h >> l).max(1));
            let prev = levels.last().expect("level 0 exists");
            let halves = |n: u32, m: u32| n == m * 2 || (n == 1 && m == 1);
            let next = if halves(prev.width, lw) && halves(prev.height, lh) {
                prev.halved(lw, lh)
            } else {
                levels[0].box_filtered(lw, lh)
            };
            levels.push(next);
        }
        levels
    }

    /// Bilinear sample of level 0 at `uv` (`(0, 0)` the top-left corner of the image, as in
    /// glTF), with the sampler's wrap modes; a nearest magnification filter picks the nearest
    /// texel instead. Transparent black for an empty texture.
    pub fn sample(&self, uv: [f32; 2]) -> [f32; 4] {
        sample_grid(
            (self.width, self.height, &self.texels),
            &self.sampler,
            self.sampler.mag,
            uv,
        )
    }

    /// The texture sampled at `uv` at mip level `lod`, as a GPU samples it, `coarser` being
    /// its levels from 1 on (its [`mip_chain`](Self::mip_chain) less the first): at or below
    /// level 0 (a magnified texture) with the magnification filter; above it with the
    /// minification filter and, where the sampler uses mipmaps, linearly between the two
    /// levels around `lod` (trilinear filtering). Without mipmaps, or with a `lod` that is not
    /// finite, level 0.
    pub fn sample_lod(&self, coarser: &[MipLevel], uv: [f32; 2], lod: f32) -> [f32; 4] {
        if !lod.is_finite() || lod <= 0.0 {
            return self.sample(uv);
        }
        let level = |l: usize| match l.min(coarser.len()) {
            0 => sample_grid(
                (self.width, self.height, &self.texels),
                &self.sampler,
                self.sampler.min,
                uv,
            ),
            l => {
                let m = &coarser[l - 1];
                sample_grid(
                    (m.width, m.height, &m.texels),
                    &self.sampler,
                    self.sampler.min,
                    uv,
                )
            }
        };
        if !self.sampler.mipmaps {
            return level(0);
        }
        let lod = lod.min(coarser.len() as f32);
        let l0 = lod.floor();
        let (a, b, t) = (level(l0 as usize), level(l0 as usize + 1), lod - l0);
        std::array::from_fn(|k| a[k] + (b[k] - a[k]) * t)
    }

    /// The texture over footprint `f`, as a GPU's anisotropic filter reads it (Direct3D
    /// 11.3's model, §7.18.11): with the axes' lengths in texels `P_max` and `P_min` and their
    /// ratio clamped to [`MAX_ANISOTROPY`], `r = min(P_max / P_min, 16)`, `⌈r⌉` trilinear
    /// probes ([`sample_lod`](Self::sample_lod)) at level `log₂(P_max / r)`, spaced evenly
    /// along the longer axis, averaged. The level moves smoothly with the ratio (a footprint
    /// barely off round reads nearly the round one's level, not one level finer, as
    /// `EXT_texture_filter_anisotropic`'s `⌈r⌉` in the level would make it). A sampler that
    /// does not [allow anisotropy](Sampler::allows_anisotropy) takes one probe at
    /// `log₂ P_max`, as the GPU's isotropic filter does.
    pub fn sample_footprint(&self, coarser: &[MipLevel], f: &Footprint) -> [f32; 4] {
        let (w, h) = (self.width.max(1) as f32, self.height.max(1) as f32);
        let texels = |a: [f32; 2]| (a[0] * w).hypot(a[1] * h);
        let (la, lb) = (texels(f.axis_a), texels(f.axis_b));
        let (major, p_max, p_min) = if la >= lb {
            (f.axis_a, la, lb)
        } else {
            (f.axis_b, lb, la)
        };
        if !(p_max > 0.0 && p_max.is_finite()) {
            return self.sample(f.uv);
        }
        let ratio = if self.sampler.allows_anisotropy() {
            // A zero minor axis (a footprint seen edge-on) takes the most probes.
            p_max / p_min.max(p_max / MAX_ANISOTROPY as f32)
        } else {
            1.0
        };
        let probes = (ratio.ceil() as u32).clamp(1, MAX_ANISOTROPY);
        let lod = (p_max / ratio).log2();
        if probes == 1 {
            return self.sample_lod(coarser, f.uv, lod);
        }
        let mut sum = [0.0f32; 4];
        for i in 0..probes {
            let t = (i as f32 + 0.5) / probes as f32 - 0.5;
            let uv = [f.uv[0] + major[0] * t, f.uv[1] + major[1] * t];
            let probe = self.sample_lod(coarser, uv, lod);
            for (s, p) in sum.iter_mut().zip(probe) {
                *s += p;
            }
        }
        sum.map(|s| s / probes as f32)
    }
}

/// A bilinear (or, with a nearest `filter`, nearest) sample of a `width × height` grid of
/// texels at `uv`, with `sampler`'s wrap modes; transparent black for an empty grid.
fn sample_grid(
    (width, height, texels): (u32, u32, &[[f32; 4]]),
    sampler: &Sampler,
    filter: Filter,
    uv: [f32; 2],
) -> [f32; 4] {
    if width == 0 || height == 0 || texels.len() < (width * height) as usize {
        return [0.0; 4];
    }
    let (w, h) = (width as i64, height as i64);
    let x = uv[0] * width as f32 - 0.5;
    let y = uv[1] * height as f32 - 0.5;
    if !x.is_finite() || !y.is_finite() {
        return [0.0; 4];
    }
    let at = |xi: i64, yi: i64| {
        let xi = wrap(xi, w, sampler.wrap_u);
        let yi = wrap(yi, h, sampler.wrap_v);
        texels[(yi * w + xi) as usize]
    };
    if filter == Filter::Nearest {
        return at(x.round() as i64, y.round() as i64);
    }
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let (x0, y0) = (x0 as i64, y0 as i64);
    let (a, b, c, d) = (
        at(x0, y0),
        at(x0 + 1, y0),
        at(x0, y0 + 1),
        at(x0 + 1, y0 + 1),
    );
    std::array::from_fn(|k| {
        let top = a[k] + (b[k] - a[k]) * fx;
        let bottom = c[k] + (d[k] - c[k]) * fx;
        top + (bottom - top) * fy
    })
}

/// Texel index `i` of `n` under `mode`.
fn wrap(i: i64, n: i64, mode: Wrap) -> i64 {
    match mode {
        Wrap::Repeat => i.rem_euclid(n),
        Wrap::ClampToEdge => i.clamp(0, n - 1),
        Wrap::MirroredRepeat => {
            let period = i.rem_euclid(2 * n);
            if period < n {
                period
            } else {
                2 * n - 1 - period
            }
        }
    }
}

impl UvTransform {
    /// `uv` scaled, rotated and offset, as `KHR_texture_transform` orders it.
    pub fn apply(&self, uv: [f32; 2]) -> [f32; 2] {
        let [x, y] = self.apply_linear(uv);
        [x + self.offset[0], y + self.offset[1]]
    }

    /// The transform's linear part (scale, then rotation) applied to a difference of
    /// coordinates `v`, such as a footprint's axis.
    pub fn apply_linear(&self, v: [f32; 2]) -> [f32; 2] {
        let (s, c) = self.rotation.sin_cos();
        let (x, y) = (v[0] * self.scale[0], v[1] * self.scale[1]);
        [c * x + s * y, -s * x + c * y]
    }
}

/// `KHR_texture_transform`: the UVs are scaled, then rotated (radians, counter-clockwise),
/// then offset.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UvTransform {
    /// Added last.
    pub offset: [f32; 2],
    /// Radians.
    pub rotation: f32,
    /// Applied first.
    pub scale: [f32; 2],
}

impl Default for UvTransform {
    fn default() -> Self {
        Self {
            offset: [0.0; 2],
            rotation: 0.0,
            scale: [1.0; 2],
        }
    }
}

/// One texture a material reads: which texture, through which UV set and transform.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TextureSlot {
    /// The texture.
    pub texture: Handle<Texture>,
    /// The mesh's UV set (radiant meshes have one: set 0).
    pub uv_set: u32,
    /// The UV transform.
    pub transform: UvTransform,
}

/// The textures a material may read, by what they mean (glTF's set), with the two factors
/// glTF gives its normal and occlusion maps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MaterialMaps {
    /// Base colour (sRGB-encoded, stored linear): multiplies `kd`.
    pub base_color: Option<TextureSlot>,
    /// Metallic (blue) and roughness (green), linear.
    pub metallic_roughness: Option<TextureSlot>,
    /// Tangent-space normals, linear.
    pub normal: Option<TextureSlot>,
    /// Ambient occlusion (red), linear.
    pub occlusion: Option<TextureSlot>,
    /// Emission (sRGB-encoded, stored linear): multiplies `emission`.
    pub emissive: Option<TextureSlot>,
    /// glTF's `normalTexture.scale`: the tangent-space normal's x and y are multiplied by it
    /// (1 by default).
    pub normal_scale: f32,
    /// glTF's `occlusionTexture.strength`: the ambient light is scaled by
    /// `1 + strength · (occlusion − 1)` (1 by default).
    pub occlusion_strength: f32,
}

impl Default for MaterialMaps {
    fn default() -> Self {
        Self {
            base_color: None,
            metallic_roughness: None,
            normal: None,
            occlusion: None,
            emissive: None,
            normal_scale: 1.0,
            occlusion_strength: 1.0,
        }
    }
}

impl MaterialMaps {
    /// Every slot that holds a texture.
    pub fn slots(&self) -> impl Iterator<Item = &TextureSlot> {
        [
            &self.base_color,
            &self.metallic_roughness,
            &self.normal,
            &self.occlusion,
            &self.emissive,
        ]
        .into_iter()
        .flatten()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Level-of-detail sampling: level 0 at or below 0, the chain's levels at whole numbers,
    /// linear between them, the coarsest beyond it; level 0 alone without mipmaps.
    #[test]
    fn sample_lod_walks_the_mip_chain() {
        let mut t = texture(4, 4, |x, y| ((x + 2 * y) % 3) as f32 / 2.0);
        t.sampler.mipmaps = true;
        let coarser: Vec<MipLevel> = t.mip_chain().into_iter().skip(1).collect();
        let uv = [0.3, 0.6];
        assert_eq!(t.sample_lod(&coarser, uv, -1.0), t.sample(uv));
        assert_eq!(t.sample_lod(&coarser, uv, f32::NAN), t.sample(uv));
        let mean = t.texels.iter().map(|p| p[0]).sum::<f32>() / 16.0;
        assert!((t.sample_lod(&coarser, uv, 2.0)[0] - mean).abs() < 1e-6);
        assert!((t.sample_lod(&coarser, uv, 9.0)[0] - mean).abs() < 1e-6);
        let (l1, l2) = (t.sample_lod(&coarser, uv, 1.0)[0], mean);
        let half = t.sample_lod(&coarser, uv, 1.5)[0];
        assert!(
            (half - 0.5 * (l1 + l2)).abs() < 1e-6,
            "{half} vs {l1}, {l2}"
        );
        t.sampler.mipmaps = false;
        let level0 = sample_grid((4, 4, &t.texels), &t.sampler, t.sampler.min, uv);
        assert_eq!(t.sample_lod(&coarser, uv, 3.0), level0);
    }

    /// A footprint long along u over horizontal stripes (4 texels on, 4 off, along v): the
    /// anisotropic lookup keeps the stripe it sits on, where one isotropic probe as wide as
    /// the footprint's long axis averages the stripes away, as a GPU's filters do.
    #[test]
    fn anisotropic_lookups_probe_along_the_long_axis() {
        let mut t = texture(64, 64, |_, y| if (y / 4) % 2 == 0 { 1.0 } else { 0.0 });
        t.sampler.mipmaps = true;
        let coarser: Vec<MipLevel> = t.mip_chain().into_iter().skip(1).collect();
        // The centre of an "on" stripe (rows 8–11); the long axis 32 texels, the short one 2.
        let uv = [0.5, 10.0 / 64.0];
        for (along, across) in [
            ([0.5, 0.0], [0.0, 2.0 / 64.0]),
            ([0.0, 2.0 / 64.0], [-0.5, 0.0]),
        ] {
            let f = Footprint {
                uv,
                axis_a: along,
                axis_b: across,
            };
            let aniso = t.sample_footprint(&coarser, &f)[0];
            // 16 probes at level log2(32 / 16) = 1, where the stripes are 2 texels wide.
            assert!(aniso > 0.9, "anisotropic {aniso}");
            // The isotropic probe at level 5 (2 × 2 texels) is the stripes' mean.
            let iso = t.sample_lod(&coarser, uv, 5.0)[0];
            assert!((iso - 0.5).abs() < 0.05, "isotropic {iso}");
            // A sampler that does not allow anisotropy takes that one probe.
            let mut nearest = t.clone();
            nearest.sampler.min = Filter::Nearest;
            assert_eq!(
                nearest.sample_footprint(&coarser, &f),
                nearest.sample_lod(&coarser, uv, 5.0)
            );
        }
        // A round footprint is one trilinear probe at its width's level.
        let round = Footprint {
            uv,
            axis_a: [8.0 / 64.0, 0.0],
            axis_b: [0.0, 8.0 / 64.0],
        };
        let probe = t.sample_lod(&coarser, uv, 3.0);
        let got = t.sample_footprint(&coarser, &round);
        assert!(
            (0..4).all(|k| (got[k] - probe[k]).abs() < 1e-5),
            "{got:?} {probe:?}"
        );
        // No footprint reads level 0; an edge-on one takes the most probes and stays finite.
        assert_eq!(
            t.sample_footprint(&coarser, &Footprint::point(uv)),
            t.sample(uv)
        );
        let edge_on = Footprint {
            uv,
            axis_a: [4.0, 0.0],
            axis_b: [0.0, 0.0],
        };
        assert!(
            t.sample_footprint(&coarser, &edge_on)
                .iter()
                .all(|v| v.is_finite())
        );
        let nan = Footprint {
            uv,
            axis_a: [f32::NAN, 0.0],
            axis_b: [0.0, 0.0],
        };
        assert_eq!(t.sample_footprint(&coarser, &nan), t.sample(uv));
    }

    #[test]
    fn the_linear_part_of_a_uv_transform_leaves_out_the_offset() {
        let t = UvTransform {
            offset: [0.3, -0.2],
            rotation: 0.7,
            scale: [2.0, 0.5],
        };
        let (a, b) = ([0.1, 0.4], [0.6, -0.3]);
        let (ta, tb, d) = (
            t.apply(a),
            t.apply(b),
            t.apply_linear([b[0] - a[0], b[1] - a[1]]),
        );
        assert!((tb[0] - ta[0] - d[0]).abs() < 1e-6 && (tb[1] - ta[1] - d[1]).abs() < 1e-6);
    }

    fn texture(width: u32, height: u32, f: impl Fn(u32, u32) -> f32) -> Texture {
        Texture {
            width,
            height,
            texels: (0..width * height)
                .map(|i| {
                    let v = f(i % width, i / width);
                    [v, 1.0 - v, 0.5 * v, 1.0]
                })
                .collect(),
            color_space: ColorSpace::Linear,
            sampler: Sampler::default(),
        }
    }

    /// Every level of a non-power-of-two chain is the box filter of level 0 over the texel's
    /// footprint, computed here by brute force.
    #[test]
    fn mip_levels_are_box_filters_of_level_0() {
        for (w, h) in [(8, 8), (13, 7), (1, 5), (6, 9)] {
            let t = texture(w, h, |x, y| ((x * 7 + y * 13) % 11) as f32 / 10.0);
            let chain = t.mip_chain();
            assert_eq!(chain.len() as u32, t.mip_count());
            assert_eq!(
                (chain.last().unwrap().width, chain.last().unwrap().height),
                (1, 1)
            );
            for level in &chain {
                let (sx, sy) = (
                    w as f64 / level.width as f64,
                    h as f64 / level.height as f64,
                );
                for ly in 0..level.height {
                    for lx in 0..level.width {
                        let mut acc = 0.0f64;
                        // 64 × 64 points over the footprint, each in a level-0 texel.
                        for j in 0..64 {
                            for i in 0..64 {
                                let x = (lx as f64 + (i as f64 + 0.5) / 64.0) * sx;
                                let y = (ly as f64 + (j as f64 + 0.5) / 64.0) * sy;
                                acc += t.texel(x as u32, y as u32)[0] as f64;
                            }
                        }
                        let want = acc / 4096.0;
                        let got = level.texels[(ly * level.width + lx) as usize][0] as f64;
                        // The sampled brute force is exact to 1/64 of a texel's share.
                        assert!(
                            (got - want).abs() < 0.02,
                            "{w}x{h} level {}x{} texel ({lx}, {ly}): {got} vs {want}",
                            level.width,
                            level.height
                        );
                    }
                }
            }
            // The last level is the mean of the whole image.
            let mean = t.mean()[0];
            assert!((chain.last().unwrap().texels[0][0] - mean).abs() < 1e-5);
        }
    }

    #[test]
    fn bilinear_sampling_wraps_as_the_sampler_says() {
        let mut t = texture(2, 2, |x, y| (x + 2 * y) as f32 / 3.0);
        // Texel centres return their texel; half-way between two, their mean.
        assert_eq!(t.sample([0.25, 0.25])[0], 0.0);
        assert_eq!(t.sample([0.75, 0.75])[0], 1.0);
        assert!((t.sample([0.5, 0.25])[0] - 1.0 / 6.0).abs() < 1e-6);
        // Repeat: u = 1.25 is u = 0.25.
        assert_eq!(t.sample([1.25, 0.25]), t.sample([0.25, 0.25]));
        // At u = 0, repeat blends the first column with the last; clamping does not.
        assert!((t.sample([0.0, 0.25])[0] - 1.0 / 6.0).abs() < 1e-6);
        t.sampler.wrap_u = Wrap::ClampToEdge;
        assert_eq!(t.sample([0.0, 0.25])[0], 0.0);
        assert_eq!(t.sample([-3.0, 0.25])[0], 0.0);
        t.sampler.wrap_u = Wrap::MirroredRepeat;
        assert_eq!(t.sample([-0.25, 0.25]), t.sample([0.25, 0.25]));
        assert_eq!(t.sample([1.25, 0.25]), t.sample([0.75, 0.25]));
        t.sampler.mag = Filter::Nearest;
        assert_eq!(t.sample([0.45, 0.3])[0], 0.0);
        assert_eq!(t.sample([f32::NAN, 0.3]), [0.0; 4]);
    }

    #[test]
    fn uv_transforms_scale_then_rotate_then_offset() {
        let t = UvTransform {
            offset: [0.5, 0.0],
            rotation: std::f32::consts::FRAC_PI_2,
            scale: [2.0, 1.0],
        };
        // (1, 0) scaled to (2, 0); rotated by +90° as KHR_texture_transform's matrix does
        // (x' = cos·x + sin·y, y' = −sin·x + cos·y) to (0, −2); offset to (0.5, −2).
        let [u, v] = t.apply([1.0, 0.0]);
        assert!((u - 0.5).abs() < 1e-6 && (v + 2.0).abs() < 1e-6, "{u} {v}");
        assert_eq!(UvTransform::default().apply([0.3, 0.7]), [0.3, 0.7]);
    }

    #[test]
    fn texels_clamp_and_the_mean_averages() {
        let t = Texture {
            width: 2,
            height: 1,
            texels: vec![[0.0, 0.5, 1.0, 1.0], [1.0, 0.5, 0.0, 1.0]],
            color_space: ColorSpace::Linear,
            sampler: Sampler::default(),
        };
        assert_eq!(t.texel(5, 9), [1.0, 0.5, 0.0, 1.0]);
        assert_eq!(t.mean(), [0.5, 0.5, 0.5, 1.0]);
        let empty = Texture {
            width: 0,
            height: 0,
            texels: Vec::new(),
            ..t
        };
        assert_eq!((empty.texel(0, 0), empty.mean()), ([0.0; 4], [0.0; 4]));
    }
}
