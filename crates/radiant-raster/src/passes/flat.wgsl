// Flat: one colour per face, the face's geometric normal evaluated at its centroid.
//
// The mesh is drawn indexed, each triangle with a vertex of its own at the provoking corner
// (`FlatDraw` in sync.rs: an original vertex, or a copy), its other corners shared. The vertex
// shader reads its corner from the vertex buffer (bound as storage) and, for the triangle it
// provokes, that triangle's record (centroid, normal and centroid uvs, made once when the
// mesh is uploaded): the flat-interpolated outputs come from that vertex alone. Where the colour is computed is the pipeline's choice
// (FLAT_PER_PIXEL, chosen per draw by the renderer): in the vertex stage, three times a face,
// or in the fragment stage from those flat-interpolated inputs, once a covered pixel. The
// inputs are the same, so the face gets the same colour either way; the renderer picks the
// stage with fewer evaluations. The colour is kept as its two parts, what the base colour
// multiplies and the rest, so that the base-colour texture is multiplied in per pixel at the
// pixel's own uv.
//
// Shadows are found per fragment, at the fragment's own position: the renderer draws every
// flat draw per pixel while the frame has shadow maps (the face colour is the same; the
// vertex stage would need a varying per shadowed light, more than a stage may pass).

@group(2) @binding(0) var<storage, read> mesh_vertices: array<f32>;
// Per flat vertex: the original vertex it reads, the triangle it provokes.
@group(2) @binding(1) var<storage, read> flat_map: array<vec2<u32>>;
// The second vertex stream (`GpuSurface`): uv, the tangent, the colour, the second uv.
@group(2) @binding(2) var<storage, read> mesh_surfaces: array<f32>;

// Per triangle: the centroid and the edges' cross product in object space, the centroid's uvs
// (set 0, then set 1).
@group(2) @binding(3) var<storage, read> mesh_faces: array<f32>;

// Floats per vertex in `mesh_surfaces`, per face in `mesh_faces`.
const SURFACE_WORDS: u32 = 12u;
const FACE_WORDS: u32 = 10u;

// 1: shade in the fragment stage; 0: in the vertex stage.
override FLAT_PER_PIXEL: bool = false;

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    // The face colour's parts (vertex stage), or their inputs (fragment stage).
    @location(0) @interpolate(flat) scale: vec3<f32>,
    @location(4) @interpolate(flat) offset: vec3<f32>,
    @location(1) @interpolate(flat) centroid: vec3<f32>,
    @location(2) @interpolate(flat) normal: vec3<f32>,
    @location(3) @interpolate(flat) material: u32,
    // The corner's uvs (both sets), interpolated: the base-colour texture varies across the
    // face.
    @location(5) uv: vec4<f32>,
    // The face's centroid uvs, where its metallic-roughness map is read.
    @location(6) @interpolate(flat) centroid_uv: vec4<f32>,
    // The corner's vertex colour, interpolated like the uv: it multiplies the base colour.
    @location(7) color: vec4<f32>,
    // The corner's world position, interpolated: where shadows are looked up.
    @location(8) world: vec3<f32>,
    // 1 if the entity receives shadows.
    @location(9) @interpolate(flat) receives: u32,
}

fn corner_color(index: u32) -> vec4<f32> {
    let at = index * SURFACE_WORDS + 6u;
    return vec4<f32>(mesh_surfaces[at], mesh_surfaces[at + 1u], mesh_surfaces[at + 2u], mesh_surfaces[at + 3u]);
}

// Both UV sets of a corner: set 0 in xy, set 1 in zw.
fn corner_uv(index: u32) -> vec4<f32> {
    let at = index * SURFACE_WORDS;
    return vec4<f32>(mesh_surfaces[at], mesh_surfaces[at + 1u], mesh_surfaces[at + 10u], mesh_surfaces[at + 11u]);
}

fn corner(model: mat4x4<f32>, index: u32) -> vec3<f32> {
    let b = index * VERTEX_WORDS;
    let p = vec3<f32>(mesh_vertices[b], mesh_vertices[b + 1u], mesh_vertices[b + 2u]);
    return (model * vec4<f32>(p, 1.0)).xyz;
}

@vertex
fn vs(@builtin(vertex_index) vi: u32, inst: InstanceIn) -> VsOut {
    let model = model_matrix(inst);
    let entry = flat_map[vi];
    let own = entry.x;
    let mine = corner(model, own);
    let f = entry.y * FACE_WORDS;
    let centroid = (model * vec4<f32>(mesh_faces[f], mesh_faces[f + 1u], mesh_faces[f + 2u], 1.0)).xyz;
    // The world cross product's direction is the normal matrix's image of the object one,
    // whatever the transform's handedness (a mirroring one reverses winding and cross product
    // alike).
    let face_normal = vec3<f32>(mesh_faces[f + 3u], mesh_faces[f + 4u], mesh_faces[f + 5u]);
    var n = rd_normalize_or_zero(normal_matrix(inst) * face_normal);
    n = facing_normal(n, view_vector(centroid));
    var out: VsOut;
    out.clip = frame.view_proj * vec4<f32>(mine, 1.0);
    out.uv = corner_uv(own);
    out.color = corner_color(own);
    out.centroid_uv = vec4<f32>(mesh_faces[f + 6u], mesh_faces[f + 7u], mesh_faces[f + 8u], mesh_faces[f + 9u]);
    if (FLAT_PER_PIXEL) {
        out.scale = vec3<f32>(0.0);
        out.offset = vec3<f32>(0.0);
    } else {
        // The emission is added per pixel, with its texture.
        var m = material_at_level0(materials[inst.info.x], out.centroid_uv);
        m.emission = vec3<f32>(0.0);
        let s = shade_point_split(m, centroid, n, view_vector(centroid), SHADOWS_IGNORED);
        out.scale = m.kd * s.scale;
        out.offset = s.offset;
    }
    out.centroid = centroid;
    out.world = mine;
    out.receives = u32(receives_shadows(inst));
    out.normal = n;
    out.material = inst.info.x;
    return out;
}

@fragment
fn fs(in: VsOut) -> @location(0) vec4<f32> {
    let alpha = coverage(materials[in.material], in.uv, in.color.a);
    let texel = in.color.rgb * base_color_at(in.uv);
    let emission = emission_at(materials[in.material], in.uv);
    if (FLAT_PER_PIXEL) {
        var m = material_at_level0(materials[in.material], in.centroid_uv);
        m.emission = vec3<f32>(0.0);
        // The face's colour with each shadowed light scaled by its visibility at this
        // fragment: shade_point_split's SHADOWS_APPLIED, but looked up at `world`.
        var s = shade_point_split(m, in.centroid, in.normal, view_vector(in.centroid), select(SHADOWS_IGNORED, SHADOWS_LEFT_OUT, in.receives != 0u));
        if (in.receives != 0u) {
            for (var k = 0u; k < shadow_slot_count(); k++) {
                let l = shadowed_light_split(k, m, in.centroid, in.normal, view_vector(in.centroid));
                let f = slot_visibility(k, in.world, in.normal);
                s = rd_split_add(s, RdSplit(l.scale * f, l.offset * f));
            }
        }
        return to_target(rd_finish(texel * m.kd * s.scale + s.offset + emission), alpha);
    }
    return to_target(rd_finish(texel * in.scale + in.offset + emission), alpha);
}
