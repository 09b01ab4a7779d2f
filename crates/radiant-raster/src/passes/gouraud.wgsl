// Gouraud: the full BRDF, specular included, per vertex; the colour is interpolated. It is
// interpolated as its two parts, what the base colour multiplies and the rest, so that the
// base-colour texture is multiplied in per pixel.
//
// Shadows are found per fragment: the lights with shadow maps (at most SHADOW_SLOTS) are
// left out of the interpolated colour and interpolated one by one instead, each then scaled
// by its visibility at the fragment. Without shadow maps this is the textbook's Gouraud.

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    // kd times the part the base colour multiplies, and the rest.
    @location(0) scale: vec3<f32>,
    @location(1) offset: vec3<f32>,
    @location(2) uv: vec4<f32>,
    // x: the material; y: 1 if the entity receives shadows (one location for both: a stage
    // may pass 15).
    @location(3) @interpolate(flat) material: vec2<u32>,
    @location(4) color: vec4<f32>,
    @location(5) world: vec3<f32>,
    @location(6) normal: vec3<f32>,
    // Each shadow slot's light, unshadowed, as the two parts of `scale` and `offset`.
    @location(7) scale0: vec3<f32>,
    @location(8) offset0: vec3<f32>,
    @location(9) scale1: vec3<f32>,
    @location(10) offset1: vec3<f32>,
    @location(11) scale2: vec3<f32>,
    @location(12) offset2: vec3<f32>,
    @location(13) scale3: vec3<f32>,
    @location(14) offset3: vec3<f32>,
}

@vertex
fn vs(vertex: VertexIn, surface: SurfaceIn, inst: InstanceIn) -> VsOut {
    let world = (model_matrix(inst) * vec4<f32>(vertex.position, 1.0)).xyz;
    let v = view_vector(world);
    let n = facing_normal(rd_normalize_or_zero(normal_matrix(inst) * vertex.normal), v);
    // The emission is added per pixel, with its texture.
    var m = material_at_level0(materials[inst.info.x], vec4<f32>(surface.uv, surface.uv1));
    m.emission = vec3<f32>(0.0);
    let receives = receives_shadows(inst);
    let s = shade_point_split(m, world, n, v, select(SHADOWS_IGNORED, SHADOWS_LEFT_OUT, receives));
    var out: VsOut;
    out.world = world;
    out.normal = n;
    if (SHADOWED && receives) {
        let s0 = shadowed_light_split(0u, m, world, n, v);
        let s1 = shadowed_light_split(1u, m, world, n, v);
        let s2 = shadowed_light_split(2u, m, world, n, v);
        let s3 = shadowed_light_split(3u, m, world, n, v);
        out.scale0 = m.kd * s0.scale;
        out.offset0 = s0.offset;
        out.scale1 = m.kd * s1.scale;
        out.offset1 = s1.offset;
        out.scale2 = m.kd * s2.scale;
        out.offset2 = s2.offset;
        out.scale3 = m.kd * s3.scale;
        out.offset3 = s3.offset;
    }
    out.clip = frame.view_proj * vec4<f32>(world, 1.0);
    out.scale = m.kd * s.scale;
    out.offset = s.offset;
    out.uv = vec4<f32>(surface.uv, surface.uv1);
    out.color = surface.color;
    out.material = vec2<u32>(inst.info.x, u32(receives));
    return out;
}

@fragment
fn fs(in: VsOut) -> @location(0) vec4<f32> {
    let alpha = coverage(materials[in.material.x], in.uv, in.color.a);
    let emission = emission_at(materials[in.material.x], in.uv);
    var scale = in.scale;
    var offset = in.offset;
    let slots = shadow_slot_count();
    if (in.material.y != 0u && slots > 0u) {
        let n = rd_normalize_or_zero(in.normal);
        let v0 = slot_visibility(0u, in.world, n);
        scale += in.scale0 * v0;
        offset += in.offset0 * v0;
        if (slots > 1u) {
            let v1 = slot_visibility(1u, in.world, n);
            scale += in.scale1 * v1;
            offset += in.offset1 * v1;
        }
        if (slots > 2u) {
            let v2 = slot_visibility(2u, in.world, n);
            scale += in.scale2 * v2;
            offset += in.offset2 * v2;
        }
        if (slots > 3u) {
            let v3 = slot_visibility(3u, in.world, n);
            scale += in.scale3 * v3;
            offset += in.offset3 * v3;
        }
    }
    return to_target(rd_finish(in.color.rgb * base_color_at(in.uv) * scale + offset + emission), alpha);
}
