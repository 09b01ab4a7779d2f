// Unlit: emission and ka·La only.

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) @interpolate(flat) material: u32,
}

@vertex
fn vs(vertex: VertexIn, inst: InstanceIn) -> VsOut {
    var out: VsOut;
    out.clip = frame.view_proj * (model_matrix(inst) * vec4<f32>(vertex.position, 1.0));
    out.material = inst.info.x;
    return out;
}

@fragment
fn fs(in: VsOut) -> @location(0) vec4<f32> {
    return to_target(rd_finish(rd_shade_base(materials[in.material], frame.ambient)));
}
