//! The scenes the sweeps measure, and their analytic references where they have one.

use super::*;

pub(super) struct World {
    pub(super) world: radiant::hecs::World,
    pub(super) store: AssetStore,
    pub(super) camera: radiant::hecs::Entity,
    /// `None`: the environment, as in every pass.
    pub(super) background: Option<Vec3>,
}

#[derive(Clone, Copy, Debug)]
pub(super) enum LightType {
    Point,
    Spot,
    Directional,
}

/// A unit sphere (mesh at `level`, or the analytic one for references) under one light type,
/// of `material`, or of the measured `table` where given.
pub(super) fn sphere_scene(
    light: LightType,
    level: u32,
    rotation: Quat,
    (material, table): (Material, Option<&MeasuredBrdf>),
    analytic: bool,
) -> World {
    let mut world = radiant::hecs::World::new();
    let mut store = AssetStore::new();
    let mesh = store.meshes.insert(Mesh::icosphere(1.0, level));
    let material = match table {
        Some(t) => Material::measured(store.measured.insert(t.clone())),
        None => material,
    };
    let m = store.materials.insert(material);
    let e = world.spawn((Transform::from_rotation(rotation), mesh, m, Shading::Phong));
    if analytic {
        let _ = world.insert_one(e, AnalyticSphere { radius: 1.0 });
    }
    match light {
        LightType::Point => drop(world.spawn((
            PointLight::new(8.0),
            Transform::from_translation(Vec3::new(-1.5, 1.5, 2.5)),
        ))),
        LightType::Spot => drop(world.spawn((
            SpotLight {
                soft_edge: 6f32.to_radians(),
                ..SpotLight::new(14.0, 24f32.to_radians(), 4.0)
            },
            Transform::looking_at(Vec3::new(1.5, 2.0, 2.5), Vec3::ZERO, Vec3::Y),
        ))),
        LightType::Directional => drop(world.spawn((DirectionalLight::new(
            Vec3::splat(2.0),
            Vec3::new(-1.0, -1.0, -0.6),
        ),))),
    }
    world.spawn((AmbientLight {
        radiance: Vec3::splat(0.03),
    },));
    let camera = world.spawn((
        Camera::perspective(32f32.to_radians(), 0.1, 100.0),
        Transform::looking_at(Vec3::new(0.0, 0.0, 4.0), Vec3::ZERO, Vec3::Y),
    ));
    propagate_transforms(&mut world);
    World {
        world,
        store,
        camera,
        background: Some(Vec3::ZERO),
    }
}

/// The analytic reference of a sphere scene: local shading with `lobe` at the exact sphere,
/// averaged over a 4 × 4 grid in each pixel (the box-filtered image that MSAA approximates).
pub(super) fn sphere_reference(
    w: &World,
    material: &Material,
    lobe: Lobe,
    size: (u32, u32),
) -> Vec<Vec3> {
    let lights = collect_lights(&w.world);
    let cam = *w.world.get::<&Camera>(w.camera).expect("camera");
    let g = *w
        .world
        .get::<&GlobalTransform>(w.camera)
        .expect("camera transform");
    let eye = g.translation();
    let material = &material.with_lobe(lobe);
    let mut out = Vec::with_capacity((size.0 * size.1) as usize);
    for y in 0..size.1 {
        for x in 0..size.0 {
            let mut sum = Vec3::ZERO;
            for sy in 0..4 {
                for sx in 0..4 {
                    let px = Vec2::new(
                        x as f32 + (sx as f32 + 0.5) / 4.0,
                        y as f32 + (sy as f32 + 0.5) / 4.0,
                    );
                    let (o, d) = cam.primary_ray(&g, px, size.0, size.1);
                    sum += match intersect_sphere(o, d, 1.0, f32::INFINITY) {
                        Some(t) => {
                            let p = o + d * t;
                            shade(
                                &Surface {
                                    position: p,
                                    normal: p.normalize(),
                                },
                                eye,
                                material,
                                &lights,
                            )
                        }
                        None => w.background.unwrap_or(lights.ambient),
                    };
                }
            }
            out.push(sum / 16.0);
        }
    }
    out
}

/// The shipped measured BRDF: a 32 × 32 × 16 tabulation of glTF gold of roughness 0.5.
pub(super) const SHIPPED_TABLE: &[u8] =
    include_bytes!("../../../../assets/brdfs/gltf-gold-roughness-0.5.binary");

/// Repetitions of the checker texture across the receding plane.
pub(super) const CHECKER_REPEATS: f32 = 50.0;

/// The checker's value at `uv` in `[0, 1)²`: 1 or 0 in squares of 1/16.
pub(super) fn checker(u: f32, v: f32) -> f32 {
    let (i, j) = ((u * 16.0).floor() as i64, (v * 16.0).floor() as i64);
    if (i + j).rem_euclid(2) == 0 { 1.0 } else { 0.0 }
}

/// A 200 × 200 plane of a mipmapped 256² checker texture repeated 50 times, lit by irradiance π
/// from straight above (so its radiance is the checker's value), seen from 1 above it looking
/// at the horizon: near squares cover many pixels, far ones a small part of one.
pub(super) fn receding_checker() -> World {
    use radiant::crates::scene::{ColorSpace, Filter, Sampler, TextureSlot, UvTransform, Wrap};
    let side = 256u32;
    let texture = radiant::Texture {
        width: side,
        height: side,
        texels: (0..side * side)
            .map(|i| {
                let u = ((i % side) as f32 + 0.5) / side as f32;
                let v = ((i / side) as f32 + 0.5) / side as f32;
                let c = checker(u, v);
                [c, c, c, 1.0]
            })
            .collect(),
        color_space: ColorSpace::Linear,
        sampler: Sampler {
            wrap_u: Wrap::Repeat,
            wrap_v: Wrap::Repeat,
            mag: Filter::Linear,
            min: Filter::Linear,
            mipmaps: true,
        },
    };
    let mut plane = Mesh::plane(200.0, 200.0, 1);
    plane.uvs = plane
        .positions
        .iter()
        .map(|p| Vec2::new(p.x / 200.0 + 0.5, p.z / 200.0 + 0.5) * CHECKER_REPEATS)
        .collect();
    let mut world = radiant::hecs::World::new();
    let mut store = AssetStore::new();
    let mesh = store.meshes.insert(plane);
    let texture = store.textures.insert(texture);
    let mut material = Material::diffuse(Vec3::ONE);
    material.maps.base_color = Some(TextureSlot {
        texture,
        uv_set: 0,
        transform: UvTransform::default(),
    });
    let m = store.materials.insert(material);
    world.spawn((Transform::IDENTITY, mesh, m, Shading::Phong));
    world.spawn((DirectionalLight::new(
        Vec3::splat(std::f32::consts::PI),
        Vec3::NEG_Y,
    ),));
    let camera = world.spawn((
        Camera::perspective(50f32.to_radians(), 0.05, 500.0),
        Transform::looking_at(
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(0.0, 0.6, -10.0),
            Vec3::Y,
        ),
    ));
    propagate_transforms(&mut world);
    World {
        world,
        store,
        camera,
        background: Some(Vec3::ZERO),
    }
}

/// The receding checker's exact image: the checker box-filtered over each pixel by `k × k`
/// rays (the background where a ray misses the plane).
pub(super) fn checker_reference(w: &World, size: (u32, u32), k: u32) -> Vec<Vec3> {
    let cam = *w.world.get::<&Camera>(w.camera).expect("camera");
    let g = *w
        .world
        .get::<&GlobalTransform>(w.camera)
        .expect("camera transform");
    let background = w.background.unwrap_or(Vec3::ZERO);
    let mut out = Vec::with_capacity((size.0 * size.1) as usize);
    for y in 0..size.1 {
        for x in 0..size.0 {
            let mut sum = Vec3::ZERO;
            for s in 0..k * k {
                let px = Vec2::new(
                    x as f32 + ((s % k) as f32 + 0.5) / k as f32,
                    y as f32 + ((s / k) as f32 + 0.5) / k as f32,
                );
                let (o, d) = cam.primary_ray(&g, px, size.0, size.1);
                let p = o + d * (-o.y / d.y);
                sum += if d.y < 0.0 && p.x.abs() <= 100.0 && p.z.abs() <= 100.0 {
                    let u = (p.x / 200.0 + 0.5) * CHECKER_REPEATS;
                    let v = (p.z / 200.0 + 0.5) * CHECKER_REPEATS;
                    Vec3::splat(checker(u - u.floor(), v - v.floor()))
                } else {
                    background
                };
            }
            out.push(sum / (k * k) as f32);
        }
    }
    out
}

/// The Cornell box of `assets/scenes/cornell.toml` (Cornell University's measured geometry,
/// Mitsuba 3's reflectances), loaded as any scene file is, its glTF parts and all.
pub(super) fn cornell_box() -> Result<World, String> {
    let file = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/scenes/cornell.toml"
    );
    let mut loaded = radiant::load_world(Some(Path::new(file)), &radiant::LoadOptions::default())
        .map_err(|e| e.to_string())?;
    propagate_transforms(&mut loaded.world);
    Ok(World {
        store: std::mem::take(&mut loaded.server.store),
        world: loaded.world,
        camera: loaded.camera,
        background: loaded.background,
    })
}

/// Glass and mirror spheres on a checker of two diffuse tiles, under a small area light and a
/// point light: refraction, reflection and caustics.
pub(super) fn glass_and_mirror() -> World {
    let mut world = radiant::hecs::World::new();
    let mut store = AssetStore::new();
    let floor = store.meshes.insert(Mesh::plane(6.0, 6.0, 2));
    let ball = store.meshes.insert(Mesh::icosphere(0.7, 4));
    let lamp = store.meshes.insert(Mesh::plane(0.8, 0.8, 1));
    let grey = store.materials.insert(Material::diffuse(Vec3::splat(0.6)));
    let glass = store.materials.insert(Material::glass(1.5));
    let mirror = store.materials.insert(Material::mirror(Vec3::splat(0.9)));
    let light = store
        .materials
        .insert(Material::emissive(Vec3::splat(12.0)));
    world.spawn((Transform::IDENTITY, floor, grey, Shading::Phong));
    world.spawn((
        Transform::from_translation(Vec3::new(-0.8, 0.7, 0.0)),
        ball,
        glass,
        Shading::RayTraced,
    ));
    world.spawn((
        Transform::from_translation(Vec3::new(0.9, 0.7, -0.6)),
        ball,
        mirror,
        Shading::RayTraced,
    ));
    world.spawn((
        Transform::from_translation(Vec3::new(0.0, 2.6, 0.5))
            .with_rotation(Quat::from_rotation_x(std::f32::consts::PI)),
        lamp,
        light,
        Shading::Unlit,
    ));
    world.spawn((
        PointLight::new(3.0),
        Transform::from_translation(Vec3::new(2.0, 2.0, 2.0)),
    ));
    world.spawn((AmbientLight {
        radiance: Vec3::splat(0.05),
    },));
    let camera = world.spawn((
        Camera::perspective(45f32.to_radians(), 0.05, 50.0),
        Transform::looking_at(Vec3::new(0.0, 1.6, 4.0), Vec3::new(0.0, 0.5, 0.0), Vec3::Y),
    ));
    propagate_transforms(&mut world);
    World {
        world,
        store,
        camera,
        background: Some(Vec3::ZERO),
    }
}

/// Three spheres on a floor lit by an environment image alone: a studio of a warm key light
/// (12° wide), a blue panel to the left, a green one behind and a dim gradient. Gold (glTF,
/// roughness 0.3), blue Blinn-Phong plastic and white Lambert, on a grey floor.
pub(super) fn environment_lit() -> World {
    let mut world = radiant::hecs::World::new();
    let mut store = AssetStore::new();
    let floor = store.meshes.insert(Mesh::plane(8.0, 8.0, 4));
    // The tracers see exact spheres; level 3 keeps radiosity's patches few.
    let ball = store.meshes.insert(Mesh::icosphere(0.5, 3));
    let grey = store.materials.insert(Material::diffuse(Vec3::splat(0.5)));
    world.spawn((Transform::IDENTITY, floor, grey, Shading::Phong));
    let gold = Material::metallic_roughness(Vec3::new(1.0, 0.766, 0.336), 1.0, 0.3);
    let plastic = Material::blinn_phong(Vec3::new(0.05, 0.1, 0.5), Vec3::splat(0.3), 60.0);
    let white = Material::diffuse(Vec3::splat(0.8));
    for (x, material) in [(-1.2, gold), (0.0, plastic), (1.2, white)] {
        let m = store.materials.insert(material);
        world.spawn((
            Transform::from_translation(Vec3::new(x, 0.5, 0.0)),
            ball,
            m,
            Shading::Phong,
            AnalyticSphere { radius: 0.5 },
        ));
    }
    let key = Vec3::new(0.5, 0.7, 0.4).normalize();
    let studio = radiant::environment::image_of(256, 128, move |d| {
        let mut c = Vec3::new(0.15, 0.17, 0.2) * (0.5 + 0.5 * d.y.max(0.0));
        if d.dot(key) > 12f32.to_radians().cos() {
            c += Vec3::new(12.0, 10.4, 8.0);
        }
        if d.x < -0.7 && d.y.abs() < 0.4 {
            c += Vec3::new(0.2, 0.4, 1.5);
        }
        if d.z < -0.8 && d.y > 0.0 {
            c += Vec3::new(0.3, 1.2, 0.3);
        }
        c
    });
    let map = store.textures.insert(studio);
    world.spawn((radiant::Environment::new(map),));
    let camera = world.spawn((
        Camera::perspective(40f32.to_radians(), 0.05, 50.0),
        Transform::looking_at(Vec3::new(0.0, 1.5, 4.0), Vec3::new(0.0, 0.4, 0.0), Vec3::Y),
    ));
    propagate_transforms(&mut world);
    World {
        world,
        store,
        camera,
        background: None,
    }
}

pub(super) fn showcase() -> Result<World, String> {
    let scene = Scene::parse(radiant::SHOWCASE, "showcase.toml").map_err(|e| e.to_string())?;
    let mut world = radiant::hecs::World::new();
    let mut store = AssetStore::new();
    let spawned = store.spawn_scene(&scene, &mut world);
    propagate_transforms(&mut world);
    Ok(World {
        world,
        store,
        camera: spawned.camera.ok_or("the showcase has no camera")?,
        background: scene.background,
    })
}

// ---------------------------------------------------------------------------------------------
// References
// ---------------------------------------------------------------------------------------------
