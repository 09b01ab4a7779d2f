// radiant-shading's light and BRDF math in WGSL: the twin of light.rs, brdf.rs (the dispatch
// to a family), bsdf.rs (its frame and f), ambient.rs (the dispatch) and shade.rs. Each BRDF
// family's part sits beside its Rust: empirical.wgsl, metallic_roughness/metallic_roughness.wgsl
// and measured.wgsl; gpu.rs's WGSL joins the four.
// Every raster pass includes them; none has a copy. Keep the two in step: the raster
// crate's GPU tests compare them pixel by pixel.
//
// Buffers are laid out by gpu.rs (`pack_light`, `pack_material`).

const RD_PI: f32 = 3.14159265358979;

const RD_MIN_DISTANCE: f32 = 1e-4;

const RD_FLT_MAX: f32 = 3.4028235e38;

const RD_LIGHT_POINT: u32 = 0u;

const RD_LIGHT_SPOT: u32 = 1u;

const RD_LIGHT_DIRECTIONAL: u32 = 2u;

const RD_LOBE_PHONG: u32 = 0u;

const RD_LOBE_BLINN: u32 = 1u;

const RD_BRDF_EMPIRICAL: u32 = 0u;

const RD_BRDF_GLTF: u32 = 1u;

const RD_BRDF_MEASURED: u32 = 2u;

// The shading tables every pass binds here: ambient.rs's AmbientTable::words first, then
// each measured BRDF's measured::gpu_words at the offset its materials' `table` gives.
@group(0) @binding(3) var<storage, read> rd_tables: array<f32>;

struct RdLight {
    position: vec3<f32>,
    kind: u32,
    // Spot: unit axis. Directional: unit direction of travel.
    direction: vec3<f32>,
    // < 0: no range window.
    range: f32,
    // Intensity (point, spot) or irradiance (directional).
    color: vec3<f32>,
    exponent: f32,
    // x: 0 inverse-square, 1 inverse, 2 polynomial; y, z, w: c, l, q.
    falloff: vec4<f32>,
    // x: cos(alpha), y: cos(alpha - soft_edge), z: soft_edge (0 = hard edge).
    cone: vec4<f32>,
}

struct RdMaterial {
    ka: vec3<f32>,
    shininess: f32,
    kd: vec3<f32>,
    // 1.0 for the classic (5.3) form, 0.0 for the normalised one.
    classic: f32,
    ks: vec3<f32>,
    // RD_LOBE_PHONG or RD_LOBE_BLINN: the lobe `shininess` applies to.
    lobe: u32,
    emission: vec3<f32>,
    // The fraction of the ambient light that reaches the surface (Material::occlusion); an
    // occlusion map replaces it per pixel (rd_with_occlusion).
    occlusion: f32,
    // The metallic-roughness BRDF's dielectric Fresnel reflectance at normal incidence.
    f0: vec3<f32>,
    // RD_BRDF_EMPIRICAL (kd, ks, shininess, lobe), RD_BRDF_GLTF (base colour kd and below)
    // or RD_BRDF_MEASURED (tint kd, and `table`).
    brdf: u32,
    metallic: f32,
    // GGX alpha, roughness squared, at least metallic_roughness::MIN_ALPHA.
    alpha: f32,
    // KHR_materials_specular's specularFactor.
    specular: f32,
    // Perceptual roughness (alpha is its square, kept at or above the minimum).
    roughness: f32,
    // The base colour's alpha (Material::alpha, not the GGX alpha above), and the cut-out
    // threshold of AlphaMode::Mask (0 otherwise).
    base_alpha: f32,
    alpha_cutoff: f32,
    // RD_BRDF_MEASURED: where the material's table starts in rd_tables, in words.
    table: u32,
    pad3: f32,
}

struct RdIncident {
    // Unit vector towards the light.
    direction: vec3<f32>,
    // Irradiance at normal incidence; zero when the light does not reach the point.
    irradiance: vec3<f32>,
}

fn rd_safe_pow(x: f32, e: f32) -> f32 {
    if (e == 0.0) {
        return 1.0;
    }
    if (x <= 0.0) {
        return 0.0;
    }
    return pow(x, e);
}

fn rd_falloff(f: vec4<f32>, d_in: f32) -> f32 {
    let d = max(d_in, RD_MIN_DISTANCE);
    if (f.x == 0.0) {
        return 1.0 / (d * d);
    }
    if (f.x == 1.0) {
        return 1.0 / d;
    }
    return 1.0 / max(f.y + f.z * d + f.w * d * d, 1e-8);
}

fn rd_range_window(range: f32, d: f32) -> f32 {
    if (range < 0.0) {
        return 1.0;
    }
    if (range == 0.0) {
        return 0.0;
    }
    let x = d / range;
    let w = clamp(1.0 - x * x * x * x, 0.0, 1.0);
    return w * w;
}

fn rd_spot_factor(light: RdLight, cos_theta: f32) -> f32 {
    let cos_outer = light.cone.x;
    if (cos_theta < cos_outer) {
        return 0.0;
    }
    let profile = rd_safe_pow(cos_theta, max(light.exponent, 0.0));
    if (light.cone.z <= 0.0) {
        return profile;
    }
    let t = clamp((cos_theta - cos_outer) / max(light.cone.y - cos_outer, 1e-6), 0.0, 1.0);
    return profile * t * t;
}

fn rd_incident(light: RdLight, p: vec3<f32>) -> RdIncident {
    var out: RdIncident;
    if (light.kind == RD_LIGHT_DIRECTIONAL) {
        out.direction = -light.direction;
        out.irradiance = light.color;
        return out;
    }
    let to = light.position - p;
    let d = length(to);
    var dir = vec3<f32>(0.0, 1.0, 0.0);
    if (d > 0.0) {
        dir = to / d;
    }
    var a = rd_falloff(light.falloff, d) * rd_range_window(light.range, d);
    if (light.kind == RD_LIGHT_SPOT) {
        a = a * rd_spot_factor(light, dot(-dir, light.direction));
    }
    out.direction = dir;
    out.irradiance = min(light.color * a, vec3<f32>(RD_FLT_MAX));
    return out;
}

fn rd_reflect(i: vec3<f32>, n: vec3<f32>) -> vec3<f32> {
    return i - 2.0 * dot(n, i) * n;
}

fn rd_normalize_or_zero(v: vec3<f32>) -> vec3<f32> {
    let len2 = dot(v, v);
    if (len2 > 0.0) {
        return v * inverseSqrt(len2);
    }
    return vec3<f32>(0.0);
}

// The twin of Material::with_occlusion_texel, `strength` being the maps' occlusion_strength.
fn rd_with_occlusion(m_in: RdMaterial, texel: vec4<f32>, strength: f32) -> RdMaterial {
    var m = m_in;
    let s = clamp(strength, 0.0, 1.0);
    m.occlusion = m.occlusion * (1.0 + s * (clamp(texel.r, 0.0, 1.0) - 1.0));
    return m;
}

// The twin of normal_mapped: unit n perturbed by a tangent-space normal-map texel (glTF's
// convention, x and y times `scale`), n itself without a usable tangent.
fn rd_normal_mapped(n: vec3<f32>, tangent: vec4<f32>, texel: vec4<f32>, scale: f32) -> vec3<f32> {
    let given = tangent.xyz;
    let t = given - n * dot(n, given);
    let len2 = dot(t, t);
    if (!(len2 > 1e-8 * dot(given, given)) || len2 > RD_FLT_MAX) {
        return n;
    }
    let tu = t * inverseSqrt(len2);
    let b = cross(n, tu) * select(1.0, -1.0, tangent.w < 0.0);
    let local = vec3<f32>((2.0 * texel.xy - 1.0) * scale, 2.0 * texel.z - 1.0);
    let mapped = tu * local.x + b * local.y + n * local.z;
    let m2 = dot(mapped, mapped);
    if (!(m2 > 0.0) || m2 > RD_FLT_MAX) {
        return n;
    }
    return mapped * inverseSqrt(m2);
}

// The twin of BaseSplit: a value affine in the base colour kd, kd * scale + offset.
struct RdSplit {
    scale: vec3<f32>,
    offset: vec3<f32>,
}

fn rd_split_at(s: RdSplit, base: vec3<f32>) -> vec3<f32> {
    return base * s.scale + s.offset;
}

fn rd_split_add(a: RdSplit, b: RdSplit) -> RdSplit {
    return RdSplit(a.scale + b.scale, a.offset + b.offset);
}

// The twin of brdf::reflected_split, for a material of family `brdf` (RD_BRDF_*; a raster
// pass passes its pipeline constant, so the branch is resolved at compile time) and, for the
// empirical family, lobe `lobe`: each family's part is in its own file.
fn rd_reflected_split(m: RdMaterial, brdf: u32, lobe: u32, n: vec3<f32>, l: vec3<f32>, v: vec3<f32>, e_light: vec3<f32>) -> RdSplit {
    let cos_l = dot(n, l);
    if (cos_l <= 0.0) {
        return RdSplit(vec3<f32>(0.0), vec3<f32>(0.0));
    }
    if (brdf == RD_BRDF_GLTF) {
        return rd_gltf_reflected_split(m, n, l, v, e_light, cos_l);
    }
    if (brdf == RD_BRDF_MEASURED) {
        return rd_measured_reflected_split(m, n, l, v, e_light, cos_l);
    }
    return rd_empirical_reflected_split(m, lobe, n, l, v, e_light, cos_l);
}

// The twin of brdf::reflected.
fn rd_reflected(m: RdMaterial, brdf: u32, lobe: u32, n: vec3<f32>, l: vec3<f32>, v: vec3<f32>, e_light: vec3<f32>) -> vec3<f32> {
    return rd_split_at(rd_reflected_split(m, brdf, lobe, n, l, v, e_light), m.kd);
}

// The twin of bsdf::ShadingFrame: tangent, bitangent, unit normal.
struct RdFrame {
    t: vec3<f32>,
    b: vec3<f32>,
    n: vec3<f32>,
}

// The twin of ShadingFrame::from_normal (Duff et al. 2017).
fn rd_frame_from_normal(n: vec3<f32>) -> RdFrame {
    // copysign(1, n.z), as the Rust does: −0 counts as negative.
    let sign = select(1.0, -1.0, (bitcast<u32>(n.z) >> 31u) == 1u);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    return RdFrame(
        vec3<f32>(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x),
        vec3<f32>(b, sign + n.y * n.y * a, -n.y),
        n,
    );
}

// The twin of ShadingFrame::from_normal_tangent: xyz the tangent, w its handedness.
fn rd_frame_from_normal_tangent(n: vec3<f32>, tangent: vec4<f32>) -> RdFrame {
    let given = tangent.xyz;
    let t = given - n * dot(n, given);
    let len2 = dot(t, t);
    if (!(len2 > 1e-8 * dot(given, given)) || len2 > RD_FLT_MAX) {
        return rd_frame_from_normal(n);
    }
    let tu = t * inverseSqrt(len2);
    return RdFrame(tu, cross(n, tu) * select(1.0, -1.0, tangent.w < 0.0), n);
}

// The twin of Bsdf::f: the normalised BRDF of the diffuse and glossy parts, with wo and wi
// unit, pointing away from the surface; zero when either is below the frame's normal. (Only
// `f` has a twin: no GPU pass samples directions, so sample_f and pdf stay on the CPU.)
fn rd_bsdf_f(m: RdMaterial, brdf: u32, lobe: u32, frame: RdFrame, wo: vec3<f32>, wi: vec3<f32>) -> vec3<f32> {
    let n = frame.n;
    if (dot(n, wi) <= 0.0 || dot(n, wo) <= 0.0) {
        return vec3<f32>(0.0);
    }
    if (brdf == RD_BRDF_GLTF) {
        return rd_gltf_f(m, n, wi, wo);
    }
    if (brdf == RD_BRDF_MEASURED) {
        return rd_measured_f(m, n, wi, wo);
    }
    return rd_empirical_f(m, lobe, n, wi, wo);
}

// One light's contribution at p, normal n (unit or zero), towards unit view direction v, as
// an affine function of the base colour.
fn rd_shade_light_split(m: RdMaterial, brdf: u32, lobe: u32, light: RdLight, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>) -> RdSplit {
    let inc = rd_incident(light, p);
    if (max(inc.irradiance.x, max(inc.irradiance.y, inc.irradiance.z)) <= 0.0) {
        return RdSplit(vec3<f32>(0.0), vec3<f32>(0.0));
    }
    return rd_reflected_split(m, brdf, lobe, n, inc.direction, v, inc.irradiance);
}

// One light's contribution at p.
fn rd_shade_light(m: RdMaterial, brdf: u32, lobe: u32, light: RdLight, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>) -> vec3<f32> {
    return rd_split_at(rd_shade_light_split(m, brdf, lobe, light, p, n, v), m.kd);
}

// The twin of ambient::ambient_split: ka, the glTF BRDF's directional albedo, or a
// measured table's, for a material of family `brdf`, as an affine function of the base
// colour. All scaled by the material's occlusion.
fn rd_ambient_split(m: RdMaterial, brdf: u32, n: vec3<f32>, v: vec3<f32>) -> RdSplit {
    var s: RdSplit;
    if (brdf == RD_BRDF_MEASURED) {
        s = rd_measured_ambient_split(m, n, v);
    } else if (brdf == RD_BRDF_GLTF) {
        s = rd_gltf_ambient_split(m, n, v);
    } else {
        s = rd_empirical_ambient(m.ka, m.kd);
    }
    return RdSplit(s.scale * m.occlusion, s.offset * m.occlusion);
}

// The twin of environment::EnvironmentWeights: what the irradiance over pi (diffuse) and the
// prefiltered map at `roughness` (specular) are multiplied by, each affine in the base colour.
struct RdEnvironmentWeights {
    diffuse: RdSplit,
    specular: RdSplit,
    roughness: f32,
}

// The twin of environment::environment_weights, for a material of family `brdf` (and lobe
// `lobe`), scaled by its occlusion.
fn rd_environment_weights(m: RdMaterial, brdf: u32, lobe: u32, n: vec3<f32>, v: vec3<f32>) -> RdEnvironmentWeights {
    var w: RdEnvironmentWeights;
    if (brdf == RD_BRDF_MEASURED) {
        w = rd_measured_environment_weights(m, n, v);
    } else if (brdf == RD_BRDF_GLTF) {
        w = rd_gltf_environment_weights(m, n, v);
    } else {
        w = rd_empirical_environment_weights(m, lobe, n, v);
    }
    let k = m.occlusion;
    return RdEnvironmentWeights(
        RdSplit(w.diffuse.scale * k, w.diffuse.offset * k),
        RdSplit(w.specular.scale * k, w.specular.offset * k),
        w.roughness,
    );
}

// Le + ka La: the part of shade() that does not depend on the light sources, for an empirical
// material (and for unlit shading, which is defined as emission and ka La).
fn rd_shade_base(m: RdMaterial, ambient: vec3<f32>) -> vec3<f32> {
    return m.emission + m.ka * ambient;
}

fn rd_finish(c: vec3<f32>) -> vec3<f32> {
    return clamp(c, vec3<f32>(0.0), vec3<f32>(RD_FLT_MAX));
}

// The twin of hair::KajiyaKay::reflected: the radiance towards unit v from a light of
// irradiance e (on a surface facing it) arriving from unit l, on a fibre of unit tangent t,
// with diffuse colour kd, specular colour ks, exponent p and `norm` =
// kajiya_kay_normalization(p).
fn rd_kajiya_kay(t: vec3<f32>, l: vec3<f32>, v: vec3<f32>, e: vec3<f32>, kd: vec3<f32>, ks: vec3<f32>, p: f32, norm: f32) -> vec3<f32> {
    let tl = dot(t, l);
    let tv = dot(t, v);
    let sin_tl = sqrt(max(1.0 - tl * tl, 0.0));
    let sin_tv = sqrt(max(1.0 - tv * tv, 0.0));
    let cos_psi = max(sin_tl * sin_tv - tl * tv, 0.0);
    let spec = rd_safe_pow(cos_psi, p) * norm;
    return e * sin_tl * (kd * (1.0 / (RD_PI * RD_PI)) + ks * spec);
}
