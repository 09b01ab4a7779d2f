//! Intersection robustness: pbrt-v4's `Triangle.Watertight` and `Triangle.Reintersect` ported,
//! degenerate rays, shadow acne at every scale, and BVH builds on hostile input.

use glam::{Quat, Vec3};
use radiant_assets::AssetStore;
use radiant_scene::{
    DirectionalLight, DrawList, GatherOptions, Material, Mesh, PointLight, Shading, Transform,
    propagate_transforms,
};
use radiant_trace::bvh::{Bvh, MAX_DEPTH, MAX_LEAF, PrimBounds};
use radiant_trace::ray::{Ray, spawn_ray};
use radiant_trace::sampling::Rng;
use radiant_trace::triangle::{RayPrep, TriangleBlas, hit_point, intersect_triangle};
use radiant_trace::{SceneCache, TraceScene};

fn random_direction(rng: &mut Rng) -> Vec3 {
    let z = 1.0 - 2.0 * rng.f32();
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = std::f32::consts::TAU * rng.f32();
    Vec3::new(r * phi.cos(), r * phi.sin(), z)
}

/// A closed sphere whose vertices are pushed in and out at random, so no two triangles share a
/// plane and edges meet at every angle.
fn jittered_sphere(rng: &mut Rng) -> Mesh {
    let mut m = Mesh::icosphere(1.0, 4);
    // The icosphere duplicates seam and pole vertices for UVs; weld them so the surface is
    // closed in the watertight sense (shared edges use identical vertices).
    let mut welded: Vec<Vec3> = Vec::new();
    let mut remap = Vec::with_capacity(m.positions.len());
    for p in &m.positions {
        match welded.iter().position(|q| q.distance(*p) < 1e-6) {
            Some(i) => remap.push(i as u32),
            None => {
                welded.push(*p);
                remap.push(welded.len() as u32 - 1);
            }
        }
    }
    for p in &mut welded {
        *p *= 0.7 + 0.6 * rng.f32();
    }
    m.indices = m.indices.iter().map(|&i| remap[i as usize]).collect();
    m.positions = welded;
    m.normals = vec![Vec3::Y; m.positions.len()];
    m.uvs.clear();
    m
}

/// Casts a million random rays from inside `mesh` (closed) and about a million aimed at its
/// vertices and edges, through `blas`: how many there were and how many escaped.
fn escaping_rays(mesh: &Mesh, blas: &TriangleBlas, rng: &mut Rng) -> (usize, usize, usize) {
    let mut misses = 0;
    let n = 1_000_000;
    // Random rays from random interior points.
    for _ in 0..n {
        let o = random_direction(rng) * 0.6 * rng.f32();
        let d = random_direction(rng);
        if blas
            .intersect(&RayPrep::new(&Ray::new(o, d)), f32::INFINITY)
            .is_none()
        {
            misses += 1;
        }
    }
    // Rays aimed exactly at vertices and at points on edges.
    let mut aimed = 0;
    for t in mesh.indices.chunks_exact(3) {
        let p = [0, 1, 2].map(|k| mesh.positions[t[k] as usize]);
        for k in 0..3 {
            let targets = [
                p[k],
                (p[k] + p[(k + 1) % 3]) * 0.5,
                p[k] + (p[(k + 1) % 3] - p[k]) * rng.f32(),
            ];
            for target in targets {
                for _ in 0..55 {
                    let o = random_direction(rng) * 0.5 * rng.f32();
                    aimed += 1;
                    if blas
                        .intersect(&RayPrep::new(&Ray::new(o, target - o)), f32::INFINITY)
                        .is_none()
                    {
                        misses += 1;
                    }
                }
            }
        }
    }
    (n, aimed, misses)
}

#[test]
fn watertight_no_ray_from_inside_escapes() {
    let mut rng = Rng::new(42, 7);
    let mesh = jittered_sphere(&mut rng);
    // With spatial splits too: a triangle cut between leaves must still be found from every
    // leaf box its part is in.
    for (name, blas) in [
        ("binned SAH", TriangleBlas::new(&mesh)),
        (
            "spatial splits",
            TriangleBlas::with_spatial_splits(&mesh.positions, &mesh.indices),
        ),
    ] {
        let (n, aimed, misses) = escaping_rays(&mesh, &blas, &mut rng);
        println!(
            "{name}: {n} random rays and {aimed} rays at vertices and edges of a closed jittered sphere ({} triangles, {} references): {misses} escaped",
            mesh.triangle_count(),
            blas.bvh.order.len()
        );
        assert!(aimed >= 1_000_000, "only {aimed} aimed rays");
        assert_eq!(misses, 0, "{name}: {misses} rays escaped a closed surface");
    }
}

#[test]
fn spatial_splits_cut_long_triangles_and_change_no_hit() {
    // Long thin triangles crossing each other at every angle, the case spatial splits are
    // for, and small ones among them.
    let mut rng = Rng::new(5, 5);
    let (mut positions, mut indices) = (Vec::new(), Vec::new());
    for i in 0..3000u32 {
        let c = Vec3::new(rng.f32(), rng.f32(), rng.f32()) * 10.0;
        let long = if i % 3 == 0 { 8.0 } else { 0.3 };
        let a = random_direction(&mut rng) * long;
        let b = random_direction(&mut rng) * 0.2;
        positions.extend([c - a, c + a, c + b]);
        indices.extend([3 * i, 3 * i + 1, 3 * i + 2]);
    }
    let plain = TriangleBlas::from_triangles(&positions, &indices);
    let split = TriangleBlas::with_spatial_splits(&positions, &indices);
    let refs = split.bvh.order.len();
    println!(
        "3000 triangles: {refs} references with spatial splits; {} and {} binary nodes",
        plain.bvh.nodes.len(),
        split.bvh.nodes.len()
    );
    assert!(refs > 3000, "nothing was cut: {refs} references");
    assert!(refs <= 4500, "more than 1.5 references a triangle: {refs}");
    assert_eq!(split.triangle_count(), 3000);
    // The same nearest hit (distance bits and triangle) for every ray, and the same answer
    // to every shadow query.
    let mut hits = 0;
    for _ in 0..200_000 {
        let o = Vec3::new(rng.f32(), rng.f32(), rng.f32()) * 14.0 - Vec3::splat(2.0);
        let ray = RayPrep::new(&Ray::new(o, random_direction(&mut rng)));
        let t_max = 3.0 * rng.f32();
        let a = plain.intersect(&ray, f32::INFINITY);
        let b = split.intersect(&ray, f32::INFINITY);
        assert_eq!(
            a.map(|(s, h)| (plain.prim[s], h.t.to_bits())),
            b.map(|(s, h)| (split.prim[s], h.t.to_bits())),
            "ray from {o}"
        );
        assert_eq!(plain.occluded(&ray, t_max), split.occluded(&ray, t_max));
        hits += a.is_some() as u32;
    }
    assert!(hits > 50_000, "too few rays hit anything: {hits}");
}

#[test]
fn reintersect_spawned_rays_never_hit_their_own_triangle() {
    let mut rng = Rng::new(7, 11);
    let mut tried = 0;
    let mut self_hits = 0;
    for _ in 0..1000 {
        // Coordinates from 1e-8 to 1e8: a random scale and a random offset, both log-uniform.
        let scale = 10f32.powf(-8.0 + 16.0 * rng.f32());
        let offset = random_direction(&mut rng) * 10f32.powf(-8.0 + 16.0 * rng.f32());
        let p = [0; 3].map(|_| offset + random_direction(&mut rng) * scale);
        if radiant_scene::mesh::is_degenerate(p[0], p[1], p[2]) {
            continue;
        }
        // A ray that hits the triangle's interior.
        let b = {
            let (u, v) = (rng.f32(), rng.f32());
            let (u, v) = if u + v > 1.0 {
                (1.0 - u, 1.0 - v)
            } else {
                (u, v)
            };
            [1.0 - u - v, u, v]
        };
        let target = p[0] * b[0] + p[1] * b[1] + p[2] * b[2];
        let o = target + random_direction(&mut rng) * scale * 2.0;
        let prep = RayPrep::new(&Ray::new(o, target - o));
        let Some(hit) = intersect_triangle(&prep, f32::INFINITY, p[0], p[1], p[2]) else {
            continue;
        };
        let ip = hit_point(hit.b, p[0], p[1], p[2]);
        let n = (p[1] - p[0]).cross(p[2] - p[0]).normalize();
        for _ in 0..100 {
            let w = random_direction(&mut rng);
            let r = spawn_ray(&ip, n, w);
            tried += 1;
            if intersect_triangle(&RayPrep::new(&r), f32::INFINITY, p[0], p[1], p[2]).is_some() {
                self_hits += 1;
            }
        }
    }
    println!(
        "{tried} spawned rays from random triangles at scales 1e-8..1e8: {self_hits} re-hit their own triangle"
    );
    assert!(tried > 50_000, "only {tried} rays tried");
    assert_eq!(self_hits, 0);
}

#[test]
fn axis_parallel_and_in_plane_rays_never_give_nan() {
    let p = [Vec3::ZERO, Vec3::X, Vec3::Y];
    let dirs = [
        Vec3::X,
        Vec3::Y,
        Vec3::Z,
        Vec3::NEG_X,
        Vec3::NEG_Z,
        Vec3::new(1.0, 1.0, 0.0),
        Vec3::ZERO,
    ];
    let origins = [
        Vec3::new(-1.0, 0.25, 0.0),
        Vec3::new(0.25, -1.0, 0.0),
        Vec3::new(0.25, 0.25, -1.0),
        Vec3::new(0.0, 0.0, 0.0),
        Vec3::new(0.5, 0.5, 0.0),
    ];
    let blas = TriangleBlas::from_triangles(&p, &[0, 1, 2]);
    for o in origins {
        for d in dirs {
            let prep = RayPrep::new(&Ray::new(o, d));
            if let Some(h) = intersect_triangle(&prep, f32::INFINITY, p[0], p[1], p[2]) {
                assert!(
                    h.t.is_finite() && h.t > 0.0 && h.b.iter().all(|x| x.is_finite()),
                    "{o} {d}: {h:?}"
                );
            }
            if let Some((_, h)) = blas.intersect(&prep, f32::INFINITY) {
                assert!(h.t.is_finite() && h.t > 0.0, "{o} {d}: {h:?}");
            }
        }
    }
    // The perpendicular axis-parallel ray does hit.
    let prep = RayPrep::new(&Ray::new(Vec3::new(0.25, 0.25, -1.0), Vec3::Z));
    let h =
        intersect_triangle(&prep, f32::INFINITY, p[0], p[1], p[2]).expect("perpendicular ray hits");
    assert!((h.t - 1.0).abs() < 1e-6);
}

/// A lit plane at `scale` and `offset`, a light high above: every pixel must see the light.
fn wrongly_shadowed_fraction(scale: f32, offset: Vec3) -> (f64, u64) {
    let mut world = hecs::World::new();
    let mut store = AssetStore::new();
    let plane = store.meshes.insert(Mesh::plane(1.0, 1.0, 16));
    let white = store.materials.insert(Material::diffuse(Vec3::ONE));
    let t = Transform {
        translation: offset,
        rotation: Quat::from_rotation_x(0.3) * Quat::from_rotation_z(0.2),
        scale: Vec3::splat(scale),
    };
    world.spawn((t, plane, white, Shading::RayTraced));
    world.spawn((
        PointLight::new(1.0),
        Transform::from_translation(offset + t.rotation * Vec3::Y * scale * 3.0),
    ));
    world.spawn((DirectionalLight::new(
        Vec3::ONE,
        t.rotation * Vec3::new(0.3, -1.0, 0.2),
    ),));
    propagate_transforms(&mut world);
    let (scene, _) = SceneCache::new().build(&world, &store, |_| true);
    let mut rng = Rng::new(5, 5);
    let (mut shadowed, mut total) = (0u64, 0u64);
    for _ in 0..4000 {
        let local = Vec3::new(rng.f32() - 0.5, 0.0, rng.f32() - 0.5) * 0.98;
        let target = t.to_affine().transform_point3(local);
        let eye = target + t.rotation * Vec3::new(0.2, 1.0, 0.4) * scale * 2.0;
        let ray = Ray::new(eye, target - eye);
        let Some(hit) = scene.intersect(&ray) else {
            continue;
        };
        let it = scene.interaction(&ray, &hit);
        for light in &scene.lights.lights {
            let inc = radiant_shading::incident(light, it.p.p).unwrap();
            let shadow = match light {
                radiant_scene::WorldLight::Point { position, .. } => {
                    radiant_trace::ray::spawn_ray_to(&it.p, it.ng, *position)
                }
                _ => spawn_ray(&it.p, it.ng, inc.direction),
            };
            total += 1;
            if scene.occluded(&shadow) {
                shadowed += 1;
            }
        }
    }
    (shadowed as f64 / total.max(1) as f64, total)
}

#[test]
fn no_shadow_acne_at_any_scale_or_distance() {
    let mut cases = 0;
    // Every scale from 1e-3 to 1e5 at the origin, and 1e5 from the origin at the scales f32 can
    // still resolve there (its spacing at 1.3e5 is 0.008, so a millimetre plane collapses).
    let far = Vec3::new(1e5, -3e4, 7e4);
    let cases_list = [
        (1e-3f32, Vec3::ZERO),
        (1e-2, Vec3::ZERO),
        (1.0, Vec3::ZERO),
        (1e2, Vec3::ZERO),
        (1e4, Vec3::ZERO),
        (1e5, Vec3::ZERO),
        (1.0, far),
        (1e2, far),
        (1e4, far),
        (1e5, far),
    ];
    for (scale, offset) in cases_list {
        let (fraction, rays) = wrongly_shadowed_fraction(scale, offset);
        println!(
            "scale {scale:e}, offset {:e}: wrongly shadowed {fraction} of {rays} shadow rays",
            offset.length()
        );
        assert!(
            rays >= 7000,
            "too few shadow rays ({rays}) at scale {scale}, offset {offset}"
        );
        assert_eq!(
            fraction, 0.0,
            "shadow acne at scale {scale}, offset {offset}"
        );
        cases += 1;
    }
    assert_eq!(cases, 10);
}

fn tri_bounds(t: &[[Vec3; 3]]) -> Vec<PrimBounds> {
    t.iter()
        .map(|c| PrimBounds {
            min: c[0].min(c[1]).min(c[2]),
            max: c[0].max(c[1]).max(c[2]),
        })
        .collect()
}

#[test]
fn bvh_build_stays_sane_on_hostile_input() {
    // One triangle.
    let one = TriangleBlas::from_triangles(&[Vec3::ZERO, Vec3::X, Vec3::Y], &[0, 1, 2]);
    assert_eq!(one.bvh.nodes.len(), 1);
    let r = RayPrep::new(&Ray::new(Vec3::new(0.2, 0.2, 1.0), Vec3::NEG_Z));
    assert!(one.intersect(&r, f32::INFINITY).is_some());

    // 10^6 identical triangles: all centroids equal, no plane separates them.
    let same = vec![[Vec3::ZERO, Vec3::X, Vec3::Y]; 1_000_000];
    let t0 = std::time::Instant::now();
    let bvh = Bvh::build(&tri_bounds(&same));
    let largest = bvh
        .nodes
        .iter()
        .filter(|n| n.is_leaf())
        .map(|n| n.b())
        .max()
        .unwrap();
    println!(
        "10^6 identical triangles: {:?}, {} nodes, depth {}, largest leaf {largest}",
        t0.elapsed(),
        bvh.nodes.len(),
        bvh.depth
    );
    assert!(largest as usize <= MAX_LEAF && bvh.depth <= MAX_DEPTH);
    // The same with spatial splits (10^5 of them: that build is on one thread), and
    // triangles with NaN or infinite corners among ordinary ones.
    let spatial = Bvh::build_spatial(&same[..100_000], 4);
    assert!(spatial.depth <= MAX_DEPTH && spatial.order.len() == 100_000);
    let mut odd = vec![[Vec3::ZERO, Vec3::X, Vec3::Y]; 1000];
    odd.extend([
        [Vec3::NAN, Vec3::X, Vec3::Y],
        [Vec3::INFINITY, Vec3::ZERO, Vec3::Z],
    ]);
    odd.extend((0..1000).map(|i| [Vec3::splat(i as f32), Vec3::splat(i as f32 + 50.0), Vec3::Z]));
    let spatial = Bvh::build_spatial(&odd, 4);
    assert!(spatial.depth <= MAX_DEPTH && spatial.order.len() >= odd.len());
    assert!(spatial.order.iter().all(|&i| (i as usize) < odd.len()));

    // Zero-area triangles: kept, never hit, and they do not hide real ones.
    let mut pos = vec![
        Vec3::ZERO,
        Vec3::X,
        Vec3::X * 2.0,
        Vec3::ZERO,
        Vec3::ZERO,
        Vec3::ZERO,
    ];
    pos.extend([
        Vec3::new(-1.0, -1.0, -0.5),
        Vec3::new(3.0, -1.0, -0.5),
        Vec3::new(0.0, 3.0, -0.5),
    ]);
    let slivers = TriangleBlas::from_triangles(&pos, &[0, 1, 2, 3, 4, 5, 6, 7, 8]);
    let r = RayPrep::new(&Ray::new(Vec3::new(1.0, 0.0, 1.0), Vec3::NEG_Z));
    let (slot, hit) = slivers
        .intersect(&r, f32::INFINITY)
        .expect("hits the real triangle");
    assert_eq!(slivers.prim[slot], 2);
    assert!((hit.t - 1.5).abs() < 1e-5);
}

#[test]
fn bvh_build_of_ten_million_triangles() {
    // A 2238 × 2238 vertex grid: 10 008 338 triangles.
    let n = 2238usize;
    let mut positions = Vec::with_capacity(n * n);
    for j in 0..n {
        for i in 0..n {
            let (x, z) = (i as f32 / n as f32, j as f32 / n as f32);
            positions.push(Vec3::new(x, (x * 40.0).sin() * (z * 30.0).cos() * 0.01, z));
        }
    }
    let mut indices = Vec::with_capacity((n - 1) * (n - 1) * 6);
    for j in 0..n - 1 {
        for i in 0..n - 1 {
            let a = (j * n + i) as u32;
            let (b, c, d) = (a + 1, a + n as u32, a + n as u32 + 1);
            indices.extend([a, c, b, b, c, d]);
        }
    }
    let t0 = std::time::Instant::now();
    let blas = TriangleBlas::from_triangles(&positions, &indices);
    let build = t0.elapsed();
    println!(
        "{} triangles: built in {build:?} on {} threads, {} nodes ({} MB), depth {}",
        blas.triangle_count(),
        rayon::current_num_threads(),
        blas.bvh.nodes.len(),
        blas.bvh.nodes.len() * 32 / 1_000_000,
        blas.bvh.depth
    );
    assert!(blas.triangle_count() >= 10_000_000);
    assert!(blas.bvh.depth <= MAX_DEPTH);
    // Sanity: rays straight down hit the grid where they should.
    let mut rng = Rng::new(1, 1);
    for _ in 0..10_000 {
        let (x, z) = (0.01 + rng.f32() * 0.98, 0.01 + rng.f32() * 0.98);
        let r = RayPrep::new(&Ray::new(Vec3::new(x, 1.0, z), Vec3::NEG_Y));
        let (_, h) = blas
            .intersect(&r, f32::INFINITY)
            .expect("the grid covers the unit square");
        let y = 1.0 - h.t;
        assert!(y.abs() <= 0.0101, "hit height {y}");
    }
}

#[test]
fn rebuilds_only_what_changed() {
    let mut world = hecs::World::new();
    let mut store = AssetStore::new();
    let ball = store.meshes.insert(Mesh::icosphere(0.5, 2));
    let cube = store.meshes.insert(Mesh::cube(1.0));
    let m = store.materials.insert(Material::default());
    let a = world.spawn((Transform::IDENTITY, ball, m, Shading::RayTraced));
    world.spawn((
        Transform::from_translation(Vec3::X * 3.0),
        cube,
        m,
        Shading::Phong,
    ));
    propagate_transforms(&mut world);
    // Through the frame's list, as the facade builds it: one list kept between frames and
    // gathered again each time, so its kept mesh bounds are exercised too.
    let mut cache = SceneCache::new();
    let mut list = DrawList::default();
    let mut build = |cache: &mut SceneCache,
                     world: &hecs::World,
                     store: &AssetStore|
     -> (TraceScene, radiant_trace::BuildStats) {
        list.gather(world, store, GatherOptions::default());
        cache.build_from(&list, store, true, |_| true)
    };

    let (_, first) = build(&mut cache, &world, &store);
    assert_eq!((first.blas_builds, first.tlas_rebuilt), (2, true));
    assert_eq!(first.instances_updated, 2);
    let (_, same) = build(&mut cache, &world, &store);
    assert_eq!(
        (same.blas_builds, same.tlas_rebuilt, same.instances_updated),
        (0, false, 0),
        "nothing changed: nothing rebuilt"
    );

    world.get::<&mut Transform>(a).unwrap().translation.y = 1.0;
    propagate_transforms(&mut world);
    let (scene, moved) = build(&mut cache, &world, &store);
    assert_eq!(
        (
            moved.blas_builds,
            moved.tlas_rebuilt,
            moved.instances_updated
        ),
        (0, true, 1),
        "moving remakes its instance and the TLAS only"
    );
    let ray = Ray::new(Vec3::new(0.0, 1.0, 5.0), Vec3::NEG_Z);
    assert!(
        scene.intersect(&ray).is_some(),
        "the moved sphere is where it moved to"
    );

    // Editing a mesh within the same bounds remakes only its BLAS: refitted, since its
    // triangles are the same ones.
    let mut edited = store.meshes.get(cube).unwrap().clone();
    for n in &mut edited.normals {
        *n = -*n;
    }
    store.meshes.replace(cube, edited);
    let (_, remeshed) = build(&mut cache, &world, &store);
    assert_eq!(
        (
            remeshed.blas_builds,
            remeshed.blas_refits,
            remeshed.tlas_rebuilt
        ),
        (0, 1, false)
    );
    assert_eq!(
        remeshed.instances_updated, 1,
        "the cube's instance holds the new mesh"
    );
    // The cube (12 triangles) is merged into the merged hierarchy of small meshes, the sphere
    // (320) is not: the new mesh remade that hierarchy, and moving the cube remakes it again,
    // not the TLAS.
    assert_eq!((remeshed.merged, remeshed.merged_rebuilt), (1, true));
    let (scene, cube_moved) = {
        let e = world
            .query::<(hecs::Entity, &Shading)>()
            .iter()
            .find(|(_, s)| **s == Shading::Phong)
            .map(|(e, _)| e)
            .unwrap();
        world.get::<&mut Transform>(e).unwrap().translation.z = -4.0;
        propagate_transforms(&mut world);
        build(&mut cache, &world, &store)
    };
    assert_eq!(
        (
            cube_moved.tlas_rebuilt,
            cube_moved.merged_rebuilt,
            cube_moved.instances_updated
        ),
        (false, true, 1)
    );
    let hit = scene
        .intersect(&Ray::new(Vec3::new(3.0, 0.0, 5.0), Vec3::NEG_Z))
        .expect("the moved cube is hit");
    assert!((hit.t - 8.5).abs() < 1e-4, "{}", hit.t);
    assert_eq!(scene.instance(hit.instance).shading, Shading::Phong);
    let (_, again) = build(&mut cache, &world, &store);
    assert!(!again.merged_rebuilt && !again.tlas_rebuilt, "{again:?}");
}

/// The cache keeps instances and emitters until what they are made from changes, and what it
/// returns is always what a fresh cache builds.
#[test]
fn cached_instances_and_emitters_match_a_fresh_build() {
    let mut world = hecs::World::new();
    let mut store = AssetStore::new();
    let panel = store.meshes.insert(Mesh::plane(1.0, 1.0, 2));
    let ball = store.meshes.insert(Mesh::icosphere(0.5, 1));
    let lamp = store.materials.insert(Material {
        emission: Vec3::splat(4.0),
        ..Material::default()
    });
    let paint = store.materials.insert(Material::diffuse(Vec3::splat(0.5)));
    let light = world.spawn((
        Transform::from_translation(Vec3::Y * 2.0),
        panel,
        lamp,
        Shading::RayTraced,
    ));
    let thing = world.spawn((Transform::IDENTITY, ball, paint, Shading::RayTraced));
    let mut cache = SceneCache::new();
    let mut step = |world: &mut hecs::World, store: &AssetStore, what: &str| {
        propagate_transforms(world);
        let (cached, stats) = cache.build(world, store, |_| true);
        let (fresh, _) = SceneCache::new().build(world, store, |_| true);
        assert_eq!(cached.len(), fresh.len(), "{what}");
        for (c, f) in cached.instances.iter().zip(&fresh.instances) {
            assert_eq!(
                (c.entity, c.to_world, c.to_object, c.material, c.shading),
                (f.entity, f.to_world, f.to_object, f.material, f.shading),
                "{what}"
            );
        }
        assert_eq!(cached.emitter_cdf, fresh.emitter_cdf, "{what}");
        assert_eq!(cached.emitter_of, fresh.emitter_of, "{what}");
        let corners = |s: &TraceScene| s.emitters.iter().map(|e| e.p).collect::<Vec<_>>();
        assert_eq!(corners(&cached), corners(&fresh), "{what}");
        stats
    };

    let first = step(&mut world, &store, "first");
    assert!(first.emitters_rebuilt);
    assert_eq!(first.instances_updated, 2);
    let same = step(&mut world, &store, "unchanged");
    assert_eq!((same.instances_updated, same.emitters_rebuilt), (0, false));

    // A non-emissive material edit remakes that instance, not the emitters.
    store.materials.get_mut(paint).unwrap().kd = Vec3::splat(0.9);
    let painted = step(&mut world, &store, "repainted");
    assert_eq!(
        (painted.instances_updated, painted.emitters_rebuilt),
        (1, false)
    );

    // Moving the thing keeps the emitters (unless the instance order changes, which the key
    // covers); moving the light or changing its emission gathers them again.
    world.get::<&mut Transform>(thing).unwrap().translation.x = 0.5;
    step(&mut world, &store, "thing moved");
    world.get::<&mut Transform>(light).unwrap().translation.y = 3.0;
    let moved = step(&mut world, &store, "light moved");
    assert!(moved.emitters_rebuilt);
    store.materials.get_mut(lamp).unwrap().emission = Vec3::splat(8.0);
    let brighter = step(&mut world, &store, "brighter");
    assert!(brighter.emitters_rebuilt);
    assert_eq!(brighter.instances_updated, 1);

    // Hiding and despawning drop instances; a hidden light takes its emitters with it.
    world
        .insert_one(light, radiant_scene::Visible(false))
        .unwrap();
    let hidden = step(&mut world, &store, "light hidden");
    assert!(hidden.emitters_rebuilt);
    world.despawn(thing).unwrap();
    step(&mut world, &store, "thing despawned");
    world.remove_one::<radiant_scene::Visible>(light).unwrap();
    let back = step(&mut world, &store, "light shown");
    assert_eq!(back.instances_updated, 1, "a returning entity is made anew");
}

#[test]
fn bvh_agrees_with_brute_force_including_rays_in_slab_planes() {
    // A height field on a 50 × 50 grid: node boxes share planes at every grid line, and rays
    // start exactly on them, axis-parallel, where a careless slab test computes 0 · ∞.
    let n = 50usize;
    let mut positions = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let (x, z) = (i as f32 / n as f32, j as f32 / n as f32);
            positions.push(Vec3::new(x, (x * 40.0).sin() * (z * 30.0).cos() * 0.01, z));
        }
    }
    let mut indices = Vec::new();
    for j in 0..n - 1 {
        for i in 0..n - 1 {
            let a = (j * n + i) as u32;
            indices.extend([
                a,
                a + n as u32,
                a + 1,
                a + 1,
                a + n as u32,
                a + n as u32 + 1,
            ]);
        }
    }
    let blas = TriangleBlas::from_triangles(&positions, &indices);
    let brute = |prep: &RayPrep| {
        indices
            .chunks_exact(3)
            .filter_map(|t| {
                intersect_triangle(
                    prep,
                    f32::INFINITY,
                    positions[t[0] as usize],
                    positions[t[1] as usize],
                    positions[t[2] as usize],
                )
            })
            .map(|h| h.t)
            .fold(f32::INFINITY, f32::min)
    };
    let mut rng = Rng::new(3, 3);
    let mut checked = 0;
    for j in 1..n - 1 {
        for i in 1..n - 1 {
            let (x, z) = (i as f32 / n as f32, j as f32 / n as f32);
            let dirs = [
                Vec3::NEG_Y,
                Vec3::new(0.0, -1.0, 1e-4),
                random_direction(&mut rng) - Vec3::Y * 2.0,
            ];
            for d in dirs {
                let prep = RayPrep::new(&Ray::new(Vec3::new(x, 1.0, z), d));
                let got = blas
                    .intersect(&prep, f32::INFINITY)
                    .map_or(f32::INFINITY, |h| h.1.t);
                assert_eq!(got, brute(&prep), "ray from ({x}, 1, {z}) along {d}");
                checked += 1;
            }
        }
    }
    // Rays lying in the grid's planes, parallel to an axis.
    for k in 0..n {
        let c = k as f32 / n as f32;
        for (o, d) in [
            (Vec3::new(-1.0, 0.0, c), Vec3::X),
            (Vec3::new(c, 0.0, -1.0), Vec3::Z),
            (Vec3::new(c, 0.005, 2.0), Vec3::NEG_Z),
        ] {
            let prep = RayPrep::new(&Ray::new(o, d));
            let got = blas
                .intersect(&prep, f32::INFINITY)
                .map_or(f32::INFINITY, |h| h.1.t);
            assert_eq!(got, brute(&prep), "ray from {o} along {d}");
            assert!(got.is_infinite() || got.is_finite() && got > 0.0);
            checked += 1;
        }
    }
    println!("{checked} rays: BVH and brute force agree");
}
