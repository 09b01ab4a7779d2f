// Unlit: emission (times its emissive texture) and ka·La only. Lines and points (STROKES),
// which have no surface to light, show their base colour (kd times its texture) plus the
// emission instead, as three.js draws glTF's lines and points. The radiosity pass is this
// variant too: a baked radiosity mesh's vertex colour is the irradiance / π its solution
// found, so the base colour times it, plus the emission, is the radiance shown.

override STROKES: bool = false;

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
fn fs(in: VsOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    let alpha = coverage(materials[in.material], in.uv, in.color.a);
    var m = materials[in.material];
    m.emission = emission_at(m, in.uv);
    let base = m.kd * in.color.rgb * base_color_at(in.uv);
    if (STROKES) {
        // Emission leaves a surface's front only, as in the tracers and the radiosity solve:
        // a radiosity mesh is drawn from both sides (lines and points are always front).
        return to_target(rd_finish(base + select(vec3<f32>(0.0), m.emission, front)), alpha);
    }
    return to_target(rd_finish(rd_shade_base(m, frame.ambient + frame.environment_mean.rgb)), alpha);
}
