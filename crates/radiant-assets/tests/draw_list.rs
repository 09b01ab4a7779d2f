//! The frame's one walk of the world ([`DrawList`]), over the asset store renderers read.

use glam::{Quat, Vec3};
use hecs::World;
use radiant_assets::AssetStore;
use radiant_scene::{
    Aabb, AnalyticSphere, DrawList, Fibre, GatherOptions, Hair, Lobe, Material, Mesh,
    NotShadowCaster, NotShadowReceiver, RadiosityMesh, Shading, Shown, Strands, Transform, Visible,
    propagate_transforms,
};

#[test]
fn forced_shading_keeps_radiosity_to_diffuse_materials_and_forced_lobes_apply() {
    let mut store = AssetStore::new();
    let mesh = store.meshes.insert(Mesh::cube(1.0));
    let mirror = store.materials.insert(Material::mirror(Vec3::ONE));
    let matte = store.materials.insert(Material::default());
    let mut world = World::new();
    let m = world.spawn((mesh, mirror, Shading::Flat));
    let d = world.spawn((mesh, matte, Shading::Flat));
    let options = GatherOptions {
        force: Some(Shading::Radiosity),
        force_lobe: Some(Lobe::BlinnPhong),
    };
    let list = DrawList::of(&world, &store, options);
    let get = |e| list.items.iter().find(|i| i.entity == e).unwrap();
    assert_eq!(get(m).shading, Shading::Flat);
    assert_eq!(get(d).shading, Shading::Radiosity);
    assert!(
        list.items
            .iter()
            .all(|i| i.material.lobe() == Some(Lobe::BlinnPhong))
    );
    assert_eq!(get(d).material_handle, Some(matte));
}

#[test]
fn radiosity_shows_its_baked_mesh_only_where_the_store_holds_it() {
    let mut store = AssetStore::new();
    let own = store.meshes.insert(Mesh::cube(1.0));
    let baked = store.meshes.insert(Mesh::cube(1.0));
    let mut world = World::new();
    let e = world.spawn((own, Shading::Radiosity, RadiosityMesh(baked)));
    let shown = |store: &AssetStore, world: &World| {
        DrawList::of(world, store, GatherOptions::default()).items[0]
            .shown()
            .unwrap()
    };
    assert_eq!(
        shown(&store, &world),
        Shown {
            shading: Shading::Radiosity,
            mesh: baked,
            unbaked: false
        }
    );
    store.meshes.remove(baked);
    let s = shown(&store, &world);
    assert_eq!(
        (s.shading, s.mesh, s.unbaked),
        (Shading::Gouraud, own, true)
    );
    // Shaded otherwise, the baked mesh is not shown.
    world.insert_one(e, Shading::Phong).unwrap();
    store.meshes.insert(Mesh::cube(1.0));
    assert_eq!(shown(&store, &world).shading, Shading::Phong);
}

#[test]
fn bounds_follow_the_transform_the_sphere_and_a_mesh_edit() {
    let mut store = AssetStore::new();
    let mesh = store.meshes.insert(Mesh::cube(2.0));
    let mut world = World::new();
    let rot = Quat::from_rotation_y(0.7) * Quat::from_rotation_x(-1.1);
    let t = Transform::from_translation(Vec3::new(3.0, -1.0, 2.0))
        .with_rotation(rot)
        .with_scale(Vec3::new(0.5, 2.0, -3.0));
    let e = world.spawn((mesh, t));
    let s = world.spawn((AnalyticSphere { radius: -2.0 }, Transform::default()));
    let gone = world.spawn((store.meshes.insert(Mesh::cube(1.0)),));
    propagate_transforms(&mut world);
    let mut list = DrawList::default();
    list.gather(&world, &store, GatherOptions::default());
    let get = |list: &DrawList, e| *list.items.iter().find(|i| i.entity == e).unwrap();
    let g = get(&list, e).transform.0;
    let cube = store.meshes.get(mesh).unwrap();
    let want = Aabb::from_points(
        &cube
            .positions
            .iter()
            .map(|p| g.transform_point3(*p))
            .collect::<Vec<_>>(),
    );
    let b = get(&list, e).bounds;
    assert!(b.min.cmple(want.min + 1e-4).all() && b.max.cmpge(want.max - 1e-4).all());
    assert_eq!(get(&list, s).bounds.max, Vec3::splat(2.0));
    assert_eq!(get(&list, s).sphere, Some(2.0));
    assert_eq!(get(&list, s).mesh, None);
    // A mesh edit (a new generation) is seen; a removed mesh has no bounds.
    store.meshes.replace(mesh, Mesh::cube(20.0));
    let m = get(&list, gone).mesh.unwrap();
    store.meshes.remove(m);
    list.gather(&world, &store, GatherOptions::default());
    assert!(get(&list, e).bounds.max.length() > b.max.length() * 5.0);
    assert!(get(&list, gone).bounds.is_empty());
}

#[test]
fn hidden_entities_and_hair_are_listed_with_their_flags() {
    let mut store = AssetStore::new();
    let mut world = World::new();
    let polyline = vec![vec![Vec3::ZERO, Vec3::Y]];
    let strands = store
        .strands
        .insert(Strands::new(polyline, 0.01, 0.0).unwrap());
    let fibre = Fibre::default();
    // A mesh the store does not hold: listed, with empty bounds.
    let missing = store.meshes.insert(Mesh::cube(1.0));
    store.meshes.remove(missing);
    world.spawn((Hair { strands, fibre }, Visible(false), NotShadowCaster));
    let h = world.spawn((missing, NotShadowReceiver, Visible(false)));
    let list = DrawList::of(&world, &store, GatherOptions::default());
    assert_eq!(list.hair.len(), 1);
    assert!(!list.hair[0].visible && !list.hair[0].casts && list.hair[0].receives);
    assert_eq!(list.items.len(), 1);
    assert_eq!(list.items[0].entity, h);
    assert!(!list.items[0].visible && list.items[0].casts && !list.items[0].receives);
    assert!(list.items[0].bounds.is_empty());
    assert_eq!(list.visible().count(), 0);
    assert!(!list.has_ray_traced());
}
