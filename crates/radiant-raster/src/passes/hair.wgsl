// Hair: each strand segment a camera-facing ribbon, made in the vertex stage from the strand
// asset's segments (storage), and lit per fragment by Kajiya-Kay (rd_kajiya_kay) with the
// frame's lights and shadow maps.
//
// A ribbon is as wide as its fibre (2r) where that is at least a pixel. A thinner fibre is
// drawn a pixel wide with alpha 2r / pixel, which alpha-to-coverage turns into that share of
// the pixel's MSAA samples: coverage-correct thin strands. Each ribbon runs on by r past both
// ends, as the tracers' round caps do, so a bent strand shows no gap at its joints.

// One segment: (p0, r0), (p1, r1), (colour, 1 if the strand has one).
@group(2) @binding(0) var<storage, read> segments: array<vec4<f32>>;

struct HairDraw {
    model: mat4x4<f32>,
    // rgb: the fibre's colour.
    diffuse: vec4<f32>,
    // rgb: the specular colour; w: the exponent.
    specular: vec4<f32>,
    // x: kajiya_kay_normalization(exponent); y: world units per local unit (for radii);
    // z: 1 if the entity receives shadows; w: 1 if the alpha goes to coverage (MSAA).
    params: vec4<f32>,
    // xy: the target's size in pixels.
    viewport: vec4<f32>,
}
@group(2) @binding(1) var<uniform> hair: HairDraw;

struct HairOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) @interpolate(flat) tangent: vec3<f32>,
    @location(2) @interpolate(flat) color: vec3<f32>,
    @location(3) alpha: f32,
    // The point on the fibre's axis, and the fibre's radius there: each shadow lookup starts
    // on the fibre's surface on the side facing its light (where the tracers start their
    // shadow rays), so a fibre does not shadow itself.
    @location(4) axis: vec3<f32>,
    @location(5) radius: f32,
}

// The pixel position of world point p.
fn to_pixels(p: vec3<f32>) -> vec2<f32> {
    let c = frame.view_proj * vec4<f32>(p, 1.0);
    return c.xy / max(abs(c.w), 1e-20) * 0.5 * hair.viewport.xy;
}

// A segment's corner `vi` as a ribbon facing this view's viewer, `min_pixel` its least half
// width in pixels (0 for the shadow casters, which draw the true width).
struct Corner {
    world: vec3<f32>,
    tangent: vec3<f32>,
    color: vec3<f32>,
    alpha: f32,
    axis: vec3<f32>,
    radius: f32,
}

fn ribbon_corner(vi: u32, min_pixel: f32) -> Corner {
    let seg = vi / 6u;
    let corner = vi % 6u;
    // Two triangles: (0,-) (1,-) (1,+) and (0,-) (1,+) (0,+).
    let far = corner == 1u || corner == 2u || corner == 4u;
    let side = select(-1.0, 1.0, corner == 2u || corner == 4u || corner == 5u);
    let a = segments[3u * seg];
    let b = segments[3u * seg + 1u];
    let c = segments[3u * seg + 2u];
    let pa = (hair.model * vec4<f32>(a.xyz, 1.0)).xyz;
    let pb = (hair.model * vec4<f32>(b.xyz, 1.0)).xyz;
    let t = rd_normalize_or_zero(pb - pa);
    let p = select(pa, pb, far);
    let r = select(a.w, b.w, far) * hair.params.y;
    let v = view_vector(p);
    var s = cross(t, v);
    if (dot(s, s) < 1e-12) {
        s = rd_frame_from_normal(t).t;
    }
    s = normalize(s);
    var half_width = r;
    var alpha = 1.0;
    if (min_pixel > 0.0) {
        // Pixels per world unit across the ribbon, at p.
        let per_unit = max(length(to_pixels(p + s * r) - to_pixels(p)) / max(r, 1e-20), 1e-20);
        if (r * per_unit < min_pixel) {
            half_width = min_pixel / per_unit;
            alpha = r / half_width;
        }
    }
    let along = select(-1.0, 1.0, far) * r;
    var out: Corner;
    out.world = p + s * (side * half_width) + t * along;
    out.tangent = t;
    out.color = select(hair.diffuse.rgb, c.rgb, c.w > 0.5);
    out.alpha = alpha;
    out.axis = p + t * along;
    out.radius = r;
    return out;
}

@vertex
fn vs(@builtin(vertex_index) vi: u32) -> HairOut {
    // Thin fibres a pixel wide with alpha to coverage under MSAA; as they are without.
    let c = ribbon_corner(vi, select(0.0, 0.5, hair.params.w > 0.5));
    var out: HairOut;
    out.clip = frame.view_proj * vec4<f32>(c.world, 1.0);
    out.world = c.world;
    out.tangent = c.tangent;
    out.color = c.color;
    out.alpha = c.alpha;
    out.axis = c.axis;
    out.radius = c.radius;
    return out;
}

// The shadow casters: the ribbons facing the light (this view's viewer), at their true
// width, depth only. A light's view is clip from world minus its eye (`View::from_eye`).
@vertex
fn vs_caster(@builtin(vertex_index) vi: u32) -> @builtin(position) vec4<f32> {
    let c = ribbon_corner(vi, 0.0);
    return frame.view_proj * vec4<f32>(c.world - frame.eye, 1.0);
}

@fragment
fn fs(in: HairOut) -> @location(0) vec4<f32> {
    let t = in.tangent;
    let v = view_vector(in.world);
    let receives = hair.params.z > 0.5;
    var c = in.color * (frame.ambient + frame.environment_mean.rgb);
    for (var i = 0u; i < frame.light_count; i++) {
        let inc = rd_incident(lights[i], in.world);
        let l = inc.direction;
        // The fibre's normal towards the light: the lookup's place and its normal offset.
        let n = rd_normalize_or_zero(l - t * dot(t, l));
        let vis = light_visibility(i, in.axis + n * (in.radius * 1.0001), n, receives);
        c += rd_kajiya_kay(t, l, v, inc.irradiance * vis, in.color, hair.specular.rgb, hair.specular.w, hair.params.x);
    }
    return vec4<f32>(min(c, vec3<f32>(65504.0)), in.alpha);
}
