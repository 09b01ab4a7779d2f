// Compositing: the overlay (CPU-made radiance, coverage in alpha) over the target, one
// full-screen triangle scissored to the overlay's rectangle. The pipeline blends
// src·α + dst·(1−α) and keeps the target's alpha.

@group(0) @binding(0) var overlay: texture_2d<f32>;

@fragment
fn fs(@builtin(position) pos: vec4<f32>) -> @location(0) vec4<f32> {
    return textureLoad(overlay, vec2<i32>(pos.xy), 0);
}
