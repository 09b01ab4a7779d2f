// Shadow casters: depth only, from a light's view (the view uniform's view_proj is the
// layer's, from world minus its eye: see `View::from_eye`). Cut-out materials discard where their alpha is below the cutoff, as in the lit
// passes, so a mask casts the shadow of what it shows. Blended materials (BLENDED_CASTER)
// cast where their coverage is at least one half: a map holds no partial shadow.

override BLENDED_CASTER: bool = false;

struct CasterOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) uv: vec4<f32>,
    @location(1) @interpolate(flat) material: u32,
    @location(2) alpha: f32,
}

@vertex
fn vs(vertex: VertexIn, surface: SurfaceIn, inst: InstanceIn) -> CasterOut {
    let world = (model_matrix(inst) * vec4<f32>(vertex.position, 1.0)).xyz;
    var out: CasterOut;
    out.clip = frame.view_proj * vec4<f32>(world - frame.eye, 1.0);
    out.uv = vec4<f32>(surface.uv, surface.uv1);
    out.material = inst.info.x;
    out.alpha = surface.color.a;
    return out;
}

@fragment
fn fs(in: CasterOut) {
    let m = materials[in.material];
    let t = transformed(maps.base_r0, maps.base_r1, in.uv);
    let a = m.base_alpha * sample_map(base_color_texture, base_color_sampler, t, maps.base_r1).a * in.alpha;
    let cutoff = select(m.alpha_cutoff, 0.5, BLENDED_CASTER);
    if (a < cutoff) {
        discard;
    }
}
