// The glTF metallic-roughness family's WGSL twin (metallic_roughness/mod.rs and albedo.rs):
// GGX, the BRDF, the light loop's split, and the ambient table's albedo. Part of
// radiant-shading's WGSL.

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

// The ambient table (metallic_roughness/albedo.rs): AmbientTable::words, A and B on RD_AMBIENT_N x RD_AMBIENT_N
// points of (mu, sqrt(alpha)), then C on RD_AMBIENT_N points of mu. A pass binds it as a
// storage buffer and reads it with rd_ambient_tap; the formulas are here.
const RD_AMBIENT_N: u32 = 32u;

// The twin of albedo.rs's tap: the lower grid index and the weight of the next one.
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

// The twin of GltfBrdf::albedo_from.
fn rd_gltf_albedo_from(m: RdMaterial, a: f32, b: f32, c: f32) -> vec3<f32> {
    return rd_split_at(rd_gltf_albedo_split(m, a, b, c), m.kd);
}

// The twin of GltfBrdf::reflected_split, with cos_l = n.l > 0 (the caller checks).
fn rd_gltf_reflected_split(m: RdMaterial, n: vec3<f32>, l: vec3<f32>, v: vec3<f32>, e_light: vec3<f32>, cos_l: f32) -> RdSplit {
    let s = rd_gltf_split(m, n, l, v);
    return RdSplit(s.scale * e_light * cos_l, s.offset * e_light * cos_l);
}

// The twin of GltfBrdf::ambient_split: the directional albedo at mu = n.v from the table.
fn rd_gltf_ambient_split(m: RdMaterial, n: vec3<f32>, v: vec3<f32>) -> RdSplit {
    let t = rd_ambient_lookup(clamp(dot(n, v), 0.0, 1.0), m.alpha);
    return rd_gltf_albedo_split(m, t.x, t.y, t.z);
}

// The twin of GltfBrdf::environment_weights: the ambient split parted into the Lambert term
// (on the irradiance) and the specular lobes (on the prefiltered map).
fn rd_gltf_environment_weights(m: RdMaterial, n: vec3<f32>, v: vec3<f32>) -> RdEnvironmentWeights {
    let t = rd_ambient_lookup(clamp(dot(n, v), 0.0, 1.0), m.alpha);
    let all = rd_gltf_albedo_split(m, t.x, t.y, t.z);
    let f0_max = max(m.f0.x, max(m.f0.y, m.f0.z));
    let s = m.specular;
    let d = vec3<f32>((1.0 - m.metallic) * ((1.0 - s * f0_max) - s * (1.0 - f0_max) * t.z));
    return RdEnvironmentWeights(RdSplit(d, vec3<f32>(0.0)), RdSplit(all.scale - d, all.offset), sqrt(m.alpha));
}
