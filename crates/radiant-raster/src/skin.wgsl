// GPU posing: the WGSL twin of radiant-scene's `pose::morph_mesh` and `pose::skin_mesh`, run
// as two compute passes that write a posed mesh's vertex buffer in place of an upload.
//
// `pose_vertices`, one invocation a vertex: the morph targets' deltas weighed and added, then
// the skin (the palette matrices blended by the vertex's weights: positions by the blend,
// normals by its inverse transpose, tangents by the blend), written to the first stream
// (position, normal), the tangent of the second, and whether the blend mirrors space.
//
// `pose_faces`, one invocation a triangle: the index buffer with the winding reversed where
// two or more of a triangle's corners are mirrored (as `skin_mesh` does), and for a mesh some
// entity draws flat, the flat pass's indices (reversed the same way, the provoking corner
// kept) and the face records' centroid and edge cross product from the posed corners.
//
// Every operation is the Rust one's, in the same order, so that the two agree per vertex to
// within f32 rounding (`tests/skin_twin.rs` checks 1e-5 relative).

struct Params {
    vertices: u32,
    per_vertex: u32,
    targets: u32,
    joints: u32,
    // Words from the start of the posed vertex buffer: the second stream, the face records.
    surface_offset: u32,
    face_offset: u32,
    triangles: u32,
    flags: u32,
    // Words into `statics`: the influences, the morph deltas, the indices, the flat indices.
    influences_at: u32,
    morph_at: u32,
    indices_at: u32,
    flat_at: u32,
    pad3: u32,
    pad0: u32,
    pad1: u32,
    pad2: u32,
}

const SKINNED: u32 = 1u;
const TANGENTS: u32 = 2u;
const MORPH_NORMALS: u32 = 4u;
const MORPH_TANGENTS: u32 = 8u;
const FACES: u32 = 16u;
const PROVOKING_LAST: u32 = 32u;

// Words per rest vertex in `statics` (position, normal, tangent), per vertex of the first
// stream, per vertex of the second, per face record, per morph delta (position, normal,
// tangent).
const REST_WORDS: u32 = 10u;
const VERTEX_WORDS: u32 = 6u;
const SURFACE_WORDS: u32 = 12u;
const FACE_WORDS: u32 = 10u;
const DELTA_WORDS: u32 = 9u;

@group(0) @binding(0) var<uniform> params: Params;
// The rest vertices, the influences (joint, weight bits), the morph deltas, the indices and
// the flat indices, as words.
@group(0) @binding(1) var<storage, read> statics: array<u32>;
// The palette (16 floats a joint, column-major), then the morph weights.
@group(0) @binding(2) var<storage, read> pose: array<f32>;
@group(0) @binding(3) var<storage, read_write> posed: array<f32>;
@group(0) @binding(4) var<storage, read_write> mirrored: array<u32>;
@group(0) @binding(5) var<storage, read_write> posed_indices: array<u32>;
@group(0) @binding(6) var<storage, read_write> posed_flat: array<u32>;

fn word(i: u32) -> f32 {
    return bitcast<f32>(statics[i]);
}

fn vec3_at(i: u32) -> vec3<f32> {
    return vec3<f32>(word(i), word(i + 1u), word(i + 2u));
}

fn posed_position(v: u32) -> vec3<f32> {
    let at = v * VERTEX_WORDS;
    return vec3<f32>(posed[at], posed[at + 1u], posed[at + 2u]);
}

// glam's `normalize_or_zero`: times the reciprocal length, or zero where that is not finite
// and positive.
fn normalize_or_zero(v: vec3<f32>) -> vec3<f32> {
    let l = length(v);
    let r = 1.0 / l;
    if (l > 0.0 && r > 0.0 && r < 3.4028235e38) {
        return v * r;
    }
    return vec3<f32>(0.0);
}

// Joint `j`'s palette matrix; the identity past the palette.
fn joint(j: u32) -> mat4x4<f32> {
    if (j >= params.joints) {
        return mat4x4<f32>(
            vec4<f32>(1.0, 0.0, 0.0, 0.0),
            vec4<f32>(0.0, 1.0, 0.0, 0.0),
            vec4<f32>(0.0, 0.0, 1.0, 0.0),
            vec4<f32>(0.0, 0.0, 0.0, 1.0),
        );
    }
    let b = j * 16u;
    return mat4x4<f32>(
        vec4<f32>(pose[b], pose[b + 1u], pose[b + 2u], pose[b + 3u]),
        vec4<f32>(pose[b + 4u], pose[b + 5u], pose[b + 6u], pose[b + 7u]),
        vec4<f32>(pose[b + 8u], pose[b + 9u], pose[b + 10u], pose[b + 11u]),
        vec4<f32>(pose[b + 12u], pose[b + 13u], pose[b + 14u], pose[b + 15u]),
    );
}

@compute @workgroup_size(64)
fn pose_vertices(
    @builtin(global_invocation_id) id: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
) {
    // A grid of rows of whole workgroups, past the device's limit per dimension.
    let v = id.x + id.y * groups.x * 64u;
    if (v >= params.vertices) {
        return;
    }
    let flags = params.flags;
    let base = v * REST_WORDS;
    var p = vec3_at(base);
    var n = vec3_at(base + 3u);
    var t = vec3_at(base + 6u);
    let handedness = word(base + 9u);

    // Morph targets (`morph_mesh`).
    let weights_at = params.joints * 16u;
    for (var i = 0u; i < params.targets; i = i + 1u) {
        let w = pose[weights_at + i];
        if (w == 0.0) {
            continue;
        }
        let d = params.morph_at + (i * params.vertices + v) * DELTA_WORDS;
        p = p + vec3_at(d) * w;
        n = n + vec3_at(d + 3u) * w;
        t = t + vec3_at(d + 6u) * w;
    }
    if ((flags & MORPH_NORMALS) != 0u) {
        n = normalize_or_zero(n);
    }
    if ((flags & MORPH_TANGENTS) != 0u) {
        t = normalize_or_zero(t);
    }

    // The skin (`skin_mesh`).
    var mirror = 0u;
    if ((flags & SKINNED) != 0u) {
        var m = mat4x4<f32>(vec4<f32>(0.0), vec4<f32>(0.0), vec4<f32>(0.0), vec4<f32>(0.0));
        var total = 0.0;
        let k = params.per_vertex;
        for (var s = 0u; s < k; s = s + 1u) {
            let at = params.influences_at + (v * k + s) * 2u;
            let w = bitcast<f32>(statics[at + 1u]);
            if (w == 0.0) {
                continue;
            }
            m = m + joint(statics[at]) * w;
            total = total + w;
        }
        if (total != 0.0) {
            let x = m[0].xyz;
            let y = m[1].xyz;
            let z = m[2].xyz;
            let linear = mat3x3<f32>(x, y, z);
            let det = dot(z, cross(x, y));
            // The inverse transpose: the cofactors over the determinant (glam's inverse,
            // transposed).
            var normal_matrix = linear;
            if (abs(det) > 1e-12) {
                let inv = 1.0 / det;
                normal_matrix = mat3x3<f32>(cross(y, z) * inv, cross(z, x) * inv, cross(x, y) * inv);
            }
            n = normalize_or_zero(normal_matrix * n);
            t = normalize_or_zero(linear * t);
            p = x * p.x + y * p.y + z * p.z + m[3].xyz;
            if (det < 0.0) {
                mirror = 1u;
            }
        }
    }

    let out = v * VERTEX_WORDS;
    posed[out] = p.x;
    posed[out + 1u] = p.y;
    posed[out + 2u] = p.z;
    posed[out + 3u] = n.x;
    posed[out + 4u] = n.y;
    posed[out + 5u] = n.z;
    if ((flags & TANGENTS) != 0u) {
        let s = params.surface_offset + v * SURFACE_WORDS + 2u;
        posed[s] = t.x;
        posed[s + 1u] = t.y;
        posed[s + 2u] = t.z;
        posed[s + 3u] = handedness;
    }
    mirrored[v] = mirror;
}

@compute @workgroup_size(64)
fn pose_faces(
    @builtin(global_invocation_id) id: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
) {
    let f = id.x + id.y * groups.x * 64u;
    if (f >= params.triangles) {
        return;
    }
    let flags = params.flags;
    let at = params.indices_at + 3u * f;
    let a = statics[at];
    var b = statics[at + 1u];
    var c = statics[at + 2u];
    let flip = mirrored[a] + mirrored[b] + mirrored[c] >= 2u;
    if (flip) {
        let keep = b;
        b = c;
        c = keep;
    }
    posed_indices[3u * f] = a;
    posed_indices[3u * f + 1u] = b;
    posed_indices[3u * f + 2u] = c;
    if ((flags & FACES) == 0u) {
        return;
    }
    // The flat draw's corners, reversed about the provoking one (first, or last on GL).
    let q = params.flat_at + 3u * f;
    var corners = vec3<u32>(statics[q], statics[q + 1u], statics[q + 2u]);
    if (flip) {
        if ((flags & PROVOKING_LAST) != 0u) {
            corners = corners.yxz;
        } else {
            corners = corners.xzy;
        }
    }
    posed_flat[3u * f] = corners.x;
    posed_flat[3u * f + 1u] = corners.y;
    posed_flat[3u * f + 2u] = corners.z;
    let p0 = posed_position(a);
    let p1 = posed_position(b);
    let p2 = posed_position(c);
    let centroid = (p0 + p1 + p2) / 3.0;
    let normal = cross(p1 - p0, p2 - p0);
    let r = params.face_offset + f * FACE_WORDS;
    posed[r] = centroid.x;
    posed[r + 1u] = centroid.y;
    posed[r + 2u] = centroid.z;
    posed[r + 3u] = normal.x;
    posed[r + 4u] = normal.y;
    posed[r + 5u] = normal.z;
}
