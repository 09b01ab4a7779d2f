//! Hair: strand assets ([`Strands`]), the component that draws them ([`Hair`]), the fibre's
//! optical parameters ([`Fibre`]) and a fur generator ([`grow_fur`]).
//!
//! A strand is a polyline from root to tip; its radius goes linearly, by arc length, from the
//! asset's root radius to its tip radius. Cubic Bézier strands are tessellated into polylines
//! when they are made ([`Strands::from_bezier`]). The tracers intersect each segment as a
//! round cone capped by spheres at its ends (so consecutive segments share a sphere, and no
//! ray slips between them); the raster passes draw each segment as a camera-facing ribbon of
//! the same width.
//!
//! ```
//! use glam::Vec3;
//! use radiant_scene::{FurSettings, Mesh, grow_fur};
//!
//! let fur = grow_fur(&Mesh::icosphere(1.0, 2), &FurSettings { density: 200.0, ..FurSettings::default() }).unwrap();
//! assert!(fur.strand_count() > 2000); // 200 strands/m² on a sphere of 4π m²
//! assert_eq!(fur.segment_count(), fur.strand_count() * FurSettings::default().segments as usize);
//! ```

use glam::Vec3;
use thiserror::Error;

use crate::{Aabb, Handle, Mesh};

/// The most strands one asset may hold (a guard against a typo in a density).
pub const MAX_STRANDS: usize = 4_000_000;

/// The most segments one strand may have.
pub const MAX_STRAND_SEGMENTS: u32 = 256;

/// Why strands could not be made.
#[derive(Debug, Error, PartialEq)]
pub enum HairError {
    /// A strand has fewer than two points.
    #[error("strand {strand} has {points} point(s); a strand needs at least 2")]
    ShortStrand {
        /// The strand's index.
        strand: usize,
        /// How many points it has.
        points: usize,
    },
    /// A point is NaN or infinite.
    #[error("strand {strand}, point {point} is not finite")]
    NonFinite {
        /// The strand's index.
        strand: usize,
        /// The point's index in the strand.
        point: usize,
    },
    /// The radii are not usable.
    #[error(
        "strand radii must be finite, the root's above 0 and the tip's at least 0 (root {root}, tip {tip})"
    )]
    BadRadius {
        /// The root radius given.
        root: f32,
        /// The tip radius given.
        tip: f32,
    },
    /// Per-strand colours do not match the strands.
    #[error("{got} strand colour(s) for {expected} strand(s)")]
    ColorCount {
        /// The number of strands.
        expected: usize,
        /// The number of colours given.
        got: usize,
    },
    /// A per-strand colour is negative or not finite.
    #[error("strand {strand}'s colour is negative or not finite")]
    BadColor {
        /// The strand's index.
        strand: usize,
    },
    /// A Bézier strand's control points are not 3k + 1 for some k ≥ 1.
    #[error("Bézier strand {strand} has {points} control points; it needs 3k + 1 (k ≥ 1)")]
    BezierPoints {
        /// The strand's index.
        strand: usize,
        /// How many control points it has.
        points: usize,
    },
    /// A generator setting is out of its range.
    #[error("fur setting `{name}` is {value}; {expected}")]
    BadSetting {
        /// The setting's name.
        name: &'static str,
        /// Its value.
        value: f32,
        /// What it must be.
        expected: &'static str,
    },
    /// More strands than [`MAX_STRANDS`].
    #[error("{count} strands asked for; at most {MAX_STRANDS} fit in one asset")]
    TooManyStrands {
        /// How many were asked for.
        count: usize,
    },
}

/// A strand asset: polylines from root to tip, with a radius at each point and an optional
/// colour per strand. Made only through its constructors, which validate it.
#[derive(Clone, Debug, PartialEq)]
pub struct Strands {
    points: Vec<Vec3>,
    radii: Vec<f32>,
    starts: Vec<u32>,
    colors: Option<Vec<Vec3>>,
    root_radius: f32,
    tip_radius: f32,
}

/// One segment of a strand, as the passes draw it: a round cone from `p0` (radius `r0`) to
/// `p1` (radius `r1`), capped by spheres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StrandSegment {
    /// The end nearer the root.
    pub p0: Vec3,
    /// The end nearer the tip.
    pub p1: Vec3,
    /// The radius at `p0`.
    pub r0: f32,
    /// The radius at `p1`.
    pub r1: f32,
    /// The strand it belongs to.
    pub strand: u32,
}

impl Strands {
    /// Strands from polylines (root first), the radius going linearly by arc length from
    /// `root_radius` to `tip_radius`.
    pub fn new(
        polylines: Vec<Vec<Vec3>>,
        root_radius: f32,
        tip_radius: f32,
    ) -> Result<Self, HairError> {
        if !(root_radius.is_finite() && tip_radius.is_finite())
            || root_radius <= 0.0
            || tip_radius < 0.0
        {
            return Err(HairError::BadRadius {
                root: root_radius,
                tip: tip_radius,
            });
        }
        if polylines.len() > MAX_STRANDS {
            return Err(HairError::TooManyStrands {
                count: polylines.len(),
            });
        }
        let total: usize = polylines.iter().map(Vec::len).sum();
        let mut points = Vec::with_capacity(total);
        let mut radii = Vec::with_capacity(total);
        let mut starts = Vec::with_capacity(polylines.len() + 1);
        for (s, line) in polylines.into_iter().enumerate() {
            if line.len() < 2 {
                return Err(HairError::ShortStrand {
                    strand: s,
                    points: line.len(),
                });
            }
            if let Some(point) = line.iter().position(|p| !p.is_finite()) {
                return Err(HairError::NonFinite { strand: s, point });
            }
            starts.push(points.len() as u32);
            let mut along = Vec::with_capacity(line.len());
            let mut length = 0.0f32;
            for (k, p) in line.iter().enumerate() {
                if k > 0 {
                    length += p.distance(line[k - 1]);
                }
                along.push(length);
            }
            for (p, a) in line.iter().zip(along) {
                let f = if length > 0.0 { a / length } else { 0.0 };
                points.push(*p);
                radii.push(root_radius + (tip_radius - root_radius) * f);
            }
        }
        starts.push(points.len() as u32);
        Ok(Self {
            points,
            radii,
            starts,
            colors: None,
            root_radius,
            tip_radius,
        })
    }

    /// Strands from cubic Bézier curves: each strand's control points are `3k + 1`
    /// (`k` consecutive cubics sharing their ends), each cubic tessellated into `steps`
    /// segments.
    pub fn from_bezier(
        curves: &[Vec<Vec3>],
        steps: u32,
        root_radius: f32,
        tip_radius: f32,
    ) -> Result<Self, HairError> {
        let steps = steps.clamp(1, MAX_STRAND_SEGMENTS);
        let mut lines = Vec::with_capacity(curves.len());
        for (s, c) in curves.iter().enumerate() {
            if c.len() < 4 || (c.len() - 1) % 3 != 0 {
                return Err(HairError::BezierPoints {
                    strand: s,
                    points: c.len(),
                });
            }
            let mut line = vec![c[0]];
            for piece in c.windows(4).step_by(3) {
                for k in 1..=steps {
                    let t = k as f32 / steps as f32;
                    let u = 1.0 - t;
                    line.push(
                        piece[0] * (u * u * u)
                            + piece[1] * (3.0 * u * u * t)
                            + piece[2] * (3.0 * u * t * t)
                            + piece[3] * (t * t * t),
                    );
                }
            }
            lines.push(line);
        }
        Self::new(lines, root_radius, tip_radius)
    }

    /// The same strands with a colour each (linear RGB, replacing the [`Fibre`]'s colour).
    pub fn with_colors(mut self, colors: Vec<Vec3>) -> Result<Self, HairError> {
        if colors.len() != self.strand_count() {
            return Err(HairError::ColorCount {
                expected: self.strand_count(),
                got: colors.len(),
            });
        }
        if let Some(strand) = colors
            .iter()
            .position(|c| !c.is_finite() || c.min_element() < 0.0)
        {
            return Err(HairError::BadColor { strand });
        }
        self.colors = Some(colors);
        Ok(self)
    }

    /// How many strands there are.
    pub fn strand_count(&self) -> usize {
        self.starts.len() - 1
    }

    /// How many segments there are (points less one, per strand).
    pub fn segment_count(&self) -> usize {
        self.points.len() - self.strand_count()
    }

    /// Strand `i`'s points, root first.
    pub fn strand(&self, i: usize) -> &[Vec3] {
        &self.points[self.starts[i] as usize..self.starts[i + 1] as usize]
    }

    /// Strand `i`'s own colour, where the asset has colours.
    pub fn color(&self, i: usize) -> Option<Vec3> {
        self.colors.as_ref().map(|c| c[i])
    }

    /// Whether the strands have colours of their own.
    pub fn has_colors(&self) -> bool {
        self.colors.is_some()
    }

    /// The radius at the roots.
    pub fn root_radius(&self) -> f32 {
        self.root_radius
    }

    /// The radius at the tips.
    pub fn tip_radius(&self) -> f32 {
        self.tip_radius
    }

    /// Every segment, strand by strand, root to tip.
    pub fn segments(&self) -> impl Iterator<Item = StrandSegment> + '_ {
        (0..self.strand_count()).flat_map(move |s| {
            let (a, b) = (self.starts[s] as usize, self.starts[s + 1] as usize);
            (a..b - 1).map(move |k| StrandSegment {
                p0: self.points[k],
                p1: self.points[k + 1],
                r0: self.radii[k],
                r1: self.radii[k + 1],
                strand: s as u32,
            })
        })
    }

    /// The bounds of every point, grown by the root radius.
    pub fn bounds(&self) -> Aabb {
        let b = Aabb::from_points(&self.points);
        let r = Vec3::splat(self.root_radius.max(self.tip_radius));
        Aabb {
            min: b.min - r,
            max: b.max + r,
        }
    }
}

/// A fibre's optics, shared by every pass. The raster passes and Whitted use Kajiya-Kay
/// (`color`, `specular`, `exponent`); the path tracer uses Chiang et al.'s hair BSDF
/// (`color` as the fibre's colour after multiple scattering, the two roughnesses, the
/// scale tilt and the index of refraction).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fibre {
    /// Linear RGB colour of the fibre (strands' own colours replace it).
    pub color: Vec3,
    /// Kajiya-Kay's specular colour.
    pub specular: Vec3,
    /// Kajiya-Kay's specular exponent.
    pub exponent: f32,
    /// Longitudinal roughness β_m, in (0, 1].
    pub longitudinal_roughness: f32,
    /// Azimuthal roughness β_n, in (0, 1].
    pub azimuthal_roughness: f32,
    /// The tilt of the cuticle's scales, radians (about 2°).
    pub scale_tilt: f32,
    /// The fibre's index of refraction (1.55 for keratin).
    pub ior: f32,
}

impl Default for Fibre {
    /// Brown hair: colour (0.30, 0.17, 0.08), specular 0.25 with exponent 60, roughnesses
    /// 0.3, a 2° tilt and η = 1.55.
    fn default() -> Self {
        Self {
            color: Vec3::new(0.30, 0.17, 0.08),
            specular: Vec3::splat(0.25),
            exponent: 60.0,
            longitudinal_roughness: 0.3,
            azimuthal_roughness: 0.3,
            scale_tilt: 2f32.to_radians(),
            ior: 1.55,
        }
    }
}

impl Fibre {
    /// The parameters made safe: colours non-negative and finite, the exponent at least 0,
    /// roughnesses in [0.01, 1], the tilt within ±10° and η in [1, 3].
    pub fn sanitized(&self) -> Self {
        let colour = |c: Vec3| {
            if c.is_finite() {
                c.max(Vec3::ZERO)
            } else {
                Vec3::ZERO
            }
        };
        let clamp = |x: f32, lo: f32, hi: f32, fallback: f32| {
            if x.is_finite() {
                x.clamp(lo, hi)
            } else {
                fallback
            }
        };
        let d = Fibre::default();
        Self {
            color: colour(self.color),
            specular: colour(self.specular),
            exponent: clamp(self.exponent, 0.0, 1e4, d.exponent),
            longitudinal_roughness: clamp(self.longitudinal_roughness, 0.01, 1.0, 0.3),
            azimuthal_roughness: clamp(self.azimuthal_roughness, 0.01, 1.0, 0.3),
            scale_tilt: clamp(self.scale_tilt, -0.175, 0.175, d.scale_tilt),
            ior: clamp(self.ior, 1.0, 3.0, d.ior),
        }
    }
}

/// The component that makes an entity hairy: its strands (in the entity's local space) and
/// their fibre. An entity may have a mesh as well; the strands are drawn beside it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hair {
    /// The strand asset.
    pub strands: Handle<Strands>,
    /// The fibre's optics.
    pub fibre: Fibre,
}

/// How [`grow_fur`] grows strands on a mesh.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FurSettings {
    /// Strands per unit of surface area.
    pub density: f32,
    /// Each strand's length.
    pub length: f32,
    /// How far each strand's length varies, as a fraction of `length` (0 to 1).
    pub length_jitter: f32,
    /// Segments per strand.
    pub segments: u32,
    /// How much a strand turns along its length, in radians per unit length.
    pub curl: f32,
    /// How far a root's direction leans from the surface normal at random (0: along the
    /// normal; 1: up to 45°).
    pub jitter: f32,
    /// How far each strand droops under gravity (−Y in the entity's space), as a fraction of
    /// its length.
    pub droop: f32,
    /// The radius at the root.
    pub root_radius: f32,
    /// The radius at the tip.
    pub tip_radius: f32,
    /// The random seed: the same seed and mesh give the same strands.
    pub seed: u64,
}

impl Default for FurSettings {
    /// 1 000 strands per unit area, 0.25 long (±20 %), 4 segments, a little curl and jitter,
    /// no droop, radius 0.004 at the root to 0.001 at the tip.
    fn default() -> Self {
        Self {
            density: 1000.0,
            length: 0.25,
            length_jitter: 0.2,
            segments: 4,
            curl: 1.0,
            jitter: 0.3,
            droop: 0.0,
            root_radius: 0.004,
            tip_radius: 0.001,
            seed: 1,
        }
    }
}

impl FurSettings {
    fn check(&self) -> Result<(), HairError> {
        let bad = |name, value: f32, ok: bool, expected| {
            if ok && value.is_finite() {
                Ok(())
            } else {
                Err(HairError::BadSetting {
                    name,
                    value,
                    expected,
                })
            }
        };
        bad("density", self.density, self.density >= 0.0, "at least 0")?;
        bad("length", self.length, self.length > 0.0, "above 0")?;
        bad(
            "length_jitter",
            self.length_jitter,
            (0.0..=1.0).contains(&self.length_jitter),
            "from 0 to 1",
        )?;
        bad(
            "segments",
            self.segments as f32,
            (1..=MAX_STRAND_SEGMENTS).contains(&self.segments),
            "from 1 to 256",
        )?;
        bad("curl", self.curl, true, "finite")?;
        bad(
            "jitter",
            self.jitter,
            (0.0..=1.0).contains(&self.jitter),
            "from 0 to 1",
        )?;
        bad("droop", self.droop, true, "finite")?;
        Ok(())
    }
}

/// A small deterministic generator (SplitMix64).
struct SplitMix(u64);

impl SplitMix {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    fn f32(&mut self) -> f32 {
        (self.next() >> 40) as f32 / (1u64 << 24) as f32
    }

    fn unit(&mut self) -> Vec3 {
        let z = 2.0 * self.f32() - 1.0;
        let phi = std::f32::consts::TAU * self.f32();
        let r = (1.0 - z * z).max(0.0).sqrt();
        Vec3::new(r * phi.cos(), r * phi.sin(), z)
    }
}

/// Grows fur on a triangle mesh, in the mesh's space: `density` strands per unit area, placed
/// uniformly over the triangles, each leaving its root along the interpolated normal (leaning
/// by `jitter`), turning by `curl` about an axis of its own and drooping by `droop`. The same
/// mesh and settings always give the same strands; strand `i`'s parameters depend only on the
/// seed and the order of the triangles.
pub fn grow_fur(mesh: &Mesh, settings: &FurSettings) -> Result<Strands, HairError> {
    settings.check()?;
    let tris: Vec<[usize; 3]> = mesh
        .indices
        .chunks_exact(3)
        .map(|t| [t[0] as usize, t[1] as usize, t[2] as usize])
        .filter(|t| t.iter().all(|&i| i < mesh.positions.len()))
        .collect();
    let area = |t: &[usize; 3]| {
        let [a, b, c] = t.map(|i| mesh.positions[i]);
        0.5 * (b - a).cross(c - a).length()
    };
    let expected: f64 =
        tris.iter().map(|t| f64::from(area(t))).sum::<f64>() * f64::from(settings.density);
    if expected > MAX_STRANDS as f64 {
        return Err(HairError::TooManyStrands {
            count: expected as usize,
        });
    }
    let mut rng = SplitMix(settings.seed ^ 0x6A09_E667_F3BC_C908);
    let mut lines = Vec::with_capacity(expected.ceil() as usize + tris.len());
    let mut carry = 0.0f64;
    for t in &tris {
        // Whole strands per triangle, the fraction carried on, so the total is exact.
        carry += f64::from(area(t)) * f64::from(settings.density);
        let count = carry.floor();
        carry -= count;
        let [a, b, c] = t.map(|i| mesh.positions[i]);
        let [na, nb, nc] = t.map(|i| mesh.normals.get(i).copied().unwrap_or(Vec3::ZERO));
        let face = (b - a).cross(c - a).normalize_or(Vec3::Y);
        for _ in 0..count as usize {
            let (mut u, mut v) = (rng.f32(), rng.f32());
            if u + v > 1.0 {
                (u, v) = (1.0 - u, 1.0 - v);
            }
            let root = a + (b - a) * u + (c - a) * v;
            let n = (na * (1.0 - u - v) + nb * u + nc * v).normalize_or(face);
            lines.push(grow_strand(root, n, settings, &mut rng));
        }
    }
    Strands::new(lines, settings.root_radius, settings.tip_radius)
}

/// One strand from `root`, leaving along `n`.
fn grow_strand(root: Vec3, n: Vec3, s: &FurSettings, rng: &mut SplitMix) -> Vec<Vec3> {
    let lean = s.jitter * std::f32::consts::FRAC_PI_4;
    let mut dir = (n + rng.unit() * lean.tan()).normalize_or(n);
    let axis = dir.any_orthonormal_vector().lerp(rng.unit(), 0.5);
    let axis = (axis - dir * axis.dot(dir)).normalize_or(dir.any_orthonormal_vector());
    let length = s.length * (1.0 + s.length_jitter * (2.0 * rng.f32() - 1.0));
    let step = length / s.segments as f32;
    let turn = glam::Quat::from_axis_angle(axis, s.curl * step);
    let mut line = Vec::with_capacity(s.segments as usize + 1);
    let mut p = root;
    line.push(p);
    for _ in 0..s.segments {
        let bent = (dir + Vec3::NEG_Y * s.droop).normalize_or(dir);
        p += bent * step;
        line.push(p);
        dir = turn * dir;
    }
    line
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn radii_go_from_root_to_tip_by_arc_length() {
        let s = Strands::new(
            vec![vec![Vec3::ZERO, Vec3::X, Vec3::new(3.0, 0.0, 0.0)]],
            0.4,
            0.1,
        )
        .unwrap();
        let seg: Vec<_> = s.segments().collect();
        assert_eq!(seg.len(), 2);
        assert_eq!(seg[0].r0, 0.4);
        assert!((seg[1].r1 - 0.1).abs() < 1e-6, "{}", seg[1].r1);
        assert!((seg[0].r1 - 0.3).abs() < 1e-6, "{}", seg[0].r1);
        assert_eq!(seg[1].r0, seg[0].r1);
    }

    #[test]
    fn bad_strands_are_refused_with_what_is_wrong() {
        let ok = vec![Vec3::ZERO, Vec3::Y];
        assert_eq!(
            Strands::new(vec![ok.clone(), vec![Vec3::ZERO]], 0.1, 0.1),
            Err(HairError::ShortStrand {
                strand: 1,
                points: 1
            })
        );
        assert_eq!(
            Strands::new(vec![vec![Vec3::ZERO, Vec3::NAN]], 0.1, 0.1),
            Err(HairError::NonFinite {
                strand: 0,
                point: 1
            })
        );
        assert!(matches!(
            Strands::new(vec![ok.clone()], 0.0, 0.1),
            Err(HairError::BadRadius { .. })
        ));
        let s = Strands::new(vec![ok], 0.1, 0.0).unwrap();
        assert_eq!(
            s.clone().with_colors(vec![]),
            Err(HairError::ColorCount {
                expected: 1,
                got: 0
            })
        );
        assert_eq!(
            s.with_colors(vec![Vec3::new(-1.0, 0.0, 0.0)]),
            Err(HairError::BadColor { strand: 0 })
        );
        assert!(matches!(
            Strands::from_bezier(&[vec![Vec3::ZERO; 5]], 4, 0.1, 0.1),
            Err(HairError::BezierPoints {
                strand: 0,
                points: 5
            })
        ));
    }

    #[test]
    fn bezier_strands_pass_through_their_end_points() {
        let c = vec![
            Vec3::ZERO,
            Vec3::Y,
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::X,
            Vec3::new(2.0, -1.0, 0.0),
            Vec3::new(3.0, -1.0, 0.0),
            Vec3::new(3.0, 0.0, 0.0),
        ];
        let s = Strands::from_bezier(&[c], 8, 0.1, 0.1).unwrap();
        let line = s.strand(0);
        assert_eq!(line.len(), 17);
        assert_eq!(line[0], Vec3::ZERO);
        assert!(line[8].distance(Vec3::X) < 1e-6);
        assert!(line[16].distance(Vec3::new(3.0, 0.0, 0.0)) < 1e-6);
    }

    #[test]
    fn fur_is_as_dense_as_asked_and_the_same_for_a_seed() {
        let mesh = Mesh::plane(2.0, 2.0, 1);
        let s = FurSettings {
            density: 500.0,
            ..FurSettings::default()
        };
        let a = grow_fur(&mesh, &s).unwrap();
        assert_eq!(a.strand_count(), 2000);
        assert_eq!(a, grow_fur(&mesh, &s).unwrap());
        let b = grow_fur(&mesh, &FurSettings { seed: 2, ..s }).unwrap();
        assert_ne!(a, b);
        // Every root lies on the plane, and every strand leaves it upwards.
        for i in 0..a.strand_count() {
            let line = a.strand(i);
            assert!(line[0].y.abs() < 1e-6 && line[0].x.abs() <= 1.0 + 1e-6);
            assert!(line[1].y > 0.0, "strand {i} grows into the plane");
        }
    }

    #[test]
    fn fur_settings_out_of_range_are_named() {
        let mesh = Mesh::plane(1.0, 1.0, 1);
        for (s, name) in [
            (
                FurSettings {
                    density: f32::NAN,
                    ..FurSettings::default()
                },
                "density",
            ),
            (
                FurSettings {
                    length: 0.0,
                    ..FurSettings::default()
                },
                "length",
            ),
            (
                FurSettings {
                    segments: 0,
                    ..FurSettings::default()
                },
                "segments",
            ),
        ] {
            match grow_fur(&mesh, &s) {
                Err(HairError::BadSetting { name: n, .. }) => assert_eq!(n, name),
                other => panic!("{name}: {other:?}"),
            }
        }
        let dense = FurSettings {
            density: 1e9,
            ..FurSettings::default()
        };
        assert!(matches!(
            grow_fur(&mesh, &dense),
            Err(HairError::TooManyStrands { .. })
        ));
    }
}
