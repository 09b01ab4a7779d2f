// Gouraud: the full BRDF, specular included, per vertex; the colour is interpolated.

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) color: vec3<f32>,
}

@vertex
fn vs(vertex: VertexIn, inst: InstanceIn) -> VsOut {
    let world = (model_matrix(inst) * vec4<f32>(vertex.position, 1.0)).xyz;
    let n = rd_normalize_or_zero(normal_matrix(inst) * vertex.normal);
    var out: VsOut;
    out.clip = frame.view_proj * vec4<f32>(world, 1.0);
    out.color = shade_point(materials[inst.info.x], world, n, view_vector(world));
    return out;
}

@fragment
fn fs(in: VsOut) -> @location(0) vec4<f32> {
    return to_target(in.color);
}
