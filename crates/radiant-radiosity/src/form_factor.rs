//! Form factors: the exact differential-area-to-polygon formula (Lambert's, as in Baum,
//! Rushmeier and Winget 1989), and area-to-area factors integrated from it.
//!
//! The form factor `F(dA → P)` from a point `x` with unit normal `n` to a polygon `P` is the
//! fraction of the energy leaving `dA` diffusely that reaches `P`; without occlusion it is
//!
//! `F = 1/(2π) · |Σₖ θₖ · n·Γₖ|`, with `Γₖ = normalize(rₖ × rₖ₊₁)`, `rₖ = vₖ − x`,
//!
//! where `θₖ` is the angle each edge subtends at `x`. The polygon is first clipped to the
//! half-space in front of `dA` (`n·(p − x) ≥ 0`), so the formula stays exact for polygons
//! that cross the receiver's tangent plane, such as two walls meeting at a corner.
//!
//! ```
//! use glam::Vec3;
//! use radiant_radiosity::form_factor::{area_to_area, point_to_polygon};
//!
//! // A point under the centre of a huge square sees almost its whole hemisphere.
//! let big = [Vec3::new(-1e3, 1.0, -1e3), Vec3::new(1e3, 1.0, -1e3), Vec3::new(1e3, 1.0, 1e3), Vec3::new(-1e3, 1.0, 1e3)];
//! assert!((point_to_polygon(Vec3::ZERO, Vec3::Y, &big) - 1.0).abs() < 1e-3);
//!
//! // Two parallel unit squares one unit apart.
//! let a = [Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 1.0), Vec3::new(0.0, 0.0, 1.0)];
//! let b = a.map(|p| p + Vec3::Y);
//! assert!((area_to_area(&a, Vec3::Y, &b, 8) - 0.19982).abs() < 2e-4);
//! ```

use glam::{DVec3, Vec3};

/// The unoccluded form factor from the differential area at `x` with unit normal `n` to the
/// planar polygon `polygon` (3 or more vertices, in order, either winding), in `[0, 1]`.
/// The part of the polygon behind `x`'s tangent plane is clipped away first.
pub fn point_to_polygon(x: Vec3, n: Vec3, polygon: &[Vec3]) -> f64 {
    let x = x.as_dvec3();
    let n = n.as_dvec3();
    if polygon.iter().all(|p| n.dot(p.as_dvec3() - x) <= 0.0) {
        return 0.0;
    }
    let clipped = clip_to_front(x, n, polygon);
    lambert(x, n, &clipped)
}

/// [`point_to_polygon`] for a triangle, without allocating: what the solver calls for every
/// element and patch.
pub fn point_to_triangle(x: Vec3, n: Vec3, triangle: &[Vec3; 3]) -> f64 {
    let x = x.as_dvec3();
    let n = n.as_dvec3();
    let v = triangle.map(|p| p.as_dvec3());
    let side = v.map(|p| n.dot(p - x));
    if side.iter().all(|s| *s <= 0.0) {
        return 0.0;
    }
    if side.iter().all(|s| *s >= 0.0) {
        return lambert(x, n, &v);
    }
    // A triangle cut by a plane keeps 3 or 4 corners.
    let mut out = [DVec3::ZERO; 4];
    let mut len = 0;
    for k in 0..3 {
        let (p, q) = (v[k], v[(k + 1) % 3]);
        let (sp, sq) = (side[k], side[(k + 1) % 3]);
        if sp >= 0.0 {
            out[len] = p;
            len += 1;
        }
        if (sp >= 0.0) != (sq >= 0.0) && len < 4 {
            out[len] = p + (q - p) * (sp / (sp - sq));
            len += 1;
        }
    }
    lambert(x, n, &out[..len])
}

/// Lambert's formula for a polygon wholly in front of `(x, n)`.
fn lambert(x: DVec3, n: DVec3, polygon: &[DVec3]) -> f64 {
    if polygon.len() < 3 {
        return 0.0;
    }
    let mut sum = 0.0;
    for k in 0..polygon.len() {
        let a = polygon[k] - x;
        let b = polygon[(k + 1) % polygon.len()] - x;
        let cross = a.cross(b);
        let len = cross.length();
        if len <= 0.0 {
            continue;
        }
        // atan2 of |a×b| and a·b is accurate for small and nearly straight angles alike.
        let theta = len.atan2(a.dot(b));
        sum += theta * n.dot(cross / len);
    }
    (sum.abs() / (2.0 * std::f64::consts::PI)).clamp(0.0, 1.0)
}

/// The polygon's part with `n·(p − x) ≥ 0` (Sutherland–Hodgman against one plane).
fn clip_to_front(x: DVec3, n: DVec3, polygon: &[Vec3]) -> Vec<DVec3> {
    let mut out = Vec::with_capacity(polygon.len() + 1);
    let side = |p: DVec3| n.dot(p - x);
    for k in 0..polygon.len() {
        let p = polygon[k].as_dvec3();
        let q = polygon[(k + 1) % polygon.len()].as_dvec3();
        let (sp, sq) = (side(p), side(q));
        if sp >= 0.0 {
            out.push(p);
        }
        if (sp >= 0.0) != (sq >= 0.0) {
            let t = sp / (sp - sq);
            out.push(p + (q - p) * t);
        }
    }
    out
}

/// The area of a planar polygon.
pub fn polygon_area(polygon: &[Vec3]) -> f64 {
    let mut sum = DVec3::ZERO;
    let o = polygon[0].as_dvec3();
    for k in 1..polygon.len().saturating_sub(1) {
        sum += (polygon[k].as_dvec3() - o).cross(polygon[k + 1].as_dvec3() - o);
    }
    sum.length() * 0.5
}

/// The unoccluded area-to-area form factor `Fᵢⱼ = (1/Aᵢ) ∫ F(dAᵢ → Pⱼ) dAᵢ` from the convex
/// polygon `from` (unit normal `n`, pointing to the side it emits towards) to `to`: the exact
/// point-to-polygon factor, integrated over `from` by `order × order` Gauss–Legendre points on
/// each triangle of a fan. Converges fast because the integrand is smooth; 8 points a side
/// give five digits for unit squares.
pub fn area_to_area(from: &[Vec3], n: Vec3, to: &[Vec3], order: usize) -> f64 {
    let (nodes, weights) = gauss_legendre(order.clamp(1, 16));
    let o = from[0].as_dvec3();
    let (mut sum, mut area) = (0.0, 0.0);
    for k in 1..from.len() - 1 {
        let (b, c) = (from[k].as_dvec3(), from[k + 1].as_dvec3());
        let tri_area = (b - o).cross(c - o).length() * 0.5;
        // The square [0,1]² onto the triangle by (u, v) ↦ o + u(b − o) + uv(c − b) (Duffy),
        // whose Jacobian is 2·area·u.
        let mut tri_sum = 0.0;
        for (i, &u) in nodes.iter().enumerate() {
            for (j, &v) in nodes.iter().enumerate() {
                let p = o + (b - o) * u + (c - b) * (u * v);
                let f = point_to_polygon(p.as_vec3(), n, to);
                tri_sum += weights[i] * weights[j] * u * f;
            }
        }
        sum += tri_sum * 2.0 * tri_area;
        area += tri_area;
    }
    if area > 0.0 { sum / area } else { 0.0 }
}

/// Gauss–Legendre nodes and weights of `order` points on `[0, 1]` (Newton's method on the
/// Legendre polynomial).
fn gauss_legendre(order: usize) -> (Vec<f64>, Vec<f64>) {
    let mut nodes = Vec::with_capacity(order);
    let mut weights = Vec::with_capacity(order);
    for i in 0..order {
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (order as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=order {
                let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            dp = order as f64 * (x * p1 - p0) / (x * x - 1.0);
            let dx = p1 / dp;
            x -= dx;
            if dx.abs() < 1e-15 {
                break;
            }
        }
        let w = 2.0 / ((1.0 - x * x) * dp * dp);
        nodes.push(0.5 * (1.0 - x));
        weights.push(0.5 * w);
    }
    (nodes, weights)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(origin: Vec3, u: Vec3, v: Vec3) -> [Vec3; 4] {
        [origin, origin + u, origin + u + v, origin + v]
    }

    #[test]
    fn gauss_legendre_integrates_polynomials_exactly() {
        for order in 1..=8 {
            let (x, w) = gauss_legendre(order);
            assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-12);
            // Exact up to degree 2·order − 1.
            let deg = 2 * order - 1;
            let integral: f64 = x.iter().zip(&w).map(|(x, w)| w * x.powi(deg as i32)).sum();
            assert!(
                (integral - 1.0 / (deg as f64 + 1.0)).abs() < 1e-12,
                "order {order}"
            );
        }
    }

    #[test]
    fn parallel_unit_squares_one_apart_give_0_19982() {
        let a = square(Vec3::ZERO, Vec3::X, Vec3::Z);
        let b = a.map(|p| p + Vec3::Y);
        let f = area_to_area(&a, Vec3::Y, &b, 8);
        assert!((f - 0.19982).abs() / 0.19982 < 0.01, "F = {f}");
        assert!((f - 0.19982).abs() < 1e-4, "F = {f}");
    }

    #[test]
    fn perpendicular_unit_squares_sharing_an_edge_give_0_20004() {
        // The floor [0,1]² at y = 0 and the wall x = 0; they share the edge along z.
        let floor = square(Vec3::ZERO, Vec3::X, Vec3::Z);
        let wall = square(Vec3::ZERO, Vec3::Y, Vec3::Z);
        let f = area_to_area(&floor, Vec3::Y, &wall, 12);
        assert!((f - 0.20004).abs() / 0.20004 < 0.01, "F = {f}");
        // Measured: 0.200044.
        assert!((f - 0.20004).abs() < 1e-4, "F = {f}");
    }

    #[test]
    fn reciprocity_holds_for_unequal_polygons() {
        // A 1 × 2 rectangle and a tilted unit square facing it.
        let a = square(Vec3::ZERO, Vec3::X, Vec3::Z * 2.0);
        let b = [
            Vec3::new(0.2, 1.0, 0.0),
            Vec3::new(1.2, 1.3, 0.0),
            Vec3::new(1.2, 1.3, 1.0),
            Vec3::new(0.2, 1.0, 1.0),
        ];
        let nb = (b[1] - b[0]).cross(b[2] - b[0]).normalize();
        let nb = if nb.y < 0.0 { nb } else { -nb };
        let fab = area_to_area(&a, Vec3::Y, &b, 12);
        let fba = area_to_area(&b, nb, &a, 12);
        let (aa, ab) = (polygon_area(&a), polygon_area(&b));
        let (lhs, rhs) = (aa * fab, ab * fba);
        assert!((lhs - rhs).abs() / lhs < 0.01, "A F: {lhs} against {rhs}");
    }

    #[test]
    fn each_row_of_a_closed_box_sums_to_one() {
        // The inside of a 1 × 2 × 3 box: six faces, each with its inward normal.
        let s = Vec3::new(1.0, 2.0, 3.0);
        let faces: [([Vec3; 4], Vec3); 6] = [
            (square(Vec3::ZERO, Vec3::X * s.x, Vec3::Z * s.z), Vec3::Y),
            (
                square(Vec3::Y * s.y, Vec3::X * s.x, Vec3::Z * s.z),
                -Vec3::Y,
            ),
            (square(Vec3::ZERO, Vec3::Y * s.y, Vec3::Z * s.z), Vec3::X),
            (
                square(Vec3::X * s.x, Vec3::Y * s.y, Vec3::Z * s.z),
                -Vec3::X,
            ),
            (square(Vec3::ZERO, Vec3::X * s.x, Vec3::Y * s.y), Vec3::Z),
            (
                square(Vec3::Z * s.z, Vec3::X * s.x, Vec3::Y * s.y),
                -Vec3::Z,
            ),
        ];
        for (i, (from, n)) in faces.iter().enumerate() {
            let row: f64 = faces
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != i)
                .map(|(_, (to, _))| area_to_area(from, *n, to, 10))
                .sum();
            assert!((row - 1.0).abs() < 1e-3, "row {i} sums to {row}");
        }
    }

    #[test]
    fn a_polygon_behind_the_point_or_in_its_plane_has_no_form_factor() {
        let tri = [
            Vec3::new(0.0, -1.0, 0.0),
            Vec3::new(1.0, -1.0, 0.0),
            Vec3::new(0.0, -1.0, 1.0),
        ];
        assert_eq!(point_to_polygon(Vec3::ZERO, Vec3::Y, &tri), 0.0);
        let flat = tri.map(|p| p + Vec3::Y);
        assert!(point_to_polygon(Vec3::new(-1.0, 0.0, -1.0), Vec3::Y, &flat) < 1e-12);
    }

    #[test]
    fn the_triangle_version_agrees_with_the_polygon_one() {
        let tri = [
            Vec3::new(-0.3, 0.4, 0.2),
            Vec3::new(1.0, -0.5, 0.1),
            Vec3::new(0.2, 0.9, -0.7),
        ];
        for (x, n) in [
            (Vec3::ZERO, Vec3::Y),
            (
                Vec3::new(0.1, -0.2, 0.3),
                Vec3::new(0.3, 0.9, 0.1).normalize(),
            ),
            (Vec3::new(2.0, 0.0, 0.0), -Vec3::X),
            (Vec3::new(0.0, 2.0, 0.0), Vec3::Y),
        ] {
            let (a, b) = (point_to_polygon(x, n, &tri), point_to_triangle(x, n, &tri));
            assert!((a - b).abs() < 1e-12, "{a} against {b}");
        }
    }

    #[test]
    fn a_disc_seen_on_axis_matches_its_closed_form() {
        // F(dA → disc of radius r at height h) = r² / (r² + h²), here a 256-gon.
        let (r, h) = (0.7f32, 1.3f32);
        let disc: Vec<Vec3> = (0..256)
            .map(|k| {
                let a = k as f32 / 256.0 * std::f32::consts::TAU;
                Vec3::new(r * a.cos(), h, r * a.sin())
            })
            .collect();
        let f = point_to_polygon(Vec3::ZERO, Vec3::Y, &disc);
        let exact = (r * r / (r * r + h * h)) as f64;
        assert!((f - exact).abs() / exact < 1e-3, "{f} against {exact}");
    }
}
