//! Hair in the tracers: a fur ball in a white furnace (the path tracer returns the
//! environment, every bounce through Chiang et al.'s BSDF conserving energy), Kajiya-Kay in
//! Whitted against its formula, the strand hierarchy built once per asset, and scenes without
//! hair untouched.

use glam::Vec3;
use radiant_assets::AssetStore;
use radiant_scene::{
    AmbientLight, Camera, DirectionalLight, Fibre, FurSettings, GlobalTransform, Hair, Mesh,
    Strands, Transform, grow_fur, propagate_transforms,
};
use radiant_shading::KajiyaKay;
use radiant_trace::{Region, SceneCache, TraceSettings, View, render_path, render_whitted};

fn view(eye: Vec3, target: Vec3, size: u32, yfov_deg: f32) -> View {
    View {
        camera: Camera::perspective(yfov_deg.to_radians(), 0.01, 100.0),
        transform: GlobalTransform(Transform::looking_at(eye, target, Vec3::Y).to_affine()),
        width: size,
        height: size,
    }
}

fn fur_ball(store: &mut AssetStore, density: f32) -> radiant_scene::Handle<Strands> {
    let fur = grow_fur(
        &Mesh::icosphere(0.5, 2),
        &FurSettings {
            density,
            length: 0.3,
            segments: 5,
            root_radius: 0.01,
            tip_radius: 0.004,
            ..FurSettings::default()
        },
    )
    .unwrap();
    store.strands.insert(fur)
}

#[test]
fn a_white_fur_ball_in_a_white_furnace_returns_the_environment() {
    // No absorption (colour 1), every path ending in the uniform environment: each pixel
    // that sees hair is 1 whatever the bounces, if the BSDF and its sampling conserve energy.
    let mut world = hecs::World::new();
    let mut store = AssetStore::new();
    let strands = fur_ball(&mut store, 400.0);
    for (bm, bn) in [(0.2, 0.3), (0.6, 0.8)] {
        world.clear();
        world.spawn((
            Transform::IDENTITY,
            Hair {
                strands,
                fibre: Fibre {
                    color: Vec3::ONE,
                    longitudinal_roughness: bm,
                    azimuthal_roughness: bn,
                    ..Fibre::default()
                },
            },
        ));
        world.spawn((AmbientLight {
            radiance: Vec3::ONE,
        },));
        propagate_transforms(&mut world);
        let (scene, _) = SceneCache::new().build(&world, &store, |_| true);
        let v = view(Vec3::new(0.0, 0.0, 3.0), Vec3::ZERO, 32, 30.0);
        let settings = TraceSettings {
            spp: 32,
            max_depth: 64,
            seed: 3,
            ..Default::default()
        };
        let (img, rays) = render_path(&scene, &v, &settings, |_, _| {});
        assert!(rays.bounce > 10_000, "the fur was hit: {rays:?}");
        // Over the pixels whose centre sees hair (the background is 1 by itself).
        let on_hair: Vec<f32> = (0..32 * 32)
            .filter(|i| {
                let r = v.ray((i % 32) as f32 + 0.5, (i / 32) as f32 + 0.5);
                scene.intersect(&r).is_some()
            })
            .map(|i| img[i as usize].y)
            .collect();
        assert!(on_hair.len() > 400, "{} pixels see hair", on_hair.len());
        let mean = on_hair.iter().sum::<f32>() / on_hair.len() as f32;
        assert!((mean - 1.0).abs() < 0.02, "βm {bm} βn {bn}: mean {mean}");
        for p in &img {
            assert!(p.is_finite() && p.min_element() >= 0.0);
        }
    }
}

#[test]
fn whitted_lights_a_strand_by_kajiya_kay() {
    // One straight strand along X under a directional light and an ambient light: the pixel
    // on its axis is Kajiya-Kay's formula exactly.
    let mut world = hecs::World::new();
    let mut store = AssetStore::new();
    let strand = Strands::new(
        vec![vec![Vec3::new(-1.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0)]],
        0.05,
        0.05,
    )
    .unwrap();
    let fibre = Fibre {
        color: Vec3::new(0.6, 0.4, 0.2),
        ..Fibre::default()
    };
    let h = store.strands.insert(strand);
    world.spawn((Transform::IDENTITY, Hair { strands: h, fibre }));
    let l = Vec3::new(0.5, 0.6, 0.8).normalize();
    world.spawn((
        DirectionalLight {
            direction: -l,
            irradiance: Vec3::splat(2.0),
        },
        Transform::IDENTITY,
    ));
    world.spawn((AmbientLight {
        radiance: Vec3::splat(0.1),
    },));
    propagate_transforms(&mut world);
    let (scene, _) = SceneCache::new().build(&world, &store, |_| true);
    let eye = Vec3::new(0.3, 0.0, 4.0);
    let v = view(eye, Vec3::new(0.3, 0.0, 0.0), 33, 10.0);
    let (img, _) = render_whitted(
        &scene,
        &v,
        &TraceSettings::default(),
        Region::full(33, 33),
        false,
    );
    let centre = img[16 * 33 + 16].expect("a pixel");
    let wo = (eye - Vec3::new(0.3, 0.0, 0.05)).normalize();
    let kk = KajiyaKay::new(&fibre, fibre.color);
    let want = kk.reflected(Vec3::X, l, wo, Vec3::splat(2.0)) + fibre.color * 0.1;
    assert!(
        (centre - want).abs().max_element() < 1e-3 * want.max_element(),
        "{centre} vs {want}"
    );
    // Off the strand: the background.
    assert_eq!(img[0].unwrap(), Vec3::splat(0.1));
}

#[test]
fn a_strand_hierarchy_is_built_once_per_asset() {
    let mut world = hecs::World::new();
    let mut store = AssetStore::new();
    let strands = fur_ball(&mut store, 100.0);
    for x in [-1.0f32, 1.0] {
        world.spawn((
            Transform::from_translation(Vec3::X * x),
            Hair {
                strands,
                fibre: Fibre::default(),
            },
        ));
    }
    propagate_transforms(&mut world);
    let mut cache = SceneCache::new();
    let (scene, first) = cache.build(&world, &store, |_| true);
    assert_eq!(scene.len(), 2);
    assert_eq!(first.strand_builds, 1, "two entities share one asset");
    let (_, again) = cache.build(&world, &store, |_| true);
    assert_eq!((again.strand_builds, again.instances_updated), (0, 0));
    // A changed asset is built again; a scene without hair builds nothing.
    store.strands.replace(
        strands,
        Strands::new(vec![vec![Vec3::ZERO, Vec3::Y]], 0.01, 0.01).unwrap(),
    );
    let (_, changed) = cache.build(&world, &store, |_| true);
    assert_eq!(changed.strand_builds, 1);
    let bald = hecs::World::new();
    let (scene, none) = SceneCache::new().build(&bald, &store, |_| true);
    assert_eq!((scene.len(), none.strand_builds), (0, 0));
}
