// Phong: the normal is interpolated and renormalised (and the normal map applied), and the BRDF (with the material's lobe) is evaluated per fragment, with the base colour times its texture.

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) @interpolate(flat) material: u32,
    @location(3) uv: vec4<f32>,
    // The world tangent, handedness in w (flipped by a mirroring transform).
    @location(4) tangent: vec4<f32>,
    @location(5) color: vec4<f32>,
    // 1 if the entity receives shadows.
    @location(6) @interpolate(flat) receives: u32,
}

@vertex
fn vs(vertex: VertexIn, surface: SurfaceIn, inst: InstanceIn) -> VsOut {
    let world = (model_matrix(inst) * vec4<f32>(vertex.position, 1.0)).xyz;
    var out: VsOut;
    out.clip = frame.view_proj * vec4<f32>(world, 1.0);
    out.world = world;
    out.normal = normal_matrix(inst) * vertex.normal;
    out.material = inst.info.x;
    out.uv = vec4<f32>(surface.uv, surface.uv1);
    out.color = surface.color;
    out.receives = u32(receives_shadows(inst));
    let w = select(surface.tangent.w, -surface.tangent.w, inst.info.y != 0u);
    out.tangent = vec4<f32>((model_matrix(inst) * vec4<f32>(surface.tangent.xyz, 0.0)).xyz, w);
    return out;
}

@fragment
fn fs(in: VsOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    let alpha = coverage(materials[in.material], in.uv, in.color.a);
    // A double-sided surface seen from behind is lit on its back (its bitangent, n x t,
    // reverses with it).
    let side = select(-1.0, 1.0, front || !DOUBLE_SIDED);
    let n = normal_at(side * rd_normalize_or_zero(in.normal), in.tangent, in.uv);
    var m = material_at(materials[in.material], in.uv);
    m.emission = emission_at(m, in.uv);
    let base = m.kd * in.color.rgb * base_color_at(in.uv);
    return to_target(shade_point(m, base, in.world, n, view_vector(in.world), in.receives != 0u), alpha);
}
