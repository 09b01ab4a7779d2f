//! The traced layer kept between frames: re-tracing only what changed gives exactly the image
//! a fresh trace gives.

use glam::Vec3;
use proptest::prelude::*;
use radiant_assets::AssetStore;
use radiant_scene::{
    Aabb, AmbientLight, Camera, DirectionalLight, GlobalTransform, Material, Mesh, PointLight,
    Shading, Transform, propagate_transforms,
};
use radiant_trace::{
    AnalyticSphere, Boxes, Region, SceneCache, Segment, TraceSettings, TracedLayer, View,
    render_whitted,
};

const SIZE: u32 = 64;

/// A mirror ball and a glass ball (ray-traced) on a floor, a Phong box and a Gouraud cube
/// that move about, a point and a directional light.
struct Stage {
    world: hecs::World,
    store: AssetStore,
    movers: Vec<hecs::Entity>,
}

fn stage() -> Stage {
    let mut world = hecs::World::new();
    let mut store = AssetStore::new();
    let plane = store.meshes.insert(Mesh::plane(8.0, 8.0, 1));
    let cube = store.meshes.insert(Mesh::cube(0.5));
    let floor = store.materials.insert(Material::diffuse(Vec3::splat(0.6)));
    let red = store
        .materials
        .insert(Material::diffuse(Vec3::new(0.8, 0.1, 0.1)));
    let mirror = store.materials.insert(Material::mirror(Vec3::splat(0.9)));
    let glass = store.materials.insert(Material::glass(1.5));
    world.spawn((Transform::IDENTITY, plane, floor, Shading::Phong));
    world.spawn((
        Transform::from_translation(Vec3::new(-0.8, 0.7, 0.0)),
        AnalyticSphere { radius: 0.7 },
        mirror,
        Shading::RayTraced,
    ));
    world.spawn((
        Transform::from_translation(Vec3::new(0.9, 0.5, 0.6)),
        AnalyticSphere { radius: 0.5 },
        glass,
        Shading::RayTraced,
    ));
    let a = world.spawn((
        Transform::from_translation(Vec3::new(2.0, 0.25, -1.5)),
        cube,
        red,
        Shading::Phong,
    ));
    let b = world.spawn((
        Transform::from_translation(Vec3::new(-2.5, 0.25, 1.5)),
        cube,
        red,
        Shading::Gouraud,
    ));
    world.spawn((
        PointLight::new(20.0),
        Transform::from_translation(Vec3::new(1.0, 4.0, 2.0)),
    ));
    world.spawn((
        DirectionalLight::new(Vec3::splat(1.5), Vec3::new(-0.3, -1.0, -0.4)),
        Transform::IDENTITY,
    ));
    world.spawn((AmbientLight {
        radiance: Vec3::splat(0.1),
    },));
    propagate_transforms(&mut world);
    Stage {
        world,
        store,
        movers: vec![a, b],
    }
}

fn view() -> View {
    View {
        camera: Camera::perspective(50f32.to_radians(), 0.01, 100.0),
        transform: GlobalTransform(
            Transform::looking_at(Vec3::new(0.0, 2.5, 5.0), Vec3::new(0.0, 0.5, 0.0), Vec3::Y)
                .to_affine(),
        ),
        width: SIZE,
        height: SIZE,
    }
}

fn bits(p: &[Option<Vec3>]) -> Vec<Option<[u32; 3]>> {
    p.iter()
        .map(|v| v.map(|c| c.to_array().map(f32::to_bits)))
        .collect()
}

#[test]
fn a_traced_layer_is_the_whitted_image_with_its_rays() {
    let s = stage();
    let (scene, _) = SceneCache::new().build(&s.world, &s.store, |_| true);
    let settings = TraceSettings::default();
    let region = Region::full(SIZE, SIZE);
    let (layer, stats) = TracedLayer::trace(&scene, &view(), &settings, region);
    let (want, rays) = render_whitted(&scene, &view(), &settings, region, true);
    assert_eq!(bits(&layer.pixels()), bits(&want));
    assert_eq!(stats.rays, rays);
    assert_eq!((stats.traced, stats.kept), (region.area(), 0));
    // Every ray cast has its segment, a primary ray whose hit is not ray-traced too.
    assert_eq!(layer.segments() as u64, rays.total());
}

#[test]
fn an_unchanged_scene_retraces_nothing() {
    let s = stage();
    let mut cache = SceneCache::new();
    let (scene, _) = cache.build(&s.world, &s.store, |_| true);
    let settings = TraceSettings::default();
    let region = Region::full(SIZE, SIZE);
    let (layer, _) = TracedLayer::trace(&scene, &view(), &settings, region);
    let (scene, built) = cache.build(&s.world, &s.store, |_| true);
    assert_eq!(built.instances_updated, 0);
    assert!(cache.changed().is_empty());
    let (again, stats) = layer
        .clone()
        .retrace(&scene, &view(), &settings, region, cache.changed());
    assert_eq!(stats.rays.total(), 0);
    assert_eq!((stats.traced, stats.kept), (0, region.area()));
    assert_eq!(bits(&again.pixels()), bits(&layer.pixels()));
}

/// Moves, recolours, hides and brings back entities, a step at a time; after each, the layer
/// re-traced from the last one equals a fresh trace bit for bit, and re-traces fewer pixels
/// than a fresh trace where the change is out of most rays' way.
#[test]
fn retracing_what_changed_equals_a_fresh_trace() {
    let mut s = stage();
    let mut cache = SceneCache::new();
    let settings = TraceSettings::default();
    let region = Region::full(SIZE, SIZE);
    let (scene, _) = cache.build(&s.world, &s.store, |_| true);
    let (mut layer, _) = TracedLayer::trace(&scene, &view(), &settings, region);
    let blue = s
        .store
        .materials
        .insert(Material::diffuse(Vec3::new(0.1, 0.2, 0.9)));
    let mut fewer = 0;
    for step in 0..8 {
        let e = s.movers[step % 2];
        match step {
            3 => {
                s.world.insert_one(e, blue).unwrap();
            }
            5 => {
                s.world
                    .insert_one(e, radiant_scene::Visible(false))
                    .unwrap();
            }
            6 => {
                s.world.insert_one(e, radiant_scene::Visible(true)).unwrap();
            }
            _ => {
                let mut t = s.world.get::<&mut Transform>(e).unwrap();
                t.translation += Vec3::new(0.35, 0.0, 0.3 * (step as f32 - 3.0));
            }
        }
        propagate_transforms(&mut s.world);
        let (scene, _) = cache.build(&s.world, &s.store, |_| true);
        let (next, stats) = layer.retrace(&scene, &view(), &settings, region, cache.changed());
        let (fresh, _) = TracedLayer::trace(&scene, &view(), &settings, region);
        assert_eq!(bits(&next.pixels()), bits(&fresh.pixels()), "step {step}");
        assert_eq!(stats.traced + stats.kept, region.area());
        if stats.traced < region.area() / 2 {
            fewer += 1;
        }
        layer = next;
    }
    assert!(
        fewer >= 4,
        "only {fewer} of 8 changes re-traced under half the pixels"
    );
}

#[test]
fn a_moved_region_traces_only_its_new_pixels() {
    let s = stage();
    let mut cache = SceneCache::new();
    let (scene, _) = cache.build(&s.world, &s.store, |_| true);
    let settings = TraceSettings::default();
    let old = Region {
        x0: 0,
        y0: 0,
        x1: 40,
        y1: SIZE,
    };
    let new = Region {
        x0: 20,
        y0: 0,
        x1: SIZE,
        y1: SIZE,
    };
    let (layer, _) = TracedLayer::trace(&scene, &view(), &settings, old);
    let (next, stats) = layer.retrace(&scene, &view(), &settings, new, &[]);
    assert_eq!(stats.kept, 20 * SIZE as u64);
    assert_eq!(stats.traced, 24 * SIZE as u64);
    let (fresh, _) = TracedLayer::trace(&scene, &view(), &settings, new);
    assert_eq!(bits(&next.pixels()), bits(&fresh.pixels()));
}

#[test]
fn segments_meet_boxes_as_a_slab_test_says() {
    let b = Aabb {
        min: Vec3::splat(-1.0),
        max: Vec3::splat(1.0),
    };
    let seg = |o: [f32; 3], d: [f32; 3], t: f32| Segment {
        o: Vec3::from(o),
        d: Vec3::from(d),
        t,
    };
    assert!(seg([-5.0, 0.0, 0.0], [1.0, 0.0, 0.0], 10.0).meets(&b));
    assert!(!seg([-5.0, 0.0, 0.0], [1.0, 0.0, 0.0], 3.9).meets(&b));
    // Ending on the surface meets it.
    assert!(seg([-5.0, 0.0, 0.0], [1.0, 0.0, 0.0], 4.0).meets(&b));
    assert!(seg([-5.0, 0.0, 0.0], [1.0, 0.0, 0.0], f32::INFINITY).meets(&b));
    assert!(!seg([-5.0, 0.0, 0.0], [-1.0, 0.0, 0.0], f32::INFINITY).meets(&b));
    // Axis-parallel beside the box, and inside it.
    assert!(!seg([-5.0, 2.0, 0.0], [1.0, 0.0, 0.0], f32::INFINITY).meets(&b));
    assert!(seg([0.0, 0.0, 0.0], [0.0, 0.0, 1.0], 0.1).meets(&b));
    // Diagonal past a corner.
    assert!(!seg([-3.0, 0.0, 0.0], [1.0, 1.0, 0.0], f32::INFINITY).meets(&b));
    assert!(seg([-1.5, 0.0, 0.0], [1.0, 1.0, 0.0], f32::INFINITY).meets(&b));
    // A NaN segment meets everything; the empty box nothing.
    assert!(seg([f32::NAN, 0.0, 0.0], [1.0, 0.0, 0.0], 1.0).meets(&b));
    assert!(!seg([0.0; 3], [1.0, 0.0, 0.0], 1.0).meets(&Aabb::EMPTY));
}

proptest! {
    /// The frame's fast test agrees with the reference slab test, parallel axes and segments
    /// that end on or inside a box included.
    #[test]
    fn the_fast_box_test_agrees_with_the_reference(
        o in prop::array::uniform3(-4.0f32..4.0),
        d in prop::array::uniform3(prop_oneof![Just(0.0f32), -1.0f32..1.0]),
        t in prop_oneof![Just(f32::INFINITY), 0.0f32..8.0],
        lo in prop::array::uniform3(-2.0f32..1.0),
        size in prop::array::uniform3(0.0f32..2.0),
    ) {
        let b = Aabb { min: Vec3::from(lo), max: Vec3::from(lo) + Vec3::from(size) };
        let s = Segment { o: Vec3::from(o), d: Vec3::from(d), t };
        prop_assume!(s.d != Vec3::ZERO);
        prop_assert_eq!(Boxes::new(&[b]).any_met_by(&s), s.meets(&b));
    }

    /// Over many boxes (through the hierarchy), the same answer as testing each one.
    #[test]
    fn the_box_hierarchy_agrees_with_testing_every_box(
        o in prop::array::uniform3(-6.0f32..6.0),
        d in prop::array::uniform3(-1.0f32..1.0),
        t in prop_oneof![Just(f32::INFINITY), 0.0f32..12.0],
        corners in prop::collection::vec(
            (prop::array::uniform3(-5.0f32..5.0), prop::array::uniform3(0.0f32..0.6)),
            1..64,
        ),
    ) {
        let boxes: Vec<Aabb> = corners
            .iter()
            .map(|(lo, size)| Aabb { min: Vec3::from(*lo), max: Vec3::from(*lo) + Vec3::from(*size) })
            .collect();
        let s = Segment { o: Vec3::from(o), d: Vec3::from(d), t };
        prop_assume!(s.d.length() > 1e-3);
        let each = boxes.iter().any(|b| s.meets(b));
        prop_assert_eq!(Boxes::new(&boxes).any_met_by(&s), each);
    }
}
