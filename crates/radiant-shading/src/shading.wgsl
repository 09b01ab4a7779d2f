// radiant-shading's light and BRDF math in WGSL: the twin of light.rs, brdf.rs, bsdf.rs (its
// frame and f) and shade.rs.
// Every raster pass includes this file; none has a copy. Keep the two in step: the raster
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

fn rd_lobe_cosine(lobe: u32, n: vec3<f32>, l: vec3<f32>, v: vec3<f32>) -> f32 {
    if (lobe == RD_LOBE_BLINN) {
        return dot(n, rd_normalize_or_zero(l + v));
    }
    return dot(rd_reflect(-l, n), v);
}

// The twin of metallic_roughness::ggx_d.
fn rd_ggx_d(alpha: f32, n_h: f32) -> f32 {
    if (n_h <= 0.0) {
        return 0.0;
    }
    let a2 = alpha * alpha;
    let t = n_h * n_h * (a2 - 1.0) + 1.0;
    return a2 / (RD_PI * t * t);
}

// The twin of metallic_roughness::smith_v (height-correlated).
fn rd_smith_v(alpha: f32, n_l_in: f32, n_v_in: f32) -> f32 {
    let n_l = clamp(n_l_in, 0.0, 1.0);
    let n_v = clamp(n_v_in, 0.0, 1.0);
    let a2 = alpha * alpha;
    let sum = n_l * sqrt(n_v * n_v * (1.0 - a2) + a2) + n_v * sqrt(n_l * n_l * (1.0 - a2) + a2);
    if (sum <= 0.0) {
        return 0.0;
    }
    return 0.5 / sum;
}

// The twin of metallic_roughness::MIN_ALPHA.
const RD_MIN_ALPHA: f32 = 1e-3;

// The twin of Material::with_metallic_roughness_texel: a metallic-roughness texel (glTF: blue
// metalness, green roughness) multiplies the material's factors.
fn rd_with_metallic_roughness(m_in: RdMaterial, texel: vec4<f32>) -> RdMaterial {
    var m = m_in;
    m.metallic = m.metallic * texel.b;
    let r = m.roughness * texel.g;
    m.roughness = r;
    m.alpha = max(r * r, RD_MIN_ALPHA);
    return m;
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

// The twin of GltfBrdf::eval_split: glTF 2.0 appendix B as an affine function of the base
// colour, zero for n.l <= 0, n.v clamped at 0.
fn rd_gltf_split(m: RdMaterial, n: vec3<f32>, l: vec3<f32>, v: vec3<f32>) -> RdSplit {
    let n_l = dot(n, l);
    if (n_l <= 0.0) {
        return RdSplit(vec3<f32>(0.0), vec3<f32>(0.0));
    }
    let h = rd_normalize_or_zero(l + v);
    let spec = rd_smith_v(m.alpha, n_l, dot(n, v)) * rd_ggx_d(m.alpha, dot(n, h));
    let x = 1.0 - min(abs(dot(v, h)), 1.0);
    let x2 = x * x;
    let schlick = x2 * x2 * x;
    let fr = m.f0 + (vec3<f32>(1.0) - m.f0) * schlick;
    let k = m.metallic;
    let scale = (1.0 - k) * (1.0 - m.specular * max(fr.x, max(fr.y, fr.z))) / RD_PI
        + k * (1.0 - schlick) * spec;
    let offset = fr * ((1.0 - k) * m.specular * spec) + vec3<f32>(k * schlick * spec);
    return RdSplit(vec3<f32>(scale), offset);
}

// The twin of GltfBrdf::f.
fn rd_gltf_f(m: RdMaterial, n: vec3<f32>, l: vec3<f32>, v: vec3<f32>) -> vec3<f32> {
    return rd_split_at(rd_gltf_split(m, n, l, v), m.kd);
}

// The twin of brdf::reflected_split, for a material of family `brdf` (RD_BRDF_*; a raster
// pass passes its pipeline constant, so the branch is resolved at compile time) and, for the
// empirical family, lobe `lobe`.
fn rd_reflected_split(m: RdMaterial, brdf: u32, lobe: u32, n: vec3<f32>, l: vec3<f32>, v: vec3<f32>, e_light: vec3<f32>) -> RdSplit {
    let cos_l = dot(n, l);
    if (cos_l <= 0.0) {
        return RdSplit(vec3<f32>(0.0), vec3<f32>(0.0));
    }
    if (brdf == RD_BRDF_GLTF) {
        let s = rd_gltf_split(m, n, l, v);
        return RdSplit(s.scale * e_light * cos_l, s.offset * e_light * cos_l);
    }
    if (brdf == RD_BRDF_MEASURED) {
        // n.v clamped at 0: a view from below reads the table at grazing view.
        let vh = v - n * min(dot(n, v), 0.0);
        var f = vec3<f32>(0.0);
        if (dot(vh, vh) > 0.0) {
            f = rd_measured_value(m.table, rd_half_diff(n, l, normalize(vh)));
        }
        return RdSplit(f * e_light * cos_l, vec3<f32>(0.0));
    }
    var diffuse = e_light * (cos_l / RD_PI);
    if (m.classic > 0.5) {
        diffuse = e_light * cos_l;
    }
    // Without a specular coefficient the lobe costs nothing: no reflection, no pow. The
    // branch is uniform over a draw (one material), so it does not diverge.
    if (all(m.ks == vec3<f32>(0.0))) {
        return RdSplit(diffuse, vec3<f32>(0.0));
    }
    let e = max(m.shininess, 0.0);
    let lobe_pow = rd_safe_pow(rd_lobe_cosine(lobe, n, l, v), e);
    if (m.classic > 0.5) {
        return RdSplit(diffuse, e_light * m.ks * lobe_pow);
    }
    return RdSplit(diffuse, m.ks * (rd_lobe_normalization(lobe, e) * lobe_pow) * e_light * cos_l);
}

// The twin of brdf::reflected.
fn rd_reflected(m: RdMaterial, brdf: u32, lobe: u32, n: vec3<f32>, l: vec3<f32>, v: vec3<f32>, e_light: vec3<f32>) -> vec3<f32> {
    return rd_split_at(rd_reflected_split(m, brdf, lobe, n, l, v, e_light), m.kd);
}

// The twin of brdf::lobe_normalization.
fn rd_lobe_normalization(lobe: u32, e: f32) -> f32 {
    if (lobe == RD_LOBE_BLINN) {
        return (e + 2.0) * (e + 4.0) / (8.0 * RD_PI * (exp2(-0.5 * e) + e));
    }
    return (e + 2.0) / (2.0 * RD_PI);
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
        return m.kd * rd_measured_value(m.table, rd_half_diff(n, wi, wo));
    }
    let e = max(m.shininess, 0.0);
    let spec = rd_lobe_normalization(lobe, e) * rd_safe_pow(rd_lobe_cosine(lobe, n, wi, wo), e);
    return m.kd / RD_PI + m.ks * spec;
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

// The ambient table (ambient.rs): AmbientTable::words, A and B on RD_AMBIENT_N x RD_AMBIENT_N
// points of (mu, sqrt(alpha)), then C on RD_AMBIENT_N points of mu. A pass binds it as a
// storage buffer and reads it with rd_ambient_tap; the formulas are here.
const RD_AMBIENT_N: u32 = 32u;

// The twin of ambient.rs's tap: the lower grid index and the weight of the next one.
struct RdTap {
    i0: u32,
    t: f32,
}

fn rd_ambient_tap(x: f32) -> RdTap {
    let last = f32(RD_AMBIENT_N - 1u);
    let t = clamp(clamp(x, 0.0, 1.0) * last, 0.0, last);
    let i0 = min(u32(floor(t)), RD_AMBIENT_N - 2u);
    return RdTap(i0, t - f32(i0));
}

// The twin of ambient::empirical_ambient: ka tinted by what tints kd, as ka / kd · base; ka
// untinted where a channel of kd is 0.
fn rd_empirical_ambient(ka: vec3<f32>, kd: vec3<f32>) -> RdSplit {
    let tinted = kd > vec3<f32>(0.0);
    return RdSplit(
        select(vec3<f32>(0.0), ka / max(kd, vec3<f32>(1.17549435e-38)), tinted),
        select(ka, vec3<f32>(0.0), tinted),
    );
}

// The twin of GltfBrdf::albedo_split: the directional albedo from the table's A, B and C, as
// an affine function of the base colour.
fn rd_gltf_albedo_split(m: RdMaterial, a: f32, b: f32, c: f32) -> RdSplit {
    let f0_max = max(m.f0.x, max(m.f0.y, m.f0.z));
    let s = m.specular;
    let k = m.metallic;
    let scale = (1.0 - k) * ((1.0 - s * f0_max) - s * (1.0 - f0_max) * c) + k * a;
    let offset = (m.f0 * a + vec3<f32>(b)) * ((1.0 - k) * s) + vec3<f32>(k * b);
    return RdSplit(vec3<f32>(scale), offset);
}

// The twin of AmbientTable::lookup: (A, B, C) at mu = n.v and GGX alpha, from the ambient
// table at the start of rd_tables.
fn rd_ambient_lookup(mu: f32, alpha: f32) -> vec3<f32> {
    let n = RD_AMBIENT_N;
    let x = rd_ambient_tap(mu);
    let y = rd_ambient_tap(sqrt(max(alpha, 0.0)));
    let r0 = 2u * (y.i0 * n + x.i0);
    let r1 = 2u * ((y.i0 + 1u) * n + x.i0);
    var ab: vec2<f32>;
    for (var c = 0u; c < 2u; c++) {
        let lo = rd_tables[r0 + c] + (rd_tables[r0 + 2u + c] - rd_tables[r0 + c]) * x.t;
        let hi = rd_tables[r1 + c] + (rd_tables[r1 + 2u + c] - rd_tables[r1 + c]) * x.t;
        ab[c] = lo + (hi - lo) * y.t;
    }
    let cs = 2u * n * n;
    let cc = rd_tables[cs + x.i0] + (rd_tables[cs + x.i0 + 1u] - rd_tables[cs + x.i0]) * x.t;
    return vec3<f32>(ab, cc);
}

// The twin of ambient::ambient_split: ka, the glTF BRDF's directional albedo, or a
// measured table's, for a material of family `brdf`, as an affine function of the base
// colour. All scaled by the material's occlusion.
fn rd_ambient_split(m: RdMaterial, brdf: u32, n: vec3<f32>, v: vec3<f32>) -> RdSplit {
    if (brdf == RD_BRDF_MEASURED) {
        return RdSplit(rd_measured_albedo(m.table, clamp(dot(n, v), 0.0, 1.0)) * m.occlusion, vec3<f32>(0.0));
    }
    if (brdf != RD_BRDF_GLTF) {
        let e = rd_empirical_ambient(m.ka, m.kd);
        return RdSplit(e.scale * m.occlusion, e.offset * m.occlusion);
    }
    let t = rd_ambient_lookup(clamp(dot(n, v), 0.0, 1.0), m.alpha);
    let s = rd_gltf_albedo_split(m, t.x, t.y, t.z);
    return RdSplit(s.scale * m.occlusion, s.offset * m.occlusion);
}

// The twin of GltfBrdf::albedo_from.
fn rd_gltf_albedo_from(m: RdMaterial, a: f32, b: f32, c: f32) -> vec3<f32> {
    return rd_split_at(rd_gltf_albedo_split(m, a, b, c), m.kd);
}

// Le + ka La: the part of shade() that does not depend on the light sources, for an empirical
// material (and for unlit shading, which is defined as emission and ka La).
fn rd_shade_base(m: RdMaterial, ambient: vec3<f32>) -> vec3<f32> {
    return m.emission + m.ka * ambient;
}

fn rd_finish(c: vec3<f32>) -> vec3<f32> {
    return clamp(c, vec3<f32>(0.0), vec3<f32>(RD_FLT_MAX));
}

// Measured BRDFs (measured.rs): a table at word `o` of rd_tables is its sizes (u32 bits) and
// a pad, the albedo curve (RGB at RD_MEASURED_ALBEDO_N values of cos(theta_o) from 0 to 1),
// then each cell's RGB, phi_d fastest.
const RD_MEASURED_ALBEDO_N: u32 = 32u;
const RD_MEASURED_HEADER: u32 = 100u;

// The twin of measured::half_diff: (theta_h, theta_d, phi_d) of wi and wo about unit n.
fn rd_half_diff(n: vec3<f32>, wi: vec3<f32>, wo: vec3<f32>) -> vec3<f32> {
    let h = rd_normalize_or_zero(wi + wo);
    if (all(h == vec3<f32>(0.0))) {
        return vec3<f32>(0.5 * RD_PI, 0.5 * RD_PI, 0.0);
    }
    let theta_h = acos(clamp(dot(n, h), -1.0, 1.0));
    let theta_d = acos(clamp(dot(wi, h), -1.0, 1.0));
    var ey = cross(n, h);
    if (dot(ey, ey) < 1e-12) {
        ey = rd_frame_from_normal(n).b;
    }
    ey = normalize(ey);
    let ex = cross(ey, h);
    var phi_d = atan2(dot(wi, ey), dot(wi, ex));
    if (phi_d < 0.0) {
        phi_d += RD_PI;
    }
    return vec3<f32>(theta_h, theta_d, phi_d);
}

struct RdAxisTap {
    i0: u32,
    i1: u32,
    t: f32,
}

// The twin of measured.rs's clamped: a coordinate on an axis of n samples, ends clamped
// (and anything not finite read as 0).
fn rd_clamped_tap(x: f32, n: u32) -> RdAxisTap {
    let last = f32(n - 1u);
    let t = select(0.0, clamp(x, 0.0, last), abs(x) <= RD_FLT_MAX);
    let i0 = min(u32(floor(t)), n - 2u);
    return RdAxisTap(i0, i0 + 1u, t - f32(i0));
}

// The twin of measured.rs's periodic.
fn rd_periodic_tap(x: f32, n: u32) -> RdAxisTap {
    let nf = f32(n);
    let xf = select(0.0, x, abs(x) <= RD_FLT_MAX);
    let t = xf - nf * floor(xf / nf);
    let i0 = min(u32(floor(t)), n - 1u);
    return RdAxisTap(i0, (i0 + 1u) % n, clamp(t - f32(i0), 0.0, 1.0));
}

fn rd_measured_cell(o: u32, dims: vec3<u32>, h: u32, d: u32, p: u32) -> vec3<f32> {
    let i = o + RD_MEASURED_HEADER + 3u * ((h * dims.y + d) * dims.z + p);
    return vec3<f32>(rd_tables[i], rd_tables[i + 1u], rd_tables[i + 2u]);
}

// The twin of measured::lookup: the table at `o` at half-difference angles `a`, trilinear.
fn rd_measured_value(o: u32, a: vec3<f32>) -> vec3<f32> {
    let dims = vec3<u32>(bitcast<u32>(rd_tables[o]), bitcast<u32>(rd_tables[o + 1u]), bitcast<u32>(rd_tables[o + 2u]));
    let th = rd_clamped_tap(sqrt(max(a.x, 0.0) / (0.5 * RD_PI)) * f32(dims.x), dims.x);
    let td = rd_clamped_tap(a.y / (0.5 * RD_PI) * f32(dims.y), dims.y);
    let tp = rd_periodic_tap(a.z / RD_PI * f32(dims.z), dims.z);
    var along_d: array<vec3<f32>, 2>;
    for (var k = 0u; k < 2u; k++) {
        let h = select(th.i0, th.i1, k == 1u);
        let a0 = mix(rd_measured_cell(o, dims, h, td.i0, tp.i0), rd_measured_cell(o, dims, h, td.i0, tp.i1), tp.t);
        let a1 = mix(rd_measured_cell(o, dims, h, td.i1, tp.i0), rd_measured_cell(o, dims, h, td.i1, tp.i1), tp.t);
        along_d[k] = mix(a0, a1, td.t);
    }
    return mix(along_d[0], along_d[1], th.t);
}

// The twin of measured::albedo: the table's directional albedo at cos(theta_o) = mu.
fn rd_measured_albedo(o: u32, mu: f32) -> vec3<f32> {
    let t = rd_clamped_tap(mu * f32(RD_MEASURED_ALBEDO_N - 1u), RD_MEASURED_ALBEDO_N);
    let a = o + 4u + 3u * t.i0;
    let b = o + 4u + 3u * t.i1;
    return mix(vec3<f32>(rd_tables[a], rd_tables[a + 1u], rd_tables[a + 2u]), vec3<f32>(rd_tables[b], rd_tables[b + 1u], rd_tables[b + 2u]), t.t);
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
