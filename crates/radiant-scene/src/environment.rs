//! Light from an environment image: an equirectangular map of the radiance arriving from
//! every direction, around the scene, at infinity.
//!
//! The mapping is Mitsuba 3's `envmap` with an identity `to_world`, so that a scene renders
//! the same in both: a world direction `d` (+Y up) reads the image at
//!
//! ```text
//! u = atan2(d.x, −d.z) / 2π   (wrapped into [0, 1))
//! v = acos(d.y) / π
//! ```
//!
//! with `(0, 0)` the image's top-left corner: the top row is straight up, the left and right
//! edges look along −Z, a quarter of the way across along +X, the middle along +Z and three
//! quarters along −X. [`Environment::rotation`] turns the image about +Y (right-handed, as
//! Mitsuba's `rotate` about y in `to_world`).

use std::f32::consts::{PI, TAU};

use glam::{Vec2, Vec3};

use crate::asset::Handle;
use crate::texture::Texture;

/// On an entity: the scene's environment, an equirectangular image of linear radiance (a
/// Radiance `.hdr` or OpenEXR file, loaded as a [`Texture`]). A world has one; where several
/// entities carry one, the first visible one found lights the scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Environment {
    /// The image, in the texture store.
    pub map: Handle<Texture>,
    /// Its radiance is multiplied by this.
    pub intensity: f32,
    /// A turn of the image about +Y, in radians (right-handed: +90° takes the image's −Z,
    /// its left edge, to the world's −X).
    pub rotation: f32,
}

impl Environment {
    /// The image `map` at intensity 1, unturned.
    pub fn new(map: Handle<Texture>) -> Self {
        Self {
            map,
            intensity: 1.0,
            rotation: 0.0,
        }
    }

    /// World direction `d` in the image's frame (turned back by the rotation).
    pub fn to_map(&self, d: Vec3) -> Vec3 {
        let (s, c) = (-self.rotation).sin_cos();
        Vec3::new(c * d.x + s * d.z, d.y, -s * d.x + c * d.z)
    }

    /// A direction in the image's frame, in the world.
    pub fn to_world(&self, d: Vec3) -> Vec3 {
        let (s, c) = self.rotation.sin_cos();
        Vec3::new(c * d.x + s * d.z, d.y, -s * d.x + c * d.z)
    }

    /// The radiance arriving from world direction `d` (unit or not), read from `map`
    /// bilinearly (wrapping in u, clamped in v), times the intensity.
    pub fn radiance(&self, map: &Texture, d: Vec3) -> Vec3 {
        let uv = direction_to_uv(self.to_map(d));
        lookup(map, uv) * self.intensity
    }
}

/// The image coordinates of direction `d` in the image's frame (see the [module](self)
/// docs): `u` in `[0, 1)`, `v` in `[0, 1]`. The zero vector reads the top.
pub fn direction_to_uv(d: Vec3) -> Vec2 {
    let d = d.normalize_or(Vec3::Y);
    let u = d.x.atan2(-d.z) / TAU;
    let u = if u < 0.0 { u + 1.0 } else { u };
    Vec2::new(
        if u >= 1.0 { 0.0 } else { u },
        d.y.clamp(-1.0, 1.0).acos() / PI,
    )
}

/// The direction of image coordinates `uv`, in the image's frame: the inverse of
/// [`direction_to_uv`].
pub fn uv_to_direction(uv: Vec2) -> Vec3 {
    let (st, ct) = (uv.y * PI).sin_cos();
    let (sp, cp) = (uv.x * TAU).sin_cos();
    Vec3::new(st * sp, ct, -st * cp)
}

/// A procedural environment: the `width × height` equirectangular image whose texels hold
/// `f(d)`, the radiance towards each texel centre's direction `d` in the image's mapping.
/// Linear, opaque.
pub fn image_of(width: u32, height: u32, f: impl Fn(Vec3) -> Vec3) -> Texture {
    let texels = (0..height)
        .flat_map(|y| (0..width).map(move |x| (x, y)))
        .map(|(x, y)| {
            let uv = Vec2::new(
                (x as f32 + 0.5) / width as f32,
                (y as f32 + 0.5) / height as f32,
            );
            f(uv_to_direction(uv)).extend(1.0).to_array()
        })
        .collect();
    Texture {
        width,
        height,
        texels,
        color_space: crate::texture::ColorSpace::Linear,
        sampler: Default::default(),
    }
}

/// `map` at image coordinates `uv`, bilinearly between texel centres, wrapping in u and
/// clamped in v; black for an empty map.
pub fn lookup(map: &Texture, uv: Vec2) -> Vec3 {
    if map.width == 0 || map.height == 0 {
        return Vec3::ZERO;
    }
    let (w, h) = (map.width as f32, map.height as f32);
    let x = uv.x * w - 0.5;
    let y = (uv.y * h - 0.5).clamp(0.0, h - 1.0);
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let wrap = |x: f32| (x.rem_euclid(w)) as u32;
    let (xa, xb) = (wrap(x0), wrap(x0 + 1.0));
    let (ya, yb) = (y0 as u32, (y0 as u32 + 1).min(map.height - 1));
    let t = |x: u32, y: u32| Vec3::from_slice(&map.texel(x, y)[..3]);
    let top = t(xa, ya) * (1.0 - fx) + t(xb, ya) * fx;
    let bottom = t(xa, yb) * (1.0 - fx) + t(xb, yb) * fx;
    top * (1.0 - fy) + bottom * fy
}

/// The mean radiance of `map` over the sphere of directions (each row weighted by its solid
/// angle, `sin θ`), ignoring non-finite and negative texels: the constant environment that a
/// pass which cannot read the image answers with.
pub fn mean_radiance(map: &Texture) -> Vec3 {
    let (w, h) = (map.width, map.height);
    let mut sum = glam::DVec3::ZERO;
    let mut weight = 0.0f64;
    for y in 0..h {
        let sin = f64::from(((y as f32 + 0.5) / h as f32 * PI).sin());
        for x in 0..w {
            let t = map.texel(x, y);
            let l = Vec3::new(t[0], t[1], t[2]);
            let l = if l.is_finite() {
                l.max(Vec3::ZERO)
            } else {
                Vec3::ZERO
            };
            sum += l.as_dvec3() * sin;
            weight += sin;
        }
    }
    if weight > 0.0 {
        (sum / weight).as_vec3()
    } else {
        Vec3::ZERO
    }
}
