//! The differential test: seeded random scenes, each rendered through every pair of paths that
//! must agree, so that a defect no hand-made test scene shows is found by a test.
//!
//! A seed makes one scene directory under `target/tmp/differential/seed-N/`: a scene file
//! (`scene.toml`) and the glTF models it places (triangle soups, closed boxes without normals,
//! a textured and vertex-coloured sphere, or one with vertex colours and no material). The scene is loaded as `radiant render` loads it, so
//! the failing directory *is* the reproduction. Seeds take turns among three kinds of scene:
//!
//! | kind | holds | pairs compared | tolerance |
//! |---|---|---|---|
//! | models | 2–5 objects of every kind above and the procedural shapes, a floor (sometimes 80 × the scene, seen at a grazing angle), transforms with random, axis-aligned and 10⁻⁷-off-axis rotations, mirroring, non-uniform scale and parent chains 4 deep; both BRDF families; 1–3 lights of every type with random, axis-aligned or nearly axis-aligned directions, and ambient light | each raster model (flat, Gouraud, Phong) on the GPU, shadow maps on, against `--backend cpu` (the same model at the ray's hit, shadow rays for shadows), per pixel | per-pixel error ≤ 0.25 on all but 2 % of the pixels; mean error ≤ 0.05 |
//! | convex | one convex object (sphere, icosphere, box, or the textured vertex-coloured sphere), large in the frame, both families, direct lights and the ambient environment | Phong on the GPU and on the CPU, each at twice the size box-filtered down (so that silhouettes are covered as the path tracer covers them), against the path tracer (256 spp), on the 4 × 4 blocks inside the object's silhouette in both images (at least 30 of the 300, or the seed is skipped) | means ≤ 4 %; error ≤ 0.2 on all but 3 % of those blocks |
//! | diffuse | a floor, 1–3 boxes rotated about several axes (some without normals, some half sunk into the floor), an emissive quad and sometimes a point light, all Lambertian | radiosity against the path tracer (256 spp) | means ≤ 10 %; on 4 × 4 blocks, error ≤ 0.35 on all but 8 % |
//!
//! The per-pixel error is `hdr_stats`'s: the largest channel's `|a − b| / (b + floor)`, the
//! floor a tenth of the reference image's mean. Every scene is placed at a random offset from
//! the origin (up to 100 × its size) at a random scale from 10⁻³ to 10⁴, lights scaled with it.
//!
//! A failing seed writes both images (`.exr`) and the difference (`.png`, white at 25 %) into
//! its directory and prints the command that reproduces it. CI runs `RADIANT_DIFF_SEEDS`
//! seeds (default 12: four of each kind); `RADIANT_DIFF_SEED=N` runs seed N alone.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use radiant::crates::raster::testing::{hdr_stats, renderer_or_skip};
use radiant::glam::{Quat, Vec3};
use radiant::image::Rgba32FImage;
use radiant::{
    Backend, DefaultLights, FrameSettings, Integrator, LoadOptions, LoadedWorld, Renderer, Shading,
    TraceSettings, load_world,
};
use radiant_testdata::gltf_writer::{Accessor, GltfWriter};
use radiant_testdata::rng::SplitMix64;

const SIZE: (u32, u32) = (80, 60);

/// The shared seeded generator, with the draws a scene is made of.
struct Rng(SplitMix64);

impl Rng {
    /// Uniform in [0, 1).
    fn f(&mut self) -> f32 {
        self.0.next_f32()
    }
    fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.f()
    }
    fn below(&mut self, n: u32) -> u32 {
        self.0.below(u64::from(n)) as u32
    }
    fn chance(&mut self, p: f32) -> bool {
        self.f() < p
    }
    /// Uniform on the unit sphere.
    fn unit(&mut self) -> Vec3 {
        let z = self.range(-1.0, 1.0);
        let phi = self.range(0.0, std::f32::consts::TAU);
        let r = (1.0 - z * z).max(0.0).sqrt();
        Vec3::new(r * phi.cos(), z, r * phi.sin())
    }
    /// Uniform in the box from `lo` to `hi`.
    fn point(&mut self, lo: Vec3, hi: Vec3) -> Vec3 {
        Vec3::new(
            self.range(lo.x, hi.x),
            self.range(lo.y, hi.y),
            self.range(lo.z, hi.z),
        )
    }
    fn color(&mut self) -> Vec3 {
        Vec3::new(
            self.range(0.1, 0.9),
            self.range(0.1, 0.9),
            self.range(0.1, 0.9),
        )
    }
    /// One of the six axis directions.
    fn axis(&mut self) -> Vec3 {
        let a = [Vec3::X, Vec3::Y, Vec3::Z][self.below(3) as usize];
        if self.chance(0.5) { a } else { -a }
    }
    /// A direction that is random, along an axis, or 10⁻⁷ off one (as quaternions give them).
    fn direction(&mut self) -> Vec3 {
        match self.below(3) {
            0 => self.unit(),
            1 => self.axis(),
            _ => {
                let a = self.axis();
                (a + 1e-7 * self.unit()).normalize()
            }
        }
    }
    /// A rotation that is random, a multiple of 90° about an axis, or that times 10⁻⁷ rad.
    fn rotation(&mut self) -> Quat {
        let quarter = |r: &mut Rng| {
            Quat::from_axis_angle(r.axis(), r.below(4) as f32 * std::f32::consts::FRAC_PI_2)
        };
        match self.below(3) {
            0 => Quat::from_axis_angle(self.unit(), self.range(0.0, std::f32::consts::TAU)),
            1 => quarter(self),
            _ => quarter(self) * Quat::from_axis_angle(self.unit(), 1e-7),
        }
    }
}

/// A float for TOML (Rust's shortest round-trip form, which TOML reads back exactly).
fn num(x: f32) -> String {
    format!("{x:?}")
}

fn v3(v: Vec3) -> String {
    format!("[{}, {}, {}]", num(v.x), num(v.y), num(v.z))
}

fn quat(q: Quat) -> String {
    format!(
        "{{ quat = [{}, {}, {}, {}] }}",
        num(q.x),
        num(q.y),
        num(q.z),
        num(q.w)
    )
}

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Kind {
    Models,
    Convex,
    Diffuse,
}

/// A generated scene: its directory and file, and what kind it is.
struct Generated {
    seed: u64,
    kind: Kind,
    dir: PathBuf,
    file: PathBuf,
    /// One line on what it holds (printed with every result).
    summary: String,
}

/// Scene-building state: the TOML so far and the models written beside it.
struct Builder<'a> {
    rng: &'a mut Rng,
    dir: &'a Path,
    toml: String,
    /// The scene's scale and where its origin lies.
    scale: f32,
    origin: Vec3,
    entities: usize,
    summary: Vec<String>,
    /// Whether its textured spheres are finely tessellated.
    fine: bool,
}

/// The glTF objects radiant's procedural shapes lack.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum ModelKind {
    /// Random triangles, both windings, no normals, double-sided.
    Soup,
    /// A closed unit cube, each face its own four vertices wound outwards, no normals.
    Box,
    /// A UV sphere with a base-colour texture, a metallic-roughness texture and vertex
    /// colours (or, a third of the time, vertex colours and no material at all).
    TexturedSphere,
}

impl Builder<'_> {
    fn at(&self, unit: Vec3) -> Vec3 {
        self.origin + self.scale * unit
    }

    /// A material table: empirical or glTF. `diffuse_only`: Lambertian (ks 0, ka = kd).
    fn material(&mut self, diffuse_only: bool, ambient_matches: bool) -> String {
        let name = format!("m{}", self.entities);
        let kd = self.rng.color();
        let mut s = format!("\n[materials.{name}]\n");
        if diffuse_only || self.rng.chance(0.5) {
            // The raster passes light the empirical family's ambient term with ka; the path
            // tracer with the BRDF. They agree only for ka = kd and no specular lobe.
            let glossy = !diffuse_only && !ambient_matches;
            let _ = writeln!(s, "kd = {}\nka = {}", v3(kd), v3(kd));
            if glossy {
                let _ = writeln!(
                    s,
                    "ks = {}\nshininess = {}\nlobe = \"{}\"",
                    num(self.rng.range(0.05, 0.6)),
                    num(self.rng.range(4.0, 120.0)),
                    if self.rng.chance(0.5) {
                        "phong"
                    } else {
                        "blinn-phong"
                    }
                );
            } else {
                s.push_str("ks = 0.0\n");
            }
        } else {
            let metallic = match self.rng.below(3) {
                0 => 0.0,
                1 => 1.0,
                _ => self.rng.f(),
            };
            let _ = writeln!(
                s,
                "brdf = \"gltf\"\nbase_color = {}\nmetallic = {}\nroughness = {}",
                v3(kd),
                num(metallic),
                num(self.rng.range(0.25, 1.0))
            );
        }
        self.toml.push_str(&s);
        name
    }

    /// A glTF model of `kind` in unit space, with a glTF material; returns its file name.
    fn model(&mut self, kind: ModelKind, diffuse_only: bool) -> String {
        let name = format!("model{}.gltf", self.entities);
        let mut w = GltfWriter::new("radiant differential test");
        let base = self.rng.color();
        // Roughness (factor × texture) from 0.25 up: sharper highlights of the point lights
        // alias in the centre-sampled raster passes, which is not what is tested here.
        let (metallic, roughness) = if diffuse_only {
            (0.0, 1.0)
        } else {
            (
                if self.rng.chance(0.5) { 0.0 } else { 1.0 },
                self.rng.range(0.5, 1.0),
            )
        };
        // Diffuse-only scenes drop the dielectric's specular layer (KHR_materials_specular 0).
        let specular = if diffuse_only {
            r#","extensions":{"KHR_materials_specular":{"specularFactor":0}}"#
        } else {
            ""
        };
        if diffuse_only {
            w.extensions_used.push("KHR_materials_specular".into());
        }
        let pbr = |extra: &str| {
            format!(
                r#""pbrMetallicRoughness":{{"baseColorFactor":[{},{},{},1],"metallicFactor":{metallic},"roughnessFactor":{roughness}{extra}}}"#,
                base.x, base.y, base.z
            )
        };
        let (positions, indices, extra, double_sided) = match kind {
            ModelKind::Soup => {
                let n = 4 + self.rng.below(10);
                let mut p = Vec::new();
                for _ in 0..n {
                    let c = Vec3::new(
                        self.rng.range(-0.6, 0.6),
                        self.rng.range(-0.6, 0.6),
                        self.rng.range(-0.6, 0.6),
                    );
                    for _ in 0..3 {
                        p.push(c + 0.45 * self.rng.unit());
                    }
                }
                let i: Vec<u32> = (0..p.len() as u32).collect();
                (p, i, None, true)
            }
            ModelKind::Box => {
                let (p, i) = cube_faces();
                (p, i, None, false)
            }
            ModelKind::TexturedSphere => {
                // Fine where it is compared with the path tracer: on a coarse sphere the
                // terminator (shading normals lit, the faces not) is where they differ.
                let (segments, rings) = if self.fine { (64, 32) } else { (24, 12) };
                let (p, i, uv, colors) = uv_sphere(segments, rings);
                (p, i, Some((uv, colors)), false)
            }
        };
        let positions_acc = w.accessor(Accessor::vec3_f32(
            &positions.iter().map(|p| p.to_array()).collect::<Vec<_>>(),
        ));
        let indices_acc = w.accessor(Accessor::indices(&indices));
        let mut attributes = format!(r#""POSITION":{positions_acc}"#);
        // A third of the textured spheres come without a material: vertex colours under
        // glTF's default material (white, metallic 1, roughness 1), as BoxVertexColors has.
        let bare = kind == ModelKind::TexturedSphere && !diffuse_only && self.rng.chance(0.33);
        let material = match extra {
            Some((_, colors)) if bare => {
                let color_acc = w.accessor(Accessor::floats(&colors));
                let _ = write!(attributes, r#","COLOR_0":{color_acc}"#);
                None
            }
            Some((uv, colors)) => {
                let uv_acc = w.accessor(Accessor::floats(&uv));
                let color_acc = w.accessor(Accessor::floats(&colors));
                let _ = write!(
                    attributes,
                    r#","TEXCOORD_0":{uv_acc},"COLOR_0":{color_acc}"#
                );
                let base_png = w.png_image(&texture_png(self.rng.below(1000), false));
                let mr_png = w.png_image(&texture_png(self.rng.below(1000), true));
                let sampler = w.sampler(r#"{"magFilter":9729,"minFilter":9987}"#);
                let base_tex =
                    w.texture(&format!(r#"{{"source":{base_png},"sampler":{sampler}}}"#));
                let mr_tex = w.texture(&format!(r#"{{"source":{mr_png},"sampler":{sampler}}}"#));
                let maps = format!(
                    r#","baseColorTexture":{{"index":{base_tex}}},"metallicRoughnessTexture":{{"index":{mr_tex}}}"#
                );
                Some(w.material(&format!("{{{}{specular}}}", pbr(&maps))))
            }
            None => Some(w.material(&format!(
                r#"{{{},"doubleSided":{double_sided}{specular}}}"#,
                pbr("")
            ))),
        };
        let material = material.map_or(String::new(), |m| format!(r#","material":{m}"#));
        let mesh = w.mesh(&format!(
            r#"{{"attributes":{{{attributes}}},"indices":{indices_acc}{material}}}"#
        ));
        w.node(&format!(r#"{{"mesh":{mesh}}}"#));
        w.write_gltf(self.dir, name.trim_end_matches(".gltf"));
        name
    }

    /// An entity: a procedural `mesh = …` (with a material of its own) or a `model`.
    /// `parent`: the name of the entity it hangs from (its transform then is relative).
    fn entity(
        &mut self,
        geometry: &str,
        material: Option<&str>,
        transform: &str,
        parent: Option<&str>,
    ) -> String {
        let name = format!("e{}", self.entities);
        self.entities += 1;
        let _ = write!(self.toml, "\n[[entities]]\nname = \"{name}\"\n{geometry}\n");
        if let Some(m) = material {
            let _ = writeln!(self.toml, "material = \"{m}\"");
        }
        self.toml.push_str(transform);
        if let Some(p) = parent {
            let _ = writeln!(self.toml, "parent = \"{p}\"");
        }
        name
    }

    /// A random transform about unit-space point `center` at the scene's scale (or, below a
    /// parent, relative to it): rotation, a scale per axis in `size` (sometimes uniform),
    /// sometimes mirrored.
    fn transform(&mut self, center: Vec3, relative: bool, (lo, hi): (f32, f32)) -> String {
        let rotation = self.rng.rotation();
        let mut scale = if self.rng.chance(0.4) {
            Vec3::splat(self.rng.range(lo, hi))
        } else {
            self.rng.point(Vec3::splat(lo), Vec3::splat(hi))
        };
        if self.rng.chance(0.25) {
            scale.x = -scale.x;
        }
        let (translation, scale) = if relative {
            (center, scale)
        } else {
            (self.at(center), scale * self.scale)
        };
        format!(
            "translation = {}\nrotation = {}\nscale = {}\n",
            v3(translation),
            quat(rotation),
            v3(scale)
        )
    }

    fn lights(&mut self, ambient: bool) {
        let count = 1 + self.rng.below(3);
        for _ in 0..count {
            let kind = self.rng.below(3);
            let mut dir = self.rng.direction();
            if dir.y > 0.0 && self.rng.chance(0.8) {
                dir = -dir;
            }
            let above = self
                .rng
                .point(Vec3::new(-3.0, 2.0, -3.0), Vec3::new(3.0, 5.0, 3.0));
            let above = self.at(above);
            let aim = self
                .rng
                .point(Vec3::new(-1.0, 0.0, -1.0), Vec3::new(1.0, 0.0, 1.0));
            let aim = self.at(aim);
            let s2 = self.scale * self.scale;
            let light = match kind {
                0 => format!(
                    "type = \"directional\"\ndirection = {}\nirradiance = {}",
                    v3(dir),
                    num(self.rng.range(0.8, 2.5))
                ),
                1 => format!(
                    "type = \"point\"\nposition = {}\nintensity = {}",
                    v3(above),
                    num(self.rng.range(6.0, 30.0) * s2)
                ),
                _ => format!(
                    "type = \"spot\"\nposition = {}\nlook_at = {}\nintensity = {}\nangle = {}\nsoft_edge = 4\nrange = {}",
                    v3(above),
                    v3(aim),
                    num(self.rng.range(10.0, 50.0) * s2),
                    num(self.rng.range(20.0, 50.0)),
                    num(1000.0 * self.scale)
                ),
            };
            self.summary
                .push(["directional", "point", "spot"][kind as usize].into());
            let _ = writeln!(self.toml, "\n[[lights]]\n{light}");
        }
        if ambient {
            let _ = writeln!(
                self.toml,
                "\n[[lights]]\ntype = \"ambient\"\nradiance = {}",
                num(self.rng.range(0.05, 0.3))
            );
            self.summary.push("ambient".into());
        }
    }

    /// The camera: `distance` scene units from `target` in a random direction `elevation`
    /// degrees above the horizon.
    fn camera(&mut self, target: Vec3, distance: f32, elevation: f32) {
        let azimuth = self.rng.range(0.0, std::f32::consts::TAU);
        let e = elevation.to_radians();
        let dir = Vec3::new(e.cos() * azimuth.cos(), e.sin(), e.cos() * azimuth.sin());
        let _ = writeln!(
            self.toml,
            "\n[camera]\nposition = {}\nlook_at = {}\nyfov = {}\nnear = {}\nfar = {}",
            v3(self.at(target + distance * dir)),
            v3(self.at(target)),
            num(self.rng.range(30.0, 55.0)),
            num(0.02 * self.scale * distance),
            num(self.scale * (distance + 200.0))
        );
        self.summary.push(format!(
            "camera {distance:.1} units away, {elevation:.1}° up"
        ));
    }

    fn shape(&mut self) -> String {
        match self.rng.below(5) {
            0 => "mesh = { shape = \"uv-sphere\", radius = 0.6, segments = 24, rings = 12 }".into(),
            1 => "mesh = { shape = \"icosphere\", radius = 0.6, level = 2 }".into(),
            2 => "mesh = { shape = \"cube\", size = 1.0 }".into(),
            3 => {
                "mesh = { shape = \"cylinder\", radius = 0.4, height = 1.0, segments = 16 }".into()
            }
            _ => {
                "mesh = { shape = \"torus\", major = 0.5, minor = 0.2, segments = 24, sides = 12 }"
                    .into()
            }
        }
    }
}

/// A closed unit cube centred at the origin: 6 faces of 4 vertices, wound outwards.
fn cube_faces() -> (Vec<Vec3>, Vec<u32>) {
    let mut p = Vec::new();
    let mut i = Vec::new();
    for axis in 0..3 {
        for sign in [-1.0f32, 1.0] {
            let mut n = Vec3::ZERO;
            n[axis] = sign;
            let u = [Vec3::Y, Vec3::Z, Vec3::X][axis];
            let v = n.cross(u);
            let b = p.len() as u32;
            for (a, c) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                p.push(0.5 * (n + a * u + c * v));
            }
            i.extend([b, b + 1, b + 2, b, b + 2, b + 3]);
        }
    }
    (p, i)
}

/// A UV sphere of radius 0.6 with UVs and vertex colours.
#[allow(clippy::type_complexity)]
fn uv_sphere(segments: u32, rings: u32) -> (Vec<Vec3>, Vec<u32>, Vec<[f32; 2]>, Vec<[f32; 4]>) {
    let (mut p, mut i, mut uv, mut c) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for r in 0..=rings {
        let v = r as f32 / rings as f32;
        let theta = v * std::f32::consts::PI;
        for g in 0..=segments {
            let u = g as f32 / segments as f32;
            let phi = u * std::f32::consts::TAU;
            let n = Vec3::new(
                theta.sin() * phi.cos(),
                theta.cos(),
                -theta.sin() * phi.sin(),
            );
            p.push(0.6 * n);
            uv.push([u, v]);
            c.push([0.55 + 0.45 * n.x, 0.55 + 0.45 * n.y, 0.55 - 0.45 * n.z, 1.0]);
        }
    }
    let row = segments + 1;
    for r in 0..rings {
        for g in 0..segments {
            let (a, b) = (r * row + g, r * row + g + 1);
            i.extend([a, a + row, b, b, a + row, b + row]);
        }
    }
    (p, i, uv, c)
}

/// A 32 × 32 PNG: smooth colour bands (`metal_rough`: a roughness in green from 0.5 to 1 and
/// a metalness in blue of 0 or 1, in blocks) chosen by `variant`.
fn texture_png(variant: u32, metal_rough: bool) -> Vec<u8> {
    let mut img = radiant::image::RgbaImage::new(32, 32);
    let f = 1.0 + (variant % 5) as f32;
    for (x, y, p) in img.enumerate_pixels_mut() {
        let (u, v) = (x as f32 / 32.0, y as f32 / 32.0);
        p.0 = if metal_rough {
            let rough = 0.5 + 0.5 * (0.5 + 0.5 * (f * u * std::f32::consts::TAU).sin());
            let metal = if ((x / 8) + (y / 8)) % 2 == 0 { 255 } else { 0 };
            [255, (rough * 255.0) as u8, metal, 255]
        } else {
            let c = |ph: f32| {
                (255.0 * (0.55 + 0.4 * (f * (u + v) * std::f32::consts::PI + ph).sin())) as u8
            };
            [c(0.0), c(2.0), c(4.0), 255]
        };
    }
    let mut png = Vec::new();
    img.write_to(
        &mut std::io::Cursor::new(&mut png),
        radiant::image::ImageFormat::Png,
    )
    .unwrap();
    png
}

/// Makes scene `seed` in `root/seed-N`.
fn generate(seed: u64, root: &Path) -> Generated {
    let kind = [Kind::Models, Kind::Convex, Kind::Diffuse][(seed % 3) as usize];
    let dir = root.join(format!("seed-{seed}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let mut rng = Rng(SplitMix64(
        seed.wrapping_mul(0x2545_f491_4f6c_dd1d) ^ 0x5eed,
    ));
    let scale = 10f32.powf(rng.range(-3.0, 4.0));
    let origin = rng.unit() * scale * 10f32.powf(rng.range(0.0, 2.0));
    let mut b = Builder {
        rng: &mut rng,
        dir: &dir,
        toml: format!("# differential test, seed {seed} ({kind:?})\n"),
        scale,
        origin,
        entities: 0,
        fine: kind == Kind::Convex,
        summary: vec![format!(
            "{kind:?}, scale {scale:.3e}, origin [{:.3e}, {:.3e}, {:.3e}]",
            origin.x, origin.y, origin.z
        )],
    };
    match kind {
        Kind::Models => {
            let huge = b.rng.chance(0.4);
            let floor = if huge { 80.0 } else { 8.0 };
            let m = b.material(false, false);
            let t = format!(
                "translation = {}\nscale = {}\n",
                v3(b.at(Vec3::ZERO)),
                num(b.scale)
            );
            b.entity(
                &format!(
                    "mesh = {{ shape = \"plane\", size = [{floor}, {floor}], subdivisions = 4 }}"
                ),
                Some(&m),
                &t,
                None,
            );
            let count = 2 + b.rng.below(4);
            let mut previous: Option<(String, u32)> = None;
            for _ in 0..count {
                let center = b
                    .rng
                    .point(Vec3::new(-2.0, 0.3, -2.0), Vec3::new(2.0, 1.5, 2.0));
                let parent = previous
                    .clone()
                    .filter(|(_, depth)| *depth < 4 && b.rng.chance(0.45));
                let transform = match &parent {
                    Some(_) => {
                        let offset = b
                            .rng
                            .point(Vec3::new(-1.2, 0.6, -1.2), Vec3::new(1.2, 1.5, 1.2));
                        b.transform(offset, true, (0.4, 1.2))
                    }
                    None => b.transform(center, false, (0.4, 1.2)),
                };
                let name = match b.rng.below(6) {
                    0..=2 => {
                        let shape = b.shape();
                        let m = b.material(false, false);
                        b.summary
                            .push(shape.split('"').nth(1).unwrap_or("?").into());
                        b.entity(
                            &shape,
                            Some(&m),
                            &transform,
                            parent.as_ref().map(|p| p.0.as_str()),
                        )
                    }
                    k => {
                        let kind = [ModelKind::Soup, ModelKind::Box, ModelKind::TexturedSphere]
                            [k as usize - 3];
                        let file = b.model(kind, false);
                        b.summary.push(format!("{kind:?}"));
                        b.entity(
                            &format!("model = \"{file}\""),
                            None,
                            &transform,
                            parent.as_ref().map(|p| p.0.as_str()),
                        )
                    }
                };
                let depth = parent.map_or(0, |p| p.1 + 1);
                if depth > 0 {
                    b.summary.push(format!("(depth {depth})"));
                }
                previous = Some((name, depth));
            }
            b.lights(true);
            let grazing = huge && b.rng.chance(0.5);
            let elevation = if grazing {
                b.rng.range(0.5, 3.0)
            } else {
                b.rng.range(8.0, 70.0)
            };
            let distance = b.rng.range(5.0, 11.0);
            b.camera(Vec3::new(0.0, 0.4, 0.0), distance, elevation);
        }
        Kind::Convex => {
            // Large in the frame, so that its silhouette is a small part of what is compared.
            let transform = b.transform(Vec3::ZERO, false, (0.9, 1.3));
            let ambient = b.rng.chance(0.7);
            match b.rng.below(4) {
                0 => {
                    let file = b.model(ModelKind::TexturedSphere, false);
                    b.summary.push("textured sphere".into());
                    b.entity(&format!("model = \"{file}\""), None, &transform, None);
                }
                k => {
                    let shape = [
                        "mesh = { shape = \"uv-sphere\", radius = 0.6, segments = 64, rings = 32 }",
                        "mesh = { shape = \"icosphere\", radius = 0.6, level = 5 }",
                        "mesh = { shape = \"cube\", size = 1.0 }",
                    ][k as usize - 1];
                    let m = b.material(false, ambient);
                    b.summary
                        .push(shape.split('"').nth(1).unwrap_or("?").into());
                    b.entity(shape, Some(&m), &transform, None);
                }
            }
            b.lights(ambient);
            let elevation = b.rng.range(-40.0, 70.0);
            let distance = b.rng.range(2.5, 4.0);
            b.camera(Vec3::ZERO, distance, elevation);
        }
        Kind::Diffuse => {
            let m = b.material(true, true);
            let t = format!(
                "translation = {}\nscale = {}\n",
                v3(b.at(Vec3::ZERO)),
                num(b.scale)
            );
            b.entity(
                "mesh = { shape = \"plane\", size = [6, 6], subdivisions = 2 }",
                Some(&m),
                &t,
                None,
            );
            let count = 1 + b.rng.below(3);
            for _ in 0..count {
                // Some boxes rest on the floor, some are sunk half into it.
                let center = b
                    .rng
                    .point(Vec3::new(-1.5, -0.2, -1.5), Vec3::new(1.5, 0.45, 1.5));
                let transform = b.transform(center, false, (0.4, 1.2));
                if b.rng.chance(0.5) {
                    let file = b.model(ModelKind::Box, true);
                    b.summary.push("box (no normals)".into());
                    b.entity(&format!("model = \"{file}\""), None, &transform, None);
                } else {
                    let m = b.material(true, true);
                    b.summary.push("cube".into());
                    b.entity(
                        "mesh = { shape = \"cube\", size = 1.0 }",
                        Some(&m),
                        &transform,
                        None,
                    );
                }
            }
            // The emitter: a quad facing down, 3 units up.
            let _ = writeln!(
                b.toml,
                "\n[materials.lamp]\nkd = 0\nks = 0.0\nemission = {}",
                num(b.rng.range(4.0, 12.0))
            );
            let lamp = b
                .rng
                .point(Vec3::new(-0.5, 3.0, -0.5), Vec3::new(0.5, 3.0, 0.5));
            let lamp = b.at(lamp);
            let t = format!(
                "translation = {}\nrotation = {{ euler = [180, 0, 0] }}\nscale = {}\n",
                v3(lamp),
                num(b.scale)
            );
            b.entity(
                "mesh = { shape = \"plane\", size = [1.5, 1.5] }",
                Some("lamp"),
                &t,
                None,
            );
            b.summary.push("emissive quad".into());
            if b.rng.chance(0.5) {
                let p = b
                    .rng
                    .point(Vec3::new(-2.0, 1.5, -2.0), Vec3::new(2.0, 3.0, 2.0));
                let p = b.at(p);
                let i = b.rng.range(2.0, 8.0) * b.scale * b.scale;
                let _ = writeln!(
                    b.toml,
                    "\n[[lights]]\ntype = \"point\"\nposition = {}\nintensity = {}",
                    v3(p),
                    num(i)
                );
                b.summary.push("point".into());
            }
            let elevation = b.rng.range(15.0, 60.0);
            let distance = b.rng.range(5.5, 8.0);
            b.camera(Vec3::new(0.0, 0.3, 0.0), distance, elevation);
        }
    }
    let file = dir.join("scene.toml");
    std::fs::write(&file, &b.toml).unwrap();
    let summary = b.summary.join(", ");
    Generated {
        seed,
        kind,
        dir,
        file,
        summary,
    }
}

fn load(g: &Generated) -> LoadedWorld {
    let options = LoadOptions {
        aspect: SIZE.0 as f32 / SIZE.1 as f32,
        default_lights: DefaultLights::Off,
        asset_root: None,
        camera: None,
    };
    load_world(Some(&g.file), &options)
        .unwrap_or_else(|e| panic!("seed {}: {} does not load: {e}", g.seed, g.file.display()))
}

/// One way of rendering: its name, its `radiant render` flags, its settings.
struct Pass {
    name: &'static str,
    flags: &'static str,
    settings: FrameSettings,
    /// Rendered at this many times the size a side and box-filtered down (1: as is): what
    /// gives a centre-sampled pass the path tracer's coverage of silhouette pixels.
    supersample: u32,
}

/// A raster model on `backend`.
fn raster(shading: Shading, backend: Backend) -> Pass {
    let (name, flags) = match (shading, backend) {
        (Shading::Flat, Backend::Gpu) => ("flat-gpu", "--shading flat"),
        (Shading::Flat, _) => ("flat-cpu", "--shading flat --backend cpu"),
        (Shading::Gouraud, Backend::Gpu) => ("gouraud-gpu", "--shading gouraud"),
        (Shading::Gouraud, _) => ("gouraud-cpu", "--shading gouraud --backend cpu"),
        (_, Backend::Gpu) => ("phong-gpu", "--shading phong"),
        _ => ("phong-cpu", "--shading phong --backend cpu"),
    };
    Pass {
        name,
        flags,
        settings: FrameSettings {
            force: Some(shading),
            backend,
            ..FrameSettings::default()
        },
        supersample: 1,
    }
}

fn path_traced(max_depth: u32) -> Pass {
    Pass {
        name: "path",
        flags: if max_depth == 3 {
            "--shading path --spp 256 --max-depth 3"
        } else {
            "--shading path --spp 256 --max-depth 8"
        },
        settings: FrameSettings {
            integrator: Integrator::Path,
            trace: TraceSettings {
                spp: 256,
                max_depth,
                seed: 0,
                ..TraceSettings::default()
            },
            ..FrameSettings::default()
        },
        supersample: 1,
    }
}

fn radiosity() -> Pass {
    Pass {
        name: "radiosity",
        flags: "--shading radiosity --backend cpu",
        settings: FrameSettings {
            force: Some(Shading::Radiosity),
            backend: Backend::Cpu,
            ..FrameSettings::default()
        },
        supersample: 1,
    }
}

fn render(g: &Generated, renderer: &mut Renderer, path: &Pass) -> Rgba32FImage {
    let mut loaded = load(g);
    if path.settings.force == Some(Shading::Radiosity) {
        renderer.bake(
            &mut loaded.world,
            &mut loaded.server.store,
            &path.settings,
            |_| {},
        );
    }
    let k = path.supersample;
    let image = renderer
        .render_image(
            &loaded.world,
            &loaded.server.store,
            loaded.camera,
            (SIZE.0 * k, SIZE.1 * k),
            &path.settings,
            |_, _| {},
        )
        .unwrap_or_else(|e| panic!("seed {}: {}: {e}", g.seed, path.name))
        .0;
    if k > 1 { blocks(&image, k) } else { image }
}

/// The mean of `block × block` squares: what is compared with a noisy path-traced image.
fn blocks(img: &Rgba32FImage, block: u32) -> Rgba32FImage {
    let (w, h) = (img.width() / block, img.height() / block);
    Rgba32FImage::from_fn(w, h, |x, y| {
        let mut sum = [0f32; 4];
        for j in 0..block {
            for i in 0..block {
                let p = img.get_pixel(x * block + i, y * block + j).0;
                for c in 0..4 {
                    sum[c] += p[c];
                }
            }
        }
        radiant::image::Rgba(sum.map(|s| s / (block * block) as f32))
    })
}

/// A pair's tolerance: the image means, the mean per-pixel error, and the share of pixels
/// allowed beyond `bound`.
#[derive(Clone, Copy)]
struct Tolerance {
    image_mean: f32,
    pixel_mean: f32,
    bound: f32,
    share: f32,
    /// Compared on blocks of this many pixels a side (1: per pixel).
    block: u32,
    /// Whether only blocks whose every pixel shows the scene in both images are compared:
    /// silhouettes, where a centre-sampled pass and the path tracer's area coverage differ
    /// by design, are left out.
    interior: bool,
}

const RASTER_CPU: Tolerance = Tolerance {
    image_mean: 1.0,
    pixel_mean: 0.05,
    bound: 0.25,
    share: 0.02,
    block: 1,
    interior: false,
};
const RASTER_PATH: Tolerance = Tolerance {
    image_mean: 0.04,
    pixel_mean: 1.0,
    bound: 0.2,
    share: 0.03,
    block: 4,
    interior: true,
};
const RADIOSITY_PATH: Tolerance = Tolerance {
    image_mean: 0.1,
    pixel_mean: 1.0,
    bound: 0.35,
    share: 0.08,
    block: 4,
    interior: false,
};

/// Compares `a` with reference `b`; on failure writes both and the difference into the
/// seed's directory and returns the report with the reproducing commands.
fn compare(
    g: &Generated,
    (a_path, a): (&Pass, &Rgba32FImage),
    (b_path, b): (&Pass, &Rgba32FImage),
    tol: Tolerance,
) -> Result<String, String> {
    let (mut a_cmp, mut b_cmp) = if tol.block > 1 {
        (blocks(a, tol.block), blocks(b, tol.block))
    } else {
        (a.clone(), b.clone())
    };
    let mut compared = a_cmp.width() * a_cmp.height();
    if tol.interior {
        // A block left out is made black in both, so that it adds nothing to either mean.
        let k = tol.block;
        let shows = |img: &Rgba32FImage, x: u32, y: u32| {
            img.get_pixel(x, y).0[..3].iter().any(|&c| c > 0.0)
        };
        for by in 0..a_cmp.height() {
            for bx in 0..a_cmp.width() {
                let inside = (0..k * k).all(|i| {
                    let (x, y) = (bx * k + i % k, by * k + i / k);
                    shows(a, x, y) && shows(b, x, y)
                });
                if !inside {
                    a_cmp.put_pixel(bx, by, radiant::image::Rgba([0.0; 4]));
                    b_cmp.put_pixel(bx, by, radiant::image::Rgba([0.0; 4]));
                    compared -= 1;
                }
            }
        }
    }
    let (stats, diff) = hdr_stats(&a_cmp, &b_cmp);
    // The share of pixels beyond the bound, with hdr_stats's error and floor.
    let floor = 0.1 * mean(&b_cmp);
    let beyond = a_cmp
        .pixels()
        .zip(b_cmp.pixels())
        .filter(|(p, q)| {
            (0..3).any(|c| {
                let e = (p.0[c] - q.0[c]).abs() / (q.0[c].max(0.0) + floor);
                !e.is_finite() || e > tol.bound
            })
        })
        .count() as f32
        / compared.max(1) as f32;
    let line = format!(
        "seed {} {} against {}: {stats}; {:.2} % of {compared} beyond {}",
        g.seed,
        a_path.name,
        b_path.name,
        beyond * 100.0,
        tol.bound
    );
    let blank = mean(b) <= 0.0 && mean(a) <= 0.0;
    if blank
        || (stats.image_mean <= tol.image_mean
            && stats.pixels.mean <= tol.pixel_mean
            && beyond <= tol.share)
    {
        return Ok(line);
    }
    let write = |name: &str, img: &Rgba32FImage| {
        let p = g.dir.join(format!("{name}.exr"));
        radiant::image::DynamicImage::ImageRgba32F(img.clone())
            .save(&p)
            .unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        p
    };
    let (pa, pb) = (write(a_path.name, a), write(b_path.name, b));
    let pd = g
        .dir
        .join(format!("{}-vs-{}-difference.png", a_path.name, b_path.name));
    diff.save(&pd)
        .unwrap_or_else(|e| panic!("{}: {e}", pd.display()));
    let (w, h) = SIZE;
    Err(format!(
        "{line}\n  tolerance: means {} %, pixel mean {}, {} % beyond {}{}\n  scene: {} ({})\n  images: {}, {}; difference: {}\n  reproduce: RADIANT_DIFF_SEED={} cargo test --test differential -- --nocapture\n  or: radiant render {} {} --width {w} --height {h} -o a.exr; radiant render {} {} --width {w} --height {h} -o b.exr",
        tol.image_mean * 100.0,
        tol.pixel_mean,
        tol.share * 100.0,
        tol.bound,
        if tol.block > 1 {
            format!(", on {0} × {0} blocks", tol.block)
        } else {
            String::new()
        },
        g.file.display(),
        g.summary,
        pa.display(),
        pb.display(),
        pd.display(),
        g.seed,
        g.file.display(),
        a_path.flags,
        g.file.display(),
        b_path.flags,
    ))
}

fn mean(img: &Rgba32FImage) -> f32 {
    let n = (img.width() * img.height()).max(1) as f64;
    (img.pixels()
        .map(|p| (p.0[0] + p.0[1] + p.0[2]) as f64)
        .sum::<f64>()
        / (3.0 * n)) as f32
}

/// Every pair of scene `g`; the report lines, or the failures.
fn check(g: &Generated, gpu: Option<&mut Renderer>) -> Vec<Result<String, String>> {
    let mut cpu = Renderer::cpu_only();
    let mut out = Vec::new();
    match g.kind {
        Kind::Models => {
            let Some(gpu) = gpu else { return out };
            for shading in [Shading::Flat, Shading::Gouraud, Shading::Phong] {
                let (pg, pc) = (raster(shading, Backend::Gpu), raster(shading, Backend::Cpu));
                let (ig, ic) = (render(g, gpu, &pg), render(g, &mut cpu, &pc));
                out.push(compare(g, (&pg, &ig), (&pc, &ic), RASTER_CPU));
            }
        }
        Kind::Convex => {
            let pp = path_traced(3);
            let reference = render(g, &mut cpu, &pp);
            // An object seen edge on, or nearly out of the frame, leaves only silhouette
            // pixels to compare, where centre sampling and the path tracer's area coverage
            // differ by design.
            let covered = (0..SIZE.0 / 4 * (SIZE.1 / 4))
                .filter(|b| {
                    (0..16).all(|i| {
                        let (x, y) = (
                            (b % (SIZE.0 / 4)) * 4 + i % 4,
                            (b / (SIZE.0 / 4)) * 4 + i / 4,
                        );
                        reference.get_pixel(x, y).0[..3].iter().any(|&c| c > 0.0)
                    })
                })
                .count();
            if covered < 30 {
                out.push(Ok(format!(
                    "seed {}: the object fills {covered} blocks of 300 (fewer than 30); nothing to compare",
                    g.seed
                )));
                return out;
            }
            let pc = Pass {
                name: "phong-cpu-2x",
                flags: "--shading phong --backend cpu (at twice the size, box-filtered)",
                supersample: 2,
                ..raster(Shading::Phong, Backend::Cpu)
            };
            let ic = render(g, &mut cpu, &pc);
            out.push(compare(g, (&pc, &ic), (&pp, &reference), RASTER_PATH));
            if let Some(gpu) = gpu {
                let pg = Pass {
                    name: "phong-gpu-2x",
                    flags: "--shading phong (at twice the size, box-filtered)",
                    supersample: 2,
                    ..raster(Shading::Phong, Backend::Gpu)
                };
                let ig = render(g, gpu, &pg);
                out.push(compare(g, (&pg, &ig), (&pp, &reference), RASTER_PATH));
            }
        }
        Kind::Diffuse => {
            let pp = path_traced(8);
            let reference = render(g, &mut cpu, &pp);
            let pr = radiosity();
            let ir = render(g, &mut cpu, &pr);
            out.push(compare(g, (&pr, &ir), (&pp, &reference), RADIOSITY_PATH));
        }
    }
    out
}

#[test]
fn generated_scenes_agree_across_passes() {
    let name = "generated_scenes_agree_across_passes";
    let mut gpu = renderer_or_skip(name).map(|g| Renderer::new(g.context().clone()));
    let root = Path::new(env!("CARGO_TARGET_TMPDIR")).join("differential");
    let seeds: Vec<u64> = match std::env::var("RADIANT_DIFF_SEED") {
        Ok(s) => vec![s.trim().parse().expect("RADIANT_DIFF_SEED is a number")],
        Err(_) => {
            let n: u64 = std::env::var("RADIANT_DIFF_SEEDS")
                .ok()
                .and_then(|s| s.trim().parse().ok())
                .unwrap_or(12);
            (0..n).collect()
        }
    };
    let mut failures = Vec::new();
    for &seed in &seeds {
        let g = generate(seed, &root);
        println!("seed {seed}: {}", g.summary);
        for result in check(&g, gpu.as_mut()) {
            match result {
                Ok(line) => println!("  {line}"),
                Err(report) => {
                    println!("  FAILED {report}");
                    failures.push(report);
                }
            }
        }
        if !failures
            .iter()
            .any(|f| f.starts_with(&format!("seed {seed} ")))
        {
            let _ = std::fs::remove_dir_all(&g.dir);
        }
    }
    assert!(
        failures.is_empty(),
        "{} of the pairs over {} seeds disagree:\n{}",
        failures.len(),
        seeds.len(),
        failures.join("\n")
    );
}
