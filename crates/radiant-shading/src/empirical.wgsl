// The empirical family's WGSL twin (empirical.rs): the Phong and Blinn-Phong lobes, the
// light loop's split and f, and the ambient split. Part of radiant-shading's WGSL.

// The twin of empirical::lobe_cosine.
fn rd_lobe_cosine(lobe: u32, n: vec3<f32>, l: vec3<f32>, v: vec3<f32>) -> f32 {
    if (lobe == RD_LOBE_BLINN) {
        return dot(n, rd_normalize_or_zero(l + v));
    }
    return dot(rd_reflect(-l, n), v);
}

// The twin of empirical::lobe_normalization.
fn rd_lobe_normalization(lobe: u32, e: f32) -> f32 {
    if (lobe == RD_LOBE_BLINN) {
        return (e + 2.0) * (e + 4.0) / (8.0 * RD_PI * (exp2(-0.5 * e) + e));
    }
    return (e + 2.0) / (2.0 * RD_PI);
}

// The twin of empirical::ambient_split: ka tinted by what tints kd, as ka / kd · base; ka
// untinted where a channel of kd is 0.
fn rd_empirical_ambient(ka: vec3<f32>, kd: vec3<f32>) -> RdSplit {
    let tinted = kd > vec3<f32>(0.0);
    return RdSplit(
        select(vec3<f32>(0.0), ka / max(kd, vec3<f32>(1.17549435e-38)), tinted),
        select(ka, vec3<f32>(0.0), tinted),
    );
}

// The twin of empirical::reflected_split, with cos_l = n.l > 0 (the caller checks) and the
// lobe `lobe` (a raster pass's pipeline constant).
fn rd_empirical_reflected_split(m: RdMaterial, lobe: u32, n: vec3<f32>, l: vec3<f32>, v: vec3<f32>, e_light: vec3<f32>, cos_l: f32) -> RdSplit {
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

// The twin of empirical::f, for l and v above the surface (the caller checks).
fn rd_empirical_f(m: RdMaterial, lobe: u32, n: vec3<f32>, l: vec3<f32>, v: vec3<f32>) -> vec3<f32> {
    let e = max(m.shininess, 0.0);
    let spec = rd_lobe_normalization(lobe, e) * rd_safe_pow(rd_lobe_cosine(lobe, n, l, v), e);
    return m.kd / RD_PI + m.ks * spec;
}

// The twin of empirical::equivalent_roughness, for lobe `lobe`.
fn rd_equivalent_roughness(lobe: u32, shininess: f32) -> f32 {
    let e = max(shininess, 0.0);
    let e_half = select(4.0 * e, e, lobe == RD_LOBE_BLINN);
    return min(sqrt(sqrt(2.0 / (e_half + 2.0))), 1.0);
}

// The twin of empirical::lobe_albedo.
fn rd_lobe_albedo(lobe: u32, shininess: f32, mu_in: f32) -> f32 {
    let mu = clamp(mu_in, 0.0, 1.0);
    let e = max(shininess, 0.0);
    var e_half = 4.0 * e;
    var narrow = mu;
    if (lobe == RD_LOBE_BLINN) {
        e_half = e;
        narrow = mu * mu;
    }
    let broad = 2.0 / (e_half + 2.0);
    return broad + (1.0 - broad) * narrow;
}

// The twin of empirical::environment_weights: kd on the irradiance, ks times the lobe's
// albedo on the prefiltered map.
fn rd_empirical_environment_weights(m: RdMaterial, lobe: u32, n: vec3<f32>, v: vec3<f32>) -> RdEnvironmentWeights {
    let zero = vec3<f32>(0.0);
    let ks = max(m.ks, zero) * rd_lobe_albedo(lobe, m.shininess, dot(n, v));
    return RdEnvironmentWeights(RdSplit(vec3<f32>(1.0), zero), RdSplit(zero, ks), rd_equivalent_roughness(lobe, m.shininess));
}
