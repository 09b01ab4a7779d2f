// Gouraud: the full BRDF, specular included, per vertex; the colour is interpolated. It is
// interpolated as its two parts, what the base colour multiplies and the rest, so that the
// base-colour texture is multiplied in per pixel.

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    // kd times the part the base colour multiplies, and the rest.
    @location(0) scale: vec3<f32>,
    @location(1) offset: vec3<f32>,
    @location(2) uv: vec4<f32>,
    @location(3) @interpolate(flat) material: u32,
    @location(4) color: vec4<f32>,
}

@vertex
fn vs(vertex: VertexIn, surface: SurfaceIn, inst: InstanceIn) -> VsOut {
    let world = (model_matrix(inst) * vec4<f32>(vertex.position, 1.0)).xyz;
    let v = view_vector(world);
    let n = facing_normal(rd_normalize_or_zero(normal_matrix(inst) * vertex.normal), v);
    // The emission is added per pixel, with its texture.
    var m = material_at_level0(materials[inst.info.x], vec4<f32>(surface.uv, surface.uv1));
    m.emission = vec3<f32>(0.0);
    let s = shade_point_split(m, world, n, v);
    var out: VsOut;
    out.clip = frame.view_proj * vec4<f32>(world, 1.0);
    out.scale = m.kd * s.scale;
    out.offset = s.offset;
    out.uv = vec4<f32>(surface.uv, surface.uv1);
    out.color = surface.color;
    out.material = inst.info.x;
    return out;
}

@fragment
fn fs(in: VsOut) -> @location(0) vec4<f32> {
    let alpha = coverage(materials[in.material], in.uv, in.color.a);
    let emission = emission_at(materials[in.material], in.uv);
    return to_target(rd_finish(in.color.rgb * base_color_at(in.uv) * in.scale + in.offset + emission), alpha);
}
