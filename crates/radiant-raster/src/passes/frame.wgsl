// Shared by every raster pass, after radiant-shading's WGSL and before the pass's own file:
// the frame's bindings, the per-instance vertex input, and the light loop.

// Floats per mesh vertex in the first vertex stream (`GpuVertex`): position, then normal.
const VERTEX_WORDS: u32 = 6u;

// One mesh vertex (`GpuVertex`), as every pass reads it.
struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
}

// The second vertex stream (`GpuSurface`), for the passes that map textures: the UV and the
// tangent (handedness in w), zero where the mesh has none (a zero tangent makes
// rd_frame_from_normal_tangent fall back to the normal's own frame).
// And the vertex colour (COLOR_0, white where the mesh has none), which multiplies the base
// colour.
// And the second UV set (TEXCOORD_1, zero where the mesh has none). The passes carry both
// sets as one vec4 (set 0 in xy, set 1 in zw); each map's transform says which it reads.
struct SurfaceIn {
    @location(10) uv: vec2<f32>,
    @location(11) tangent: vec4<f32>,
    @location(12) color: vec4<f32>,
    @location(13) uv1: vec2<f32>,
}

// One per view (`FrameUniform`), bound at a dynamic offset.
struct Frame {
    view_proj: mat4x4<f32>,
    eye: vec3<f32>,
    light_count: u32,
    ambient: vec3<f32>,
    // 1 for an orthographic camera, whose view direction is `view_dir` everywhere.
    orthographic: u32,
    view_dir: vec3<f32>,
    pad: f32,
    // World from clip: the sky pass's view rays.
    inverse_view_proj: mat4x4<f32>,
    // The environment image: intensity, cos and sin of its turn about +Y, 1 if there is one.
    environment: vec4<f32>,
    // Its mean radiance times its intensity (rgb): the constant environment of unlit shading
    // and hair, which have no BRDF to filter it with.
    environment_mean: vec4<f32>,
}

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> lights: array<RdLight>;
@group(0) @binding(2) var<storage, read> materials: array<RdMaterial>;

// Shadow maps (`shadow.rs`, `ShadowUniform`): up to SHADOW_SLOTS shadowed lights, each with
// one layer, a square tile of the depth atlas (a spot light's perspective map), or six (a
// cube: +x, -x, +y, -y, +z, -z from the light), or a directional light's orthographic
// cascades (one per slice of the camera's view depth, nearest first).
const SHADOW_SLOTS: u32 = 4u;
const SHADOW_LAYERS: u32 = 24u;
struct ShadowUniform {
    // x: slots in use; y: a tile's size, texels; z: the PCF kernel's taps per side.
    count: vec4<u32>,
    // x: the normal offset, in texels at the receiver, at grazing light.
    params: vec4<f32>,
    // The camera's eye (xyz) and the share of a cascade blended into the next (w); its
    // forward direction (xyz). A cascade is chosen by the view depth along it.
    camera_eye: vec4<f32>,
    camera_forward: vec4<f32>,
    // Per slot, x: the light's index in `lights`; y: 0 for one map, 1 for a cube, 2 for
    // cascades; z: its first layer; w: its layer count.
    slots: array<vec4<u32>, 4>,
    // Per layer: clip from world, relative to `origins`.
    view_proj: array<mat4x4<f32>, 24>,
    // Per layer, x: a texel's world size (orthographic), or its size per unit of depth
    // (perspective); y: 1 if perspective; zw: a cascade's slice of view depths.
    texel: array<vec4<f32>, 24>,
    // Per layer: its tile in the atlas's UV, origin (xy) and size (zw).
    tiles: array<vec4<f32>, 24>,
    // Per layer: the point `view_proj` is relative to (xyz): it maps p − origin, so that a
    // map far from the world's origin keeps its precision.
    origins: array<vec4<f32>, 24>,
}
// The environment image prefiltered (radiant-shading's environment module, uploaded by
// environment.rs): the specular chain, level k for roughness k / (ENV_LEVELS - 1), and the
// irradiance over pi; equirectangular in the image's frame, read through a sampler that
// repeats in u and clamps in v. A 1x1 black map in a frame without an environment.
const ENV_LEVELS: u32 = 7u;
@group(0) @binding(7) var env_specular: texture_2d<f32>;
@group(0) @binding(8) var env_irradiance: texture_2d<f32>;
@group(0) @binding(9) var env_sampler: sampler;

@group(0) @binding(4) var<uniform> shadows: ShadowUniform;
@group(0) @binding(5) var shadow_maps: texture_depth_2d;
@group(0) @binding(6) var shadow_sampler: sampler_comparison;

// Whether the frame has shadow maps (`PipelineKey::shadowed`). Without, every lookup is
// compiled out: no slot is in use.
override SHADOWED: bool = true;

// The shadow slots in use: none in a pipeline made for frames without maps.
fn shadow_slot_count() -> u32 {
    if (!SHADOWED) {
        return 0u;
    }
    return min(shadows.count.x, SHADOW_SLOTS);
}

// The slot of light `light`, or SHADOW_SLOTS if it has no map.
fn shadow_slot(light: u32) -> u32 {
    for (var k = 0u; k < shadow_slot_count(); k++) {
        if (shadows.slots[k].x == light) {
            return k;
        }
    }
    return SHADOW_SLOTS;
}

// The cube face (0..6: +x, -x, +y, -y, +z, -z) that direction d from the light falls in.
fn cube_face(d: vec3<f32>) -> u32 {
    let a = abs(d);
    if (a.x >= a.y && a.x >= a.z) {
        return select(1u, 0u, d.x > 0.0);
    }
    if (a.y >= a.z) {
        return select(3u, 2u, d.y > 0.0);
    }
    return select(5u, 4u, d.z > 0.0);
}

// Ulps of f32 (2^-23 each) allowed for the rounding of a depth looked up in a map, per unit
// of the magnitudes it is computed from (see `depth_rounding`).
const DEPTH_ULPS: f32 = 16.0;

// A bound on the rounding of the map depth ndc.z = clip.z / clip.w of the point x (relative
// to the layer's origin, w = 1), computed by the receiver's fragment from its interpolated
// world position and by the caster's vertices by another route: DEPTH_ULPS ulps of the sums
// of the magnitudes of the terms of clip.z and clip.w, through the division. Without it a
// surface that faces the light squarely (no slope, so no slope-scaled bias, and no normal
// offset) compares its depth with its own, to within that rounding, and shadows itself
// wherever the rounding falls against it: a light 10⁻⁷ off straight down darkened a wedge
// of a large floor, where straight down (exact arithmetic) did not.
fn depth_rounding(m: mat4x4<f32>, x: vec4<f32>, clip: vec4<f32>) -> f32 {
    let ax = abs(x);
    let z = abs(m[0].z) * ax.x + abs(m[1].z) * ax.y + abs(m[2].z) * ax.z + abs(m[3].z);
    let w = abs(m[0].w) * ax.x + abs(m[1].w) * ax.y + abs(m[2].w) * ax.z + abs(m[3].w);
    let aw = max(abs(clip.w), 1e-30);
    return DEPTH_ULPS * 1.1920929e-7 * (z + abs(clip.z / aw) * w) / aw;
}

// How much of the light (towards it: l) reaches p (surface normal n) in one layer: the
// fraction of a PCF kernel of its map that sees p. The point is first moved along n by the
// normal offset, in texels of the map at p and growing with the light's slant (sin of its
// angle to n), so a surface does not shadow itself; the casters' slope-scaled depth bias
// does the rest.
// Outside the map (or in front of its near plane) p is lit; beyond its far plane (which only
// holds the casters) p is looked up at the far plane, in shadow of whatever is drawn there.
fn layer_visibility(layer: u32, p: vec3<f32>, n: vec3<f32>, l: vec3<f32>) -> f32 {
    let t = shadows.texel[layer];
    let origin = shadows.origins[layer].xyz;
    let at = shadows.view_proj[layer] * vec4<f32>(p - origin, 1.0);
    let texel = t.x * select(1.0, max(at.w, 0.0), t.y > 0.5);
    let c = clamp(abs(dot(n, l)), 0.0, 1.0);
    let q = p + n * (shadows.params.x * texel * sqrt(1.0 - c * c));
    let x = vec4<f32>(q - origin, 1.0);
    let clip = shadows.view_proj[layer] * x;
    if (clip.w <= 0.0) {
        return 1.0;
    }
    let ndc = clip.xyz / clip.w;
    if (abs(ndc.x) > 1.0 || abs(ndc.y) > 1.0 || ndc.z < 0.0) {
        return 1.0;
    }
    // Reversed or not, nearer the light is smaller here (`LessEqual`): the point is moved
    // towards the light by the rounding bound.
    let depth = min(ndc.z - depth_rounding(shadows.view_proj[layer], x, clip), 1.0);
    let uv = vec2<f32>(ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5);
    let step = 1.0 / f32(max(shadows.count.y, 1u));
    let tile = shadows.tiles[layer];
    // n × n bilinear taps one texel apart, centred on the point: a tent over n + 1 texels.
    let taps = max(shadows.count.z, 1u);
    let centre = 0.5 * f32(taps - 1u);
    var sum = 0.0;
    for (var j = 0u; j < taps; j++) {
        for (var i = 0u; i < taps; i++) {
            let o = vec2<f32>(f32(i) - centre, f32(j) - centre) * step;
            // Kept half a texel inside the tile, so no tap reads a neighbouring map.
            let t = clamp(uv + o, vec2<f32>(0.5 * step), vec2<f32>(1.0 - 0.5 * step));
            sum += textureSampleCompareLevel(shadow_maps, shadow_sampler, tile.xy + t * tile.zw, depth);
        }
    }
    return sum / f32(taps * taps);
}

// Which of slot k's cascades p falls in (by its view depth d), and how far into the blend
// band at the cascade's far end (0 before it, 1 at the end), where the next one takes over.
fn cascade_at(slot: vec4<u32>, d: f32) -> vec2<f32> {
    var c = slot.w - 1u;
    for (var i = 0u; i < slot.w; i++) {
        if (d <= shadows.texel[slot.z + i].w) {
            c = i;
            break;
        }
    }
    let range = shadows.texel[slot.z + c].zw;
    let start = range.y - shadows.camera_eye.w * (range.y - range.x);
    var blend = 0.0;
    if (c + 1u < slot.w && d > start) {
        blend = clamp((d - start) / max(range.y - start, 1e-12), 0.0, 1.0);
    }
    return vec2<f32>(f32(c), blend);
}

// How much of slot k's light reaches p (surface normal n): its cube face's, its cascade's
// (blended into the next at the seam), or its one map's visibility.
fn slot_visibility(k: u32, p: vec3<f32>, n: vec3<f32>) -> f32 {
    let slot = shadows.slots[k];
    let light = lights[slot.x];
    if (slot.y == 2u) {
        let d = dot(p - shadows.camera_eye.xyz, shadows.camera_forward.xyz);
        let at = cascade_at(slot, d);
        let c = slot.z + u32(at.x);
        let v = layer_visibility(c, p, n, -light.direction);
        if (at.y > 0.0) {
            return mix(v, layer_visibility(c + 1u, p, n, -light.direction), at.y);
        }
        return v;
    }
    var l = -light.direction;
    var layer = slot.z;
    if (light.kind != RD_LIGHT_DIRECTIONAL) {
        l = rd_normalize_or_zero(light.position - p);
    }
    if (slot.y == 1u) {
        layer += cube_face(p - light.position);
    }
    return layer_visibility(layer, p, n, l);
}

// How much of light i reaches p on a receiving surface (1 where the light has no map, or the
// surface receives no shadows).
fn light_visibility(i: u32, p: vec3<f32>, n: vec3<f32>, receives: bool) -> f32 {
    if (!receives) {
        return 1.0;
    }
    let k = shadow_slot(i);
    if (k >= SHADOW_SLOTS) {
        return 1.0;
    }
    return slot_visibility(k, p, n);
}
// Group 1: the draw's maps (base colour, metallic-roughness, normal, occlusion, emissive),
// their samplers and their KHR_texture_transforms (a white 1x1 texture and the identity for
// a missing map; a missing normal map is not sampled).
struct Maps {
    // uv' = (dot(r0.xy, uv) + r0.z, dot(r1.xy, uv) + r1.z), with uv the set r0.w names.
    base_r0: vec4<f32>,
    base_r1: vec4<f32>,
    mr_r0: vec4<f32>,
    mr_r1: vec4<f32>,
    normal_r0: vec4<f32>,
    normal_r1: vec4<f32>,
    occlusion_r0: vec4<f32>,
    occlusion_r1: vec4<f32>,
    emissive_r0: vec4<f32>,
    emissive_r1: vec4<f32>,
    // x: the normal map's scale; y: the occlusion map's strength; z: 1 if there is a normal
    // map.
    factors: vec4<f32>,
}
@group(1) @binding(0) var<uniform> maps: Maps;
@group(1) @binding(1) var base_color_texture: texture_2d<f32>;
@group(1) @binding(2) var base_color_sampler: sampler;
@group(1) @binding(3) var metallic_roughness_texture: texture_2d<f32>;
@group(1) @binding(4) var metallic_roughness_sampler: sampler;
@group(1) @binding(5) var emissive_texture: texture_2d<f32>;
@group(1) @binding(6) var emissive_sampler: sampler;
@group(1) @binding(7) var normal_texture: texture_2d<f32>;
@group(1) @binding(8) var normal_sampler: sampler;
@group(1) @binding(9) var occlusion_texture: texture_2d<f32>;
@group(1) @binding(10) var occlusion_sampler: sampler;
// A map at t: where its sampler is anisotropic (r1.w > 0) and the map is magnified (the
// footprint's longer axis at most a texel), the bilinear filter of level 0, computed here
// from four loads; otherwise the sampler's filter. Some drivers (llvmpipe) filter a
// magnified texture elliptically under anisotropy, where every other pass and the tracers
// filter bilinearly; GL cannot read one texture through two samplers, so the bilinear
// filter is made from loads, which need none. r1.w is 1 + wrap_u + 3 wrap_v (0 repeat,
// 1 clamp, 2 mirrored repeat) where the sampler is anisotropic, 0 otherwise. The loads run on
// llvmpipe whichever way the branch goes, so `wrapped` has no branches: with a loop and a
// switch, gltf_samples took over 12 minutes on llvmpipe's GL, 74 s without.
fn sample_map(tex: texture_2d<f32>, s: sampler, t: vec2<f32>, r1: vec4<f32>) -> vec4<f32> {
    let filtered = textureSample(tex, s, t);
    let size = vec2<f32>(textureDimensions(tex, 0));
    let major = max(length(dpdx(t) * size), length(dpdy(t) * size));
    if (r1.w < 0.5 || major > 1.0) {
        return filtered;
    }
    return bilinear_level0(tex, t, r1);
}

// A map at t from its finest level, for the per-vertex and per-face passes: bilinear from
// four loads where its sampler is anisotropic (r1.w > 0; lavapipe filters even an explicit
// level 0 elliptically under anisotropy), otherwise the sampler's filter at level 0.
fn sample_map_level0(tex: texture_2d<f32>, s: sampler, t: vec2<f32>, r1: vec4<f32>) -> vec4<f32> {
    return select(bilinear_level0(tex, t, r1), textureSampleLevel(tex, s, t, 0.0), r1.w < 0.5);
}

// The bilinear filter of level 0 at t, from four loads wrapped as r1.w says (see sample_map).
fn bilinear_level0(tex: texture_2d<f32>, t: vec2<f32>, r1: vec4<f32>) -> vec4<f32> {
    let size = vec2<f32>(textureDimensions(tex, 0));
    let code = u32(max(r1.w, 1.0) + 0.5) - 1u;
    let wraps = vec2<u32>(code % 3u, code / 3u);
    let p = t * size - 0.5;
    let base = floor(p);
    let f = p - base;
    let n = vec2<i32>(size);
    let i0 = vec2<i32>(base);
    let a = textureLoad(tex, wrapped(i0, n, wraps), 0);
    let b = textureLoad(tex, wrapped(i0 + vec2<i32>(1, 0), n, wraps), 0);
    let c = textureLoad(tex, wrapped(i0 + vec2<i32>(0, 1), n, wraps), 0);
    let d = textureLoad(tex, wrapped(i0 + vec2<i32>(1, 1), n, wraps), 0);
    return mix(mix(a, b, f.x), mix(c, d, f.x), f.y);
}

// Texel i of a texture n texels wide, by each axis's wrap (0 repeat, 1 clamp, 2 mirrored),
// without branches (llvmpipe runs every side of one).
fn wrapped(i: vec2<i32>, n: vec2<i32>, wraps: vec2<u32>) -> vec2<i32> {
    let m = max(n, vec2<i32>(1));
    let repeat = ((i % m) + m) % m;
    let clamped = clamp(i, vec2<i32>(0), m - 1);
    let period = ((i % (2 * m)) + 2 * m) % (2 * m);
    let mirrored = select(2 * m - 1 - period, period, period < m);
    return select(select(repeat, mirrored, wraps == vec2<u32>(2u)), clamped, wraps == vec2<u32>(1u));
}

// The shading normal n (unit) with the draw's normal map applied at uv, for the per-pixel
// pass; n itself without a normal map or a tangent.
fn normal_at(n: vec3<f32>, tangent: vec4<f32>, uv: vec4<f32>) -> vec3<f32> {
    // Sampled before the branch: derivatives need uniform control flow.
    let t = transformed(maps.normal_r0, maps.normal_r1, uv);
    let texel = sample_map(normal_texture, normal_sampler, t, maps.normal_r1);
    if (maps.factors.z == 0.0 || dot(n, n) == 0.0) {
        return n;
    }
    return rd_normal_mapped(n, tangent, texel, maps.factors.x);
}

// The material's emission times its emissive texture at uv (linear, as the base colour).
fn emission_at(m: RdMaterial, uv: vec4<f32>) -> vec3<f32> {
    let t = transformed(maps.emissive_r0, maps.emissive_r1, uv);
    return m.emission * sample_map(emissive_texture, emissive_sampler, t, maps.emissive_r1).rgb;
}

// The map's uv: the set r0.w names (uvs.xy or uvs.zw), transformed.
fn transformed(r0: vec4<f32>, r1: vec4<f32>, uvs: vec4<f32>) -> vec2<f32> {
    let uv = select(uvs.xy, uvs.zw, r0.w > 0.5);
    return vec2<f32>(dot(r0.xy, uv) + r0.z, dot(r1.xy, uv) + r1.z);
}

// The base-colour texture at the mesh's uv (linear; an sRGB texture is decoded by the sampler).
fn base_color_at(uv: vec4<f32>) -> vec3<f32> {
    let t = transformed(maps.base_r0, maps.base_r1, uv);
    return sample_map(base_color_texture, base_color_sampler, t, maps.base_r1).rgb;
}

// The material at uv with its metallic-roughness and occlusion maps applied, sampled with
// derivatives (the fragment stage).
fn material_at(m: RdMaterial, uv: vec4<f32>) -> RdMaterial {
    let t = transformed(maps.mr_r0, maps.mr_r1, uv);
    let o = transformed(maps.occlusion_r0, maps.occlusion_r1, uv);
    let mr = rd_with_metallic_roughness(m, sample_map(metallic_roughness_texture, metallic_roughness_sampler, t, maps.mr_r1));
    return rd_with_occlusion(mr, sample_map(occlusion_texture, occlusion_sampler, o, maps.occlusion_r1), maps.factors.y);
}

// The same from the maps' finest level, for the passes that evaluate the BRDF per vertex or
// per face (and, as the tracers do, with no footprint to filter over).
fn material_at_level0(m: RdMaterial, uv: vec4<f32>) -> RdMaterial {
    let t = transformed(maps.mr_r0, maps.mr_r1, uv);
    let o = transformed(maps.occlusion_r0, maps.occlusion_r1, uv);
    let mr = rd_with_metallic_roughness(m, sample_map_level0(metallic_roughness_texture, metallic_roughness_sampler, t, maps.mr_r1));
    return rd_with_occlusion(mr, sample_map_level0(occlusion_texture, occlusion_sampler, o, maps.occlusion_r1), maps.factors.y);
}

struct InstanceIn {
    @location(2) m0: vec4<f32>,
    @location(3) m1: vec4<f32>,
    @location(4) m2: vec4<f32>,
    @location(5) m3: vec4<f32>,
    @location(6) n0: vec4<f32>,
    @location(7) n1: vec4<f32>,
    @location(8) n2: vec4<f32>,
    // x: material index; y: 1 if the transform mirrors (negative determinant); z: 1 if the
    // entity receives no shadows.
    @location(9) info: vec4<u32>,
}

fn model_matrix(i: InstanceIn) -> mat4x4<f32> {
    return mat4x4<f32>(i.m0, i.m1, i.m2, i.m3);
}

fn normal_matrix(i: InstanceIn) -> mat3x3<f32> {
    return mat3x3<f32>(i.n0.xyz, i.n1.xyz, i.n2.xyz);
}

// Unit vector from p towards the eye.
fn view_vector(p: vec3<f32>) -> vec3<f32> {
    if (frame.orthographic != 0u) {
        return frame.view_dir;
    }
    return rd_normalize_or_zero(frame.eye - p);
}

// The BRDF family of the materials this pipeline draws (RD_BRDF_EMPIRICAL or RD_BRDF_GLTF) and,
// for the empirical family, their lobe (RD_LOBE_PHONG or RD_LOBE_BLINN), set when the pipeline
// is made: draws are grouped by them, so the branches on them are resolved at compile time
// instead of per fragment.
override BRDF: u32 = 0u;
override LOBE: u32 = 0u;
// Whether the draw's materials are double-sided: not culled, and lit from behind with the
// normal reversed (glTF's doubleSided).
override DOUBLE_SIDED: bool = false;
// Whether the draw's materials are cut-outs (AlphaMode::Mask). A constant, so that opaque
// pipelines have no discard (which would cost them early depth testing).
override ALPHA_MASK: bool = false;
// Whether the draw's materials are blended (AlphaMode::Blend): the fragment's alpha is its
// coverage, and the pipeline blends it over what is behind.
override ALPHA_BLEND: bool = false;

// The fragment's coverage: its material's alpha times the base-colour texture's and the
// vertex colour's (Material::coverage) for a blended material, 1 otherwise. Discards the
// fragment where a cut-out material has no surface, that alpha below the cutoff
// (Material::is_cut_out).
fn coverage(m: RdMaterial, uv: vec4<f32>, vertex_alpha: f32) -> f32 {
    let t = transformed(maps.base_r0, maps.base_r1, uv);
    let a = m.base_alpha * sample_map(base_color_texture, base_color_sampler, t, maps.base_r1).a * vertex_alpha;
    if (ALPHA_MASK && a < m.alpha_cutoff) {
        discard;
    }
    if (ALPHA_BLEND) {
        return clamp(a, 0.0, 1.0);
    }
    return 1.0;
}

// The normal n of a surface seen along `v` (towards the eye): reversed where a double-sided
// surface is seen from behind, for the passes that have no front_facing (per vertex, per
// face).
fn facing_normal(n: vec3<f32>, v: vec3<f32>) -> vec3<f32> {
    if (DOUBLE_SIDED && dot(n, v) < 0.0) {
        return -n;
    }
    return n;
}

// The twin of Environment::to_map: world direction d in the image's frame (turned back by the
// environment's rotation).
fn env_to_map(d: vec3<f32>) -> vec3<f32> {
    let c = frame.environment.y;
    let s = -frame.environment.z;
    return vec3<f32>(c * d.x + s * d.z, d.y, -s * d.x + c * d.z);
}

// The twin of environment::direction_to_uv (the image's mapping, Mitsuba's): u wraps through
// the sampler.
fn env_uv(d: vec3<f32>) -> vec2<f32> {
    let n = rd_normalize_or_zero(d);
    if (all(n == vec3<f32>(0.0))) {
        return vec2<f32>(0.0, 0.0);
    }
    var u = atan2(n.x, -n.z) / (2.0 * RD_PI);
    u = select(u, u + 1.0, u < 0.0);
    return vec2<f32>(u, acos(clamp(n.y, -1.0, 1.0)) / RD_PI);
}

// The twin of PrefilteredEnvironment::specular, times the intensity: world direction d at
// perceptual roughness r.
fn env_specular_at(d: vec3<f32>, r: f32) -> vec3<f32> {
    let lod = clamp(r, 0.0, 1.0) * f32(ENV_LEVELS - 1u);
    return textureSampleLevel(env_specular, env_sampler, env_uv(env_to_map(d)), lod).rgb * frame.environment.x;
}

// The twin of PrefilteredEnvironment::irradiance, times the intensity, about world normal n.
fn env_irradiance_at(n: vec3<f32>) -> vec3<f32> {
    return textureSampleLevel(env_irradiance, env_sampler, env_uv(env_to_map(n)), 0.0).rgb * frame.environment.x;
}

// The twin of environment::specular_direction: the mirror direction drawn towards n by alpha.
fn specular_direction(n: vec3<f32>, v: vec3<f32>, roughness: f32) -> vec3<f32> {
    let alpha = clamp(roughness * roughness, 0.0, 1.0);
    let d = mix(rd_reflect(-v, n), n, alpha);
    if (dot(d, d) == 0.0) {
        return n;
    }
    return normalize(d);
}

// The twin of environment::environment_split: the environment image's split sum for the
// pipeline's BRDF, as an affine function of the base colour; nothing without an image.
fn environment_split(m: RdMaterial, n: vec3<f32>, v: vec3<f32>) -> RdSplit {
    if (frame.environment.w < 0.5 || dot(n, n) == 0.0) {
        return RdSplit(vec3<f32>(0.0), vec3<f32>(0.0));
    }
    let w = rd_environment_weights(m, BRDF, LOBE, n, v);
    let e = env_irradiance_at(n);
    let s = env_specular_at(specular_direction(n, v, w.roughness), w.roughness);
    return RdSplit(w.diffuse.scale * e + w.specular.scale * s, w.diffuse.offset * e + w.specular.offset * s);
}

// How a light loop treats the shadowed lights (those with a slot in `shadows`).
const SHADOWS_IGNORED: u32 = 0u;
// Each shadowed light is scaled by its visibility at the point.
const SHADOWS_APPLIED: u32 = 1u;
// The shadowed lights are left out, for a caller that adds them one by one (per-vertex
// shading, whose visibility is found per fragment: shadowed_light_split).
const SHADOWS_LEFT_OUT: u32 = 2u;

// radiant-shading's shade(), Le + E_a La + the sum over all lights with the pipeline's BRDF,
// as an affine function of the base colour: the per-vertex and per-face passes interpolate
// it and multiply the base colour (and its texture) in per pixel. `shadowed` says what is
// done with the lights that have shadow maps (a SHADOWS_ constant).
fn shade_point_split(m: RdMaterial, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>, shadowed: u32) -> RdSplit {
    let a = rd_ambient_split(m, BRDF, n, v);
    var c = rd_split_add(RdSplit(a.scale * frame.ambient, m.emission + a.offset * frame.ambient), environment_split(m, n, v));
    if (dot(n, n) > 0.0) {
        for (var i = 0u; i < frame.light_count; i++) {
            var s = rd_shade_light_split(m, BRDF, LOBE, lights[i], p, n, v);
            if (shadowed != SHADOWS_IGNORED && shadow_slot(i) < SHADOW_SLOTS) {
                var f = 0.0;
                if (shadowed == SHADOWS_APPLIED) {
                    f = slot_visibility(shadow_slot(i), p, n);
                }
                s = RdSplit(s.scale * f, s.offset * f);
            }
            c = rd_split_add(c, s);
        }
    }
    return c;
}

// The unshadowed contribution of shadow slot k's light at p (zero for an unused slot), for
// per-vertex shading: interpolated, then scaled per fragment by light_visibility.
fn shadowed_light_split(k: u32, m: RdMaterial, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>) -> RdSplit {
    if (k >= shadow_slot_count() || dot(n, n) == 0.0) {
        return RdSplit(vec3<f32>(0.0), vec3<f32>(0.0));
    }
    return rd_shade_light_split(m, BRDF, LOBE, lights[shadows.slots[k].x], p, n, v);
}

// radiant-shading's shade() for base colour `base` (the material's kd times its texture),
// with shadows where `receives`.
fn shade_point(m: RdMaterial, base: vec3<f32>, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>, receives: bool) -> vec3<f32> {
    let shadowed = select(SHADOWS_IGNORED, SHADOWS_APPLIED, receives);
    return rd_finish(rd_split_at(shade_point_split(m, p, n, v, shadowed), base));
}

// Radiance c with coverage `alpha` (1 for an opaque surface), clamped to the largest finite
// f16: the colour target is Rgba16Float, which must never hold an Inf.
fn to_target(c: vec3<f32>, alpha: f32) -> vec4<f32> {
    return vec4<f32>(min(c, vec3<f32>(65504.0)), alpha);
}

// Whether an instance receives shadows.
fn receives_shadows(i: InstanceIn) -> bool {
    return i.info.z == 0u;
}
