// The sky pass (environment.rs): the environment image, plus the uniform ambient light, seen
// by each pixel's view ray, as the tracers' escaping primary rays see it. A full-screen
// triangle drawn first; everything else draws over it.

struct SkyOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) ndc: vec2<f32>,
}

@vertex
fn vs(@builtin(vertex_index) i: u32) -> SkyOut {
    let xy = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u)) * 2.0 - 1.0;
    return SkyOut(vec4<f32>(xy, 0.0, 1.0), xy);
}

// The world point at clip-space position (ndc, z).
fn unproject(ndc: vec2<f32>, z: f32) -> vec3<f32> {
    let p = frame.inverse_view_proj * vec4<f32>(ndc, z, 1.0);
    return p.xyz / p.w;
}

@fragment
fn fs(in: SkyOut) -> @location(0) vec4<f32> {
    // Two points on the pixel's ray, at the near plane and half way in depth: finite for a
    // perspective camera with a far plane at infinity, and for an orthographic one.
    let d = unproject(in.ndc, 0.5) - unproject(in.ndc, 0.0);
    return to_target(rd_finish(frame.ambient + env_specular_at(d, 0.0)), 1.0);
}
