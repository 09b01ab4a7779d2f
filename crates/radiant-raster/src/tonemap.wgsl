// Presenting: the HDR target, exposed and tone-mapped, onto a window's surface. The twin of
// output.rs's tone_map and linear_to_srgb, which write PNG files.

struct Params {
    // 2^ev.
    scale: f32,
    // 0 clamp, 1 Reinhard, 2 ACES filmic.
    curve: u32,
    // 1 when the surface format is not *Srgb and the shader must encode.
    encode_srgb: u32,
    pad: u32,
}

@group(0) @binding(0) var hdr: texture_2d<f32>;
@group(0) @binding(1) var<uniform> params: Params;

fn curve(x_in: f32) -> f32 {
    let x = clamp(x_in * params.scale, 0.0, 1e6);
    var y = x;
    if (params.curve == 1u) {
        y = x / (1.0 + max(x, 0.0));
    } else if (params.curve == 2u) {
        y = (x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14);
    }
    return clamp(y, 0.0, 1.0);
}

fn srgb(x: f32) -> f32 {
    if (x <= 0.0031308) {
        return 12.92 * x;
    }
    return min(1.055 * pow(x, 1.0 / 2.4) - 0.055, 1.0);
}

@fragment
fn fs(@builtin(position) pos: vec4<f32>) -> @location(0) vec4<f32> {
    let size = vec2<i32>(textureDimensions(hdr));
    let p = min(vec2<i32>(pos.xy), size - vec2<i32>(1));
    let c = textureLoad(hdr, p, 0).rgb;
    var out = vec3<f32>(curve(c.r), curve(c.g), curve(c.b));
    if (params.encode_srgb == 1u) {
        out = vec3<f32>(srgb(out.r), srgb(out.g), srgb(out.b));
    }
    return vec4<f32>(out, 1.0);
}
