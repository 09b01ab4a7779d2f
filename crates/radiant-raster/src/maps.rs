//! Textures on the GPU: each texture uploaded once with its full mip chain (made on the CPU
//! in linear light), one sampler per glTF sampler (trilinear, and anisotropic where the
//! adapter can), and one bind group per set of map slots (base colour, metallic-roughness,
//! normal, occlusion, emissive), shared by every material that names the same textures,
//! transforms and factors.
//!
//! A missing map binds a white 1×1 texture with the identity transform (white multiplies
//! nothing away), so every pass samples unconditionally and an untextured material renders as
//! before.

use std::collections::HashMap;

use radiant_scene::{
    ColorSpace, Filter, Handle, MAX_ANISOTROPY, Material, RenderAssets, Sampler, Texture,
    TextureSlot, Wrap,
};

use crate::stats::Uploads;

/// The most texels a side may have: wgpu's default limit for 2D textures.
const MAX_SIDE: u32 = 8192;

/// One map of a draw's group 1: a texture and its transform.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub(crate) struct SlotKey {
    texture: Handle<Texture>,
    /// The transform's offset, rotation and scale, by their bits.
    transform: [u32; 5],
    /// The mesh's UV set it reads, 0 or 1.
    uv_set: u32,
}

impl SlotKey {
    /// A slot on one of the mesh's two UV sets (a slot on a later set is not applied).
    fn of(slot: Option<TextureSlot>) -> Option<Self> {
        let slot = slot.filter(|s| s.uv_set <= 1)?;
        let t = slot.transform;
        Some(SlotKey {
            texture: slot.texture,
            transform: [
                t.offset[0].to_bits(),
                t.offset[1].to_bits(),
                t.rotation.to_bits(),
                t.scale[0].to_bits(),
                t.scale[1].to_bits(),
            ],
            uv_set: slot.uv_set,
        })
    }

    /// The transform as the two rows `Maps` holds in `frame.wgsl`, the UV set in the first
    /// row's w.
    fn rows(&self) -> [f32; 8] {
        let [ox, oy, r, sx, sy] = self.transform.map(f32::from_bits);
        let (s, c) = r.sin_cos();
        // uv' = R·S·uv + offset with R = [[c, s], [−s, c]] (UvTransform::apply).
        [
            c * sx,
            s * sy,
            ox,
            self.uv_set as f32,
            -s * sx,
            c * sy,
            oy,
            0.0,
        ]
    }
}

/// `f32` words of the `Maps` uniform: two `vec4` rows for each of the five maps, then the
/// factors (`vec4`).
pub(crate) const UNIFORM_WORDS: usize = 8 * SLOTS + 4;

/// How many maps a draw binds.
const SLOTS: usize = 5;

/// What a draw's group 1 holds: its material's maps, in the order of `Maps` in `frame.wgsl`
/// (base colour, metallic-roughness, normal, occlusion, emissive), and the normal map's scale
/// and occlusion map's strength by their bits.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub(crate) struct MapsKey {
    slots: [Option<SlotKey>; SLOTS],
    factors: [u32; 2],
}

/// Where each slot's texture and sampler are bound in group 1.
const BINDINGS: [(u32, u32); SLOTS] = [(1, 2), (3, 4), (7, 8), (9, 10), (5, 6)];

impl MapsKey {
    /// The key of a material's maps, if it has any the passes sample.
    pub(crate) fn of(material: &Material) -> Option<Self> {
        let m = &material.maps;
        let slots = [
            m.base_color,
            m.metallic_roughness,
            m.normal,
            m.occlusion,
            m.emissive,
        ]
        .map(SlotKey::of);
        let key = MapsKey {
            slots,
            factors: [m.normal_scale.to_bits(), m.occlusion_strength.to_bits()],
        };
        key.slots.iter().any(Option::is_some).then_some(key)
    }

    /// The textures it names.
    pub(crate) fn textures(&self) -> impl Iterator<Item = Handle<Texture>> {
        self.slots.into_iter().flatten().map(|s| s.texture)
    }

    /// The uniform `Maps` in `frame.wgsl`: each slot's two rows, the identity where absent,
    /// with its magnification code ([`magnification_code`]) in the second row's w, then the
    /// factors.
    fn uniform(&self, codes: [f32; SLOTS]) -> [f32; UNIFORM_WORDS] {
        let mut u = [0.0; UNIFORM_WORDS];
        for (i, s) in self.slots.into_iter().enumerate() {
            u[8 * i..8 * i + 8].copy_from_slice(&s.map_or(IDENTITY, |s| s.rows()));
            u[8 * i + 7] = codes[i];
        }
        let [scale, strength] = self.factors.map(f32::from_bits);
        let has_normal_map = if self.slots[2].is_some() { 1.0 } else { 0.0 };
        u[8 * SLOTS..].copy_from_slice(&[scale, strength, has_normal_map, 0.0]);
        u
    }
}

/// The uniform of a draw without maps.
fn default_uniform() -> [f32; UNIFORM_WORDS] {
    let mut u = [0.0; UNIFORM_WORDS];
    for i in 0..SLOTS {
        u[8 * i..8 * i + 8].copy_from_slice(&IDENTITY);
    }
    u[8 * SLOTS..].copy_from_slice(&[1.0, 1.0, 0.0, 0.0]);
    u
}

struct GpuTexture {
    generation: u64,
    view: wgpu::TextureView,
    sampler: Sampler,
}

/// The textures, samplers and bind groups of the frame's materials.
pub(crate) struct MapsCache {
    textures: HashMap<Handle<Texture>, GpuTexture>,
    samplers: HashMap<Sampler, wgpu::Sampler>,
    /// Per key, its textures' generations when the group was made, and the group.
    groups: HashMap<MapsKey, (Vec<u64>, wgpu::BindGroup)>,
    default_group: wgpu::BindGroup,
    /// The white 1×1 texture that stands in for a missing map.
    white: wgpu::TextureView,
    /// [`MAX_ANISOTROPY`] where the adapter filters anisotropically, else 1.
    anisotropy: u16,
}

impl MapsCache {
    pub(crate) fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        layout: &wgpu::BindGroupLayout,
        anisotropic: bool,
    ) -> Self {
        let white = Texture {
            width: 1,
            height: 1,
            texels: vec![[1.0; 4]],
            color_space: ColorSpace::Linear,
            sampler: Sampler::default(),
        };
        let (white, _) = upload(device, queue, &white);
        let anisotropy = if anisotropic {
            MAX_ANISOTROPY as u16
        } else {
            1
        };
        let sampler = make_sampler(device, Sampler::default(), anisotropy);
        let default_group = bind_group(
            (device, queue),
            layout,
            [(&white, &sampler); SLOTS],
            &default_uniform(),
        );
        Self {
            textures: HashMap::new(),
            samplers: HashMap::from([(Sampler::default(), sampler)]),
            groups: HashMap::new(),
            default_group,
            white,
            anisotropy,
        }
    }

    /// Uploads the textures `keys` name that are new or changed (counting them in `uploads`),
    /// and makes the groups that are new or whose textures changed.
    pub(crate) fn prepare(
        &mut self,
        (device, queue): (&wgpu::Device, &wgpu::Queue),
        layout: &wgpu::BindGroupLayout,
        assets: &impl RenderAssets,
        keys: impl Iterator<Item = MapsKey>,
        uploads: &mut Uploads,
    ) {
        let textures = assets.textures();
        self.textures.retain(|h, _| textures.contains(*h));
        let keys: std::collections::BTreeSet<MapsKey> = keys.collect();
        for key in keys {
            for handle in key.textures() {
                let Some(texture) = textures.get(handle) else {
                    continue;
                };
                let generation = textures.generation(handle).unwrap_or(0);
                if self
                    .textures
                    .get(&handle)
                    .is_none_or(|t| t.generation != generation)
                {
                    let start = std::time::Instant::now();
                    let (view, bytes) = upload(device, queue, texture);
                    uploads.texture_time += start.elapsed();
                    uploads.texture_bytes += bytes;
                    uploads.textures += 1;
                    self.textures.insert(
                        handle,
                        GpuTexture {
                            generation,
                            view,
                            sampler: texture.sampler,
                        },
                    );
                }
            }
            // The group follows its textures' generations.
            let generations: Vec<u64> = key
                .textures()
                .map(|h| self.textures.get(&h).map_or(0, |t| t.generation))
                .collect();
            if self.groups.get(&key).is_none_or(|(g, _)| *g != generations) {
                let slot = |s: Option<SlotKey>| match s.and_then(|s| self.textures.get(&s.texture))
                {
                    Some(t) => (t.view.clone(), t.sampler),
                    None => (self.white.clone(), Sampler::default()),
                };
                let views = key.slots.map(slot);
                let samplers = views
                    .each_ref()
                    .map(|(_, s)| self.sampler(device, *s).clone());
                let codes = views
                    .each_ref()
                    .map(|(_, s)| magnification_code(*s, self.anisotropy));
                let group = bind_group(
                    (device, queue),
                    layout,
                    std::array::from_fn(|i| (&views[i].0, &samplers[i])),
                    &key.uniform(codes),
                );
                self.groups.insert(key, (generations, group));
            }
        }
        self.groups
            .retain(|k, _| k.textures().all(|h| textures.contains(h)));
    }

    /// The bind group for a draw: its texture's, or the default one.
    pub(crate) fn group(&self, key: Option<MapsKey>) -> &wgpu::BindGroup {
        key.and_then(|k| self.groups.get(&k))
            .map_or(&self.default_group, |(_, g)| g)
    }

    fn sampler(&mut self, device: &wgpu::Device, s: Sampler) -> &wgpu::Sampler {
        let anisotropy = self.anisotropy;
        self.samplers
            .entry(s)
            .or_insert_with(|| make_sampler(device, s, anisotropy))
    }
}

/// How `sample_map` in `frame.wgsl` reads a map magnified: 0 through the sampler, where the
/// sampler is not anisotropic; otherwise `1 + wrap_u + 3 wrap_v` (0 repeat, 1 clamp, 2
/// mirrored repeat), for the bilinear filter it computes itself, since some drivers (llvmpipe)
/// filter a magnified texture elliptically under anisotropy.
fn magnification_code(s: Sampler, anisotropy: u16) -> f32 {
    if !anisotropic(s, anisotropy) {
        return 0.0;
    }
    let wrap = |w: Wrap| match w {
        Wrap::Repeat => 0.0,
        Wrap::ClampToEdge => 1.0,
        Wrap::MirroredRepeat => 2.0,
    };
    1.0 + wrap(s.wrap_u) + 3.0 * wrap(s.wrap_v)
}

/// Whether `s` is made anisotropic: the adapter filters so and the sampler
/// [allows it](Sampler::allows_anisotropy), as the tracers' lookups decide.
fn anisotropic(s: Sampler, anisotropy: u16) -> bool {
    anisotropy > 1 && s.allows_anisotropy()
}

/// The wgpu sampler for a glTF sampler: its wraps and filters, linear between mip levels where
/// it asks for mipmaps, and `anisotropy` where every filter is linear (wgpu's rule).
fn make_sampler(device: &wgpu::Device, s: Sampler, anisotropy: u16) -> wgpu::Sampler {
    let mode = |w: Wrap| match w {
        Wrap::Repeat => wgpu::AddressMode::Repeat,
        Wrap::ClampToEdge => wgpu::AddressMode::ClampToEdge,
        Wrap::MirroredRepeat => wgpu::AddressMode::MirrorRepeat,
    };
    let filter = |f: Filter| match f {
        Filter::Nearest => wgpu::FilterMode::Nearest,
        Filter::Linear => wgpu::FilterMode::Linear,
    };
    let mip = if s.mipmaps {
        wgpu::MipmapFilterMode::Linear
    } else {
        wgpu::MipmapFilterMode::Nearest
    };

    device.create_sampler(&wgpu::SamplerDescriptor {
        label: Some("radiant texture sampler"),
        address_mode_u: mode(s.wrap_u),
        address_mode_v: mode(s.wrap_v),
        address_mode_w: wgpu::AddressMode::Repeat,
        mag_filter: filter(s.mag),
        min_filter: filter(s.min),
        mipmap_filter: mip,
        lod_min_clamp: 0.0,
        // Without mipmaps the sampler reads level 0 only.
        lod_max_clamp: if s.mipmaps { 32.0 } else { 0.0 },
        compare: None,
        anisotropy_clamp: if anisotropic(s, anisotropy) {
            anisotropy
        } else {
            1
        },
        border_color: None,
    })
}

const IDENTITY: [f32; 8] = [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0];

fn bind_group(
    (device, queue): (&wgpu::Device, &wgpu::Queue),
    layout: &wgpu::BindGroupLayout,
    maps: [(&wgpu::TextureView, &wgpu::Sampler); SLOTS],
    uniform_words: &[f32],
) -> wgpu::BindGroup {
    let uniform = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("radiant maps uniform"),
        size: (uniform_words.len() * 4) as u64,
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    queue.write_buffer(&uniform, 0, bytemuck::cast_slice(uniform_words));
    let mut entries = vec![wgpu::BindGroupEntry {
        binding: 0,
        resource: uniform.as_entire_binding(),
    }];
    for ((view, sampler), (texture_binding, sampler_binding)) in maps.into_iter().zip(BINDINGS) {
        entries.push(wgpu::BindGroupEntry {
            binding: texture_binding,
            resource: wgpu::BindingResource::TextureView(view),
        });
        entries.push(wgpu::BindGroupEntry {
            binding: sampler_binding,
            resource: wgpu::BindingResource::Sampler(sampler),
        });
    }
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("radiant maps"),
        layout,
        entries: &entries,
    })
}

/// `texture` with its full mip chain, in 8 bits per channel: sRGB-encoded for an sRGB
/// texture (the sampler decodes it to linear before filtering), linear otherwise. Textures
/// larger than 8192 texels a side are box-filtered down to fit first. Returns the view and
/// the bytes uploaded.
fn upload(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    texture: &Texture,
) -> (wgpu::TextureView, u64) {
    let mut chain = texture.mip_chain();
    while chain[0].width > MAX_SIDE || chain[0].height > MAX_SIDE {
        chain.remove(0);
    }
    let srgb = texture.color_space == ColorSpace::Srgb;
    let format = if srgb {
        wgpu::TextureFormat::Rgba8UnormSrgb
    } else {
        wgpu::TextureFormat::Rgba8Unorm
    };
    let levels: Vec<Level> = chain
        .iter()
        .map(|mip| {
            let data = mip
                .texels
                .iter()
                .flat_map(|t| {
                    let colour = |v: f32| if srgb { encode_srgb(v) } else { unorm8(v) };
                    [colour(t[0]), colour(t[1]), colour(t[2]), unorm8(t[3])]
                })
                .collect();
            (mip.width, mip.height, data)
        })
        .collect();
    upload_levels(device, queue, "radiant texture", (format, 4), &levels)
}

/// One mip level's size and bytes, for [`upload_levels`].
pub(crate) type Level = (u32, u32, Vec<u8>);

/// A 2-D texture of `format` (`texel_bytes` a texel) whose mip chain is `levels` (level 0
/// first, each half the one before), written; its view and the bytes written.
pub(crate) fn upload_levels(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    label: &str,
    (format, texel_bytes): (wgpu::TextureFormat, u32),
    levels: &[Level],
) -> (wgpu::TextureView, u64) {
    let gpu = device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width: levels[0].0,
            height: levels[0].1,
            depth_or_array_layers: 1,
        },
        mip_level_count: levels.len() as u32,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    let mut bytes = 0;
    for (level, (width, height, data)) in levels.iter().enumerate() {
        queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture: &gpu,
                mip_level: level as u32,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            data,
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(texel_bytes * width),
                rows_per_image: Some(*height),
            },
            wgpu::Extent3d {
                width: *width,
                height: *height,
                depth_or_array_layers: 1,
            },
        );
        bytes += data.len() as u64;
    }
    (
        gpu.create_view(&wgpu::TextureViewDescriptor::default()),
        bytes,
    )
}

fn unorm8(v: f32) -> u8 {
    (v.clamp(0.0, 1.0) * 255.0).round() as u8
}

/// Linear to 8-bit sRGB (IEC 61966-2-1), rounded to the nearest code: the code is the number
/// of midpoints between codes that lie below `v`, found by binary search in a table of the
/// 255 midpoints (decoded to linear once), which is exact and avoids a `powf` per channel.
/// The midpoints are decoded in f64 (the transfer function of `radiant_scene::srgb_to_linear`,
/// in double precision) so that a value at a midpoint rounds the same on every platform.
pub(crate) fn encode_srgb(v: f32) -> u8 {
    static MIDPOINTS: std::sync::OnceLock<[f32; 255]> = std::sync::OnceLock::new();
    let mids = MIDPOINTS.get_or_init(|| {
        std::array::from_fn(|k| {
            let s = (k as f64 + 0.5) / 255.0;
            let linear = if s <= 0.04045 {
                s / 12.92
            } else {
                ((s + 0.055) / 1.055).powf(2.4)
            };
            linear as f32
        })
    });
    if v.is_nan() {
        return 0;
    }
    mids.partition_point(|&m| m < v) as u8
}

#[cfg(test)]
mod tests {
    use super::*;
    use radiant_scene::UvTransform;

    #[test]
    fn the_uniform_rows_apply_the_uv_transform() {
        let t = UvTransform {
            offset: [0.25, -0.5],
            rotation: 0.7,
            scale: [2.0, 0.5],
        };
        let mut store = radiant_scene::Assets::new();
        let handle = store.insert(Texture {
            width: 1,
            height: 1,
            texels: vec![[1.0; 4]],
            color_space: ColorSpace::Linear,
            sampler: Sampler::default(),
        });
        let mut material = Material::default();
        material.maps.base_color = Some(TextureSlot {
            texture: handle,
            uv_set: 0,
            transform: t,
        });
        let key = MapsKey::of(&material).expect("a base-colour slot");
        let r = key.uniform([0.0; SLOTS]);
        let uv = [0.3f32, 0.8];
        let gpu = [
            r[0] * uv[0] + r[1] * uv[1] + r[2],
            r[4] * uv[0] + r[5] * uv[1] + r[6],
        ];
        let cpu = t.apply(uv);
        assert!((gpu[0] - cpu[0]).abs() < 1e-6 && (gpu[1] - cpu[1]).abs() < 1e-6);
    }

    #[test]
    fn only_anisotropic_samplers_get_a_magnification_code() {
        let linear = Sampler {
            wrap_u: Wrap::MirroredRepeat,
            wrap_v: Wrap::ClampToEdge,
            mag: Filter::Linear,
            min: Filter::Linear,
            mipmaps: true,
        };
        assert_eq!(magnification_code(linear, 16), 1.0 + 2.0 + 3.0);
        assert_eq!(
            magnification_code(linear, 1),
            0.0,
            "no anisotropy on the adapter"
        );
        let nearest = Sampler {
            mag: Filter::Nearest,
            ..linear
        };
        assert_eq!(
            magnification_code(nearest, 16),
            0.0,
            "not anisotropic: wgpu's rule"
        );
    }

    #[test]
    fn srgb_encoding_round_trips_8_bit_values() {
        for v in 0..=255u8 {
            let linear = radiant_scene::srgb_to_linear(v as f32 / 255.0);
            assert_eq!(encode_srgb(linear), v);
        }
    }
}
