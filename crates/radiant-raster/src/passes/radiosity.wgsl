// Radiosity: the entity's baked mesh carries, in its vertex colours, the irradiance / π that
// the radiosity solution found at each vertex (times the vertex colour and the diffuse part of
// the base colour). It is interpolated across each triangle, as Gouraud shading interpolates
// a colour, and multiplied per pixel by kd and the base-colour texture; the emission is added
// with its texture. Lights are not evaluated: they are in the solution.

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) @interpolate(flat) material: u32,
    @location(1) uv: vec4<f32>,
    @location(2) color: vec4<f32>,
}

@vertex
fn vs(vertex: VertexIn, surface: SurfaceIn, inst: InstanceIn) -> VsOut {
    var out: VsOut;
    out.clip = frame.view_proj * (model_matrix(inst) * vec4<f32>(vertex.position, 1.0));
    out.material = inst.info.x;
    out.uv = vec4<f32>(surface.uv, surface.uv1);
    out.color = surface.color;
    return out;
}

@fragment
fn fs(in: VsOut) -> @location(0) vec4<f32> {
    let alpha = coverage(materials[in.material], in.uv, in.color.a);
    let m = materials[in.material];
    let reflected = m.kd * in.color.rgb * base_color_at(in.uv);
    return to_target(rd_finish(reflected + emission_at(m, in.uv)), alpha);
}
