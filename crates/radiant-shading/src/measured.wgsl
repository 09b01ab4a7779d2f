// The measured family's WGSL twin (measured.rs): reading a table from rd_tables, the light
// loop's split and f, and the albedo. Part of radiant-shading's WGSL.

// Measured BRDFs (measured.rs): a table at word `o` of rd_tables is its sizes (u32 bits) and
// a pad, the albedo curve (RGB at RD_MEASURED_ALBEDO_N values of cos(theta_o) from 0 to 1),
// its fitted GGX alpha, its diffuse share and two pads, then each cell's RGB, phi_d fastest.
const RD_MEASURED_ALBEDO_N: u32 = 32u;

const RD_MEASURED_HEADER: u32 = 104u;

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

// The twin of measured::reflected_split, with cos_l = n.l > 0 (the caller checks).
fn rd_measured_reflected_split(m: RdMaterial, n: vec3<f32>, l: vec3<f32>, v: vec3<f32>, e_light: vec3<f32>, cos_l: f32) -> RdSplit {
    // n.v clamped at 0: a view from below reads the table at grazing view.
    let vh = v - n * min(dot(n, v), 0.0);
    var f = vec3<f32>(0.0);
    if (dot(vh, vh) > 0.0) {
        f = rd_measured_value(m.table, rd_half_diff(n, l, normalize(vh)));
    }
    return RdSplit(f * e_light * cos_l, vec3<f32>(0.0));
}

// The twin of measured::f, for l and v above the surface (the caller checks).
fn rd_measured_f(m: RdMaterial, n: vec3<f32>, l: vec3<f32>, v: vec3<f32>) -> vec3<f32> {
    return m.kd * rd_measured_value(m.table, rd_half_diff(n, l, v));
}

// The twin of measured::ambient_split: the table's directional albedo at mu = n.v.
fn rd_measured_ambient_split(m: RdMaterial, n: vec3<f32>, v: vec3<f32>) -> RdSplit {
    return RdSplit(rd_measured_albedo(m.table, clamp(dot(n, v), 0.0, 1.0)), vec3<f32>(0.0));
}

// The twin of measured::environment_weights: the albedo at mu = n.v, its diffuse share on the
// irradiance, the rest on the prefiltered map at the fitted width.
fn rd_measured_environment_weights(m: RdMaterial, n: vec3<f32>, v: vec3<f32>) -> RdEnvironmentWeights {
    let a = rd_measured_albedo(m.table, clamp(dot(n, v), 0.0, 1.0));
    let o = m.table + 4u + 3u * RD_MEASURED_ALBEDO_N;
    let alpha = rd_tables[o];
    let d = rd_tables[o + 1u];
    let zero = vec3<f32>(0.0);
    return RdEnvironmentWeights(RdSplit(a * d, zero), RdSplit(a * (1.0 - d), zero), sqrt(alpha));
}
