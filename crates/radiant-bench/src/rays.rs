//! The ray-casting benchmark behind `radiant trace-bench`: ray sets that any other ray tracer
//! can be given too, and timing of closest-hit and any-hit queries.
//!
//! Ray files are little-endian f32 records `[ox, oy, oz, dx, dy, dz]` with `t_min = 0` and
//! `t_max = ∞`; directions need not be normalised and `t` is in units of the direction. Result
//! files hold one little-endian f32 per ray: the hit distance, or +∞ for a miss (with any-hit:
//! 0 for occluded, +∞ otherwise).

use std::path::Path;
use std::time::{Duration, Instant};

use glam::Vec3;
use radiant_scene::Mesh;
use radiant_trace::ray::{ErrPoint, Ray, gamma, offset_ray_origin};
use radiant_trace::sampling::{Rng, cosine_hemisphere, triangle_point};
use radiant_trace::triangle::{RayPrep, TriangleBlas};
use rayon::prelude::*;

/// Tiled primary rays from a camera that frames `bounds` from the front and above:
/// `width × height` rays, in 16 × 16 tiles (the order a renderer casts them).
pub fn primary_rays(min: Vec3, max: Vec3, width: u32, height: u32) -> Vec<Ray> {
    let center = (min + max) * 0.5;
    let radius = ((max - min).length() * 0.5).max(1e-6);
    let yfov = 40f32.to_radians();
    let eye = center + Vec3::new(0.3, 0.35, 1.0).normalize() * radius / (yfov * 0.5).sin();
    let forward = (center - eye).normalize();
    let right = forward.cross(Vec3::Y).normalize_or(Vec3::X);
    let up = right.cross(forward);
    let t = (yfov * 0.5).tan();
    let aspect = width as f32 / height.max(1) as f32;
    let mut rays = Vec::with_capacity((width * height) as usize);
    for ty in (0..height).step_by(16) {
        for tx in (0..width).step_by(16) {
            for y in ty..(ty + 16).min(height) {
                for x in tx..(tx + 16).min(width) {
                    let u = (2.0 * (x as f32 + 0.5) / width as f32 - 1.0) * t * aspect;
                    let v = (1.0 - 2.0 * (y as f32 + 0.5) / height as f32) * t;
                    rays.push(Ray::new(eye, forward + right * u + up * v));
                }
            }
        }
    }
    rays
}

/// Cosine-distributed rays leaving random points of the surface (triangles chosen by area),
/// on the side of the triangle's front face, offset by the points' error bounds: the rays of a
/// diffuse bounce.
pub fn bounce_rays(mesh: &Mesh, count: usize, seed: u64) -> Vec<Ray> {
    let tris: Vec<[Vec3; 3]> = mesh
        .triangles()
        .filter(|t| t.iter().all(|&i| (i as usize) < mesh.positions.len()))
        .map(|t| t.map(|i| mesh.positions[i as usize]))
        .collect();
    let mut cdf = Vec::with_capacity(tris.len());
    let mut total = 0.0f64;
    for t in &tris {
        total += 0.5 * (t[1] - t[0]).cross(t[2] - t[0]).length() as f64;
        cdf.push(total);
    }
    if tris.is_empty() || total <= 0.0 {
        return Vec::new();
    }
    let mut rng = Rng::new(seed, 0xb0_0c3);
    (0..count)
        .filter_map(|_| {
            let x = rng.f32() as f64 * total;
            let i = cdf.partition_point(|&c| c <= x).min(tris.len() - 1);
            let t = &tris[i];
            let n = (t[1] - t[0]).cross(t[2] - t[0]).normalize_or_zero();
            if n == Vec3::ZERO {
                return None;
            }
            let (p, b) = triangle_point(t, rng.f32(), rng.f32());
            let err = ((t[0] * b[0]).abs() + (t[1] * b[1]).abs() + (t[2] * b[2]).abs()) * gamma(7);
            let d = cosine_hemisphere(n, rng.f32(), rng.f32());
            let ep = ErrPoint { p, err };
            Some(Ray::new(offset_ray_origin(ep.p, ep.err, n, d), d))
        })
        .collect()
}

/// Reads a ray file.
pub fn read_rays(path: &Path) -> Result<Vec<Ray>, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    if bytes.len() % 24 != 0 {
        return Err(format!(
            "{}: {} bytes is not a whole number of 24-byte ray records",
            path.display(),
            bytes.len()
        ));
    }
    Ok(bytes
        .chunks_exact(24)
        .map(|r| {
            let f =
                |i: usize| f32::from_le_bytes([r[4 * i], r[4 * i + 1], r[4 * i + 2], r[4 * i + 3]]);
            Ray::new(Vec3::new(f(0), f(1), f(2)), Vec3::new(f(3), f(4), f(5)))
        })
        .collect())
}

/// Writes a ray file (the inverse of [`read_rays`]).
pub fn write_rays(path: &Path, rays: &[Ray]) -> Result<(), String> {
    let mut bytes = Vec::with_capacity(rays.len() * 24);
    for r in rays {
        for v in [r.o.x, r.o.y, r.o.z, r.d.x, r.d.y, r.d.z] {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
    }
    std::fs::write(path, bytes).map_err(|e| format!("{}: {e}", path.display()))
}

/// Writes one f32 per ray.
pub fn write_results(path: &Path, results: &[f32]) -> Result<(), String> {
    let bytes: Vec<u8> = results.iter().flat_map(|v| v.to_le_bytes()).collect();
    std::fs::write(path, bytes).map_err(|e| format!("{}: {e}", path.display()))
}

/// Casts `rays`, closest-hit or any-hit, on the current rayon pool, and returns the results and
/// the wall time. Rays with a non-finite origin or direction miss.
pub fn cast(blas: &TriangleBlas, rays: &[Ray], any_hit: bool) -> (Vec<f32>, Duration) {
    let mut out = vec![f32::INFINITY; rays.len()];
    let start = Instant::now();
    out.par_chunks_mut(4096)
        .zip(rays.par_chunks(4096))
        .for_each(|(res, rs)| {
            for (o, r) in res.iter_mut().zip(rs) {
                if !(r.o.is_finite() && r.d.is_finite()) {
                    continue;
                }
                let prep = RayPrep::new(r);
                *o = if any_hit {
                    if blas.occluded(&prep, f32::INFINITY) {
                        0.0
                    } else {
                        f32::INFINITY
                    }
                } else {
                    blas.intersect(&prep, f32::INFINITY)
                        .map_or(f32::INFINITY, |(_, h)| h.t)
                };
            }
        });
    (out, start.elapsed())
}

/// `mesh` repeated on a `k × k × k` grid, each copy offset by its bounding box's size: a way
/// to make a scene of millions of triangles from a real model.
pub fn grid_of_copies(mesh: &Mesh, k: u32) -> Mesh {
    let aabb = mesh.aabb();
    let step = aabb.size() * 1.1;
    let mut out = Mesh::default();
    for i in 0..k {
        for j in 0..k {
            for l in 0..k {
                let off = Vec3::new(i as f32, j as f32, l as f32) * step;
                let base = out.positions.len() as u32;
                out.positions
                    .extend(mesh.positions.iter().map(|p| *p + off));
                out.normals.extend(mesh.normals.iter().copied());
                out.indices.extend(mesh.indices.iter().map(|&x| x + base));
            }
        }
    }
    out
}

/// Writes `mesh`'s positions and triangles as a minimal binary glTF (one mesh, one node, no
/// materials), so that another ray tracer can load exactly the triangles the benchmark built its
/// hierarchy over (a `--grid` of copies included).
pub fn write_glb(path: &Path, mesh: &Mesh) -> Result<(), String> {
    std::fs::write(path, glb_bytes(mesh)).map_err(|e| format!("{}: {e}", path.display()))
}

/// The bytes of [`write_glb`]'s file.
pub fn glb_bytes(mesh: &Mesh) -> Vec<u8> {
    let mut bin = Vec::with_capacity(12 * mesh.positions.len() + 4 * mesh.indices.len());
    for p in &mesh.positions {
        for v in p.to_array() {
            bin.extend_from_slice(&v.to_le_bytes());
        }
    }
    let index_at = bin.len();
    for i in &mesh.indices {
        bin.extend_from_slice(&i.to_le_bytes());
    }
    let (min, max) = mesh.positions.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    let (min, max) = if mesh.positions.is_empty() {
        (Vec3::ZERO, Vec3::ZERO)
    } else {
        (min, max)
    };
    let json = format!(
        concat!(
            r#"{{"asset":{{"version":"2.0","generator":"radiant trace-bench"}},"scene":0,"#,
            r#""scenes":[{{"nodes":[0]}}],"nodes":[{{"mesh":0}}],"#,
            r#""meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}},"indices":1}}]}}],"#,
            r#""buffers":[{{"byteLength":{len}}}],"#,
            r#""bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":{plen},"target":34962}},"#,
            r#"{{"buffer":0,"byteOffset":{ioff},"byteLength":{ilen},"target":34963}}],"#,
            r#""accessors":[{{"bufferView":0,"componentType":5126,"count":{vcount},"type":"VEC3","#,
            r#""min":[{x0:?},{y0:?},{z0:?}],"max":[{x1:?},{y1:?},{z1:?}]}},"#,
            r#"{{"bufferView":1,"componentType":5125,"count":{icount},"type":"SCALAR"}}]}}"#
        ),
        len = bin.len(),
        plen = index_at,
        ioff = index_at,
        ilen = bin.len() - index_at,
        vcount = mesh.positions.len(),
        icount = mesh.indices.len(),
        x0 = min.x,
        y0 = min.y,
        z0 = min.z,
        x1 = max.x,
        y1 = max.y,
        z1 = max.z,
    );
    glb_container(json, bin)
}

/// A binary glTF file: the 12-byte header, then `json` and `bin` as its two chunks, each
/// padded to four bytes (the JSON with spaces, the binary with zeros).
pub fn glb_container(json: String, mut bin: Vec<u8>) -> Vec<u8> {
    let mut json = json.into_bytes();
    json.resize(json.len().next_multiple_of(4), b' ');
    bin.resize(bin.len().next_multiple_of(4), 0);
    let total = 12 + 8 + json.len() + 8 + bin.len();
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json);
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&bin);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use radiant::crates::assets::gltf::load_flattened;

    /// A written model loads back, through the engine's own glTF loader, as the same triangles.
    #[test]
    fn a_written_glb_loads_back_as_the_same_triangles() {
        let cube = Mesh::cube(1.0);
        let mesh = grid_of_copies(&cube, 2);
        let path = std::env::temp_dir().join(format!("radiant-glb-{}.glb", std::process::id()));
        write_glb(&path, &mesh).unwrap();
        let back = load_flattened(&path, None);
        let _ = std::fs::remove_file(&path);
        let (back, warnings) = back.unwrap();
        assert!(warnings.is_empty(), "{warnings:?}");
        let corners = |m: &Mesh| -> Vec<[Vec3; 3]> {
            m.triangles()
                .map(|t| t.map(|i| m.positions[i as usize]))
                .collect()
        };
        assert_eq!(corners(&back), corners(&mesh));
        assert_eq!(corners(&mesh).len(), 8 * 12);
    }
}
