// Compositing: the overlay (CPU-made radiance, coverage in alpha) over the target, one
// full-screen triangle scissored to the overlay's rectangle. The pipeline blends
// src·α + dst·(1−α) and keeps the target's alpha.

@group(0) @binding(0) var overlay: texture_2d<f32>;

@vertex
fn vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);
}

@fragment
fn fs(@builtin(position) pos: vec4<f32>) -> @location(0) vec4<f32> {
    return textureLoad(overlay, vec2<i32>(pos.xy), 0);
}
