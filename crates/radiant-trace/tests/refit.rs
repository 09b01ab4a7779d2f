//! BVH refit: a hierarchy refitted to a new pose finds the same nearest hit for every ray as
//! one built anew over that pose, frame after frame, in meshes bent, scaled, rotated and
//! mirrored by real skinning; and it declines (so the cache rebuilds) where the triangles
//! changed or the pose drifted too far.

use glam::{Mat4, Quat, Vec3};
use radiant_scene::Mesh;
use radiant_scene::pose::{Influences, skin_mesh};
use radiant_trace::ray::Ray;
use radiant_trace::sampling::Rng;
use radiant_trace::triangle::{REFIT_COST_LIMIT, RayPrep, TriangleBlas};

fn random_direction(rng: &mut Rng) -> Vec3 {
    let z = 1.0 - 2.0 * rng.f32();
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = std::f32::consts::TAU * rng.f32();
    Vec3::new(r * phi.cos(), r * phi.sin(), z)
}

/// A limb: a sphere stretched along y (from −2 to 2), its upper half bound to joint 1 and its
/// lower half to joint 0, blended across the middle.
fn limb() -> (Mesh, Influences) {
    let mut mesh = Mesh::uv_sphere(1.0, 32, 24);
    for p in &mut mesh.positions {
        p.y *= 2.0;
    }
    let mut joints = Vec::new();
    let mut weights = Vec::new();
    for p in &mesh.positions {
        let w = ((p.y + 0.5) / 1.0).clamp(0.0, 1.0);
        joints.extend([0u16, 1]);
        weights.extend([1.0 - w, w]);
    }
    let influences = Influences {
        per_vertex: 2,
        joints,
        weights,
    };
    (mesh, influences)
}

/// Joint 1 bent by `angle` about z around the limb's middle, and the whole limb placed by
/// `at` (rotation, scale, translation; a negative scale mirrors it).
fn pose(angle: f32, at: Mat4) -> [Mat4; 2] {
    let bend = Mat4::from_rotation_z(angle);
    [at, at * bend]
}

/// Each ray's nearest hit in both hierarchies: the mesh triangle and the exact distance. A
/// ray through an edge shared by two triangles may name either (both at the same distance).
fn assert_same_hits(
    refitted: &TriangleBlas,
    rebuilt: &TriangleBlas,
    (center, size): (Vec3, f32),
    what: &str,
) {
    let mut rng = Rng::new(9, 3);
    let mut hits = 0;
    for i in 0..20_000 {
        // Half from outside towards the limb, half from points near its middle (inside it
        // or not) in any direction.
        let (o, d) = if i % 2 == 0 {
            let o = center + random_direction(&mut rng) * 12.0 * size;
            let target = center + random_direction(&mut rng) * 2.0 * size * rng.f32();
            (o, (target - o).normalize())
        } else {
            (
                center + random_direction(&mut rng) * size * rng.f32(),
                random_direction(&mut rng),
            )
        };
        let prep = RayPrep::new(&Ray::new(o, d));
        let a = refitted.intersect(&prep, f32::INFINITY);
        let b = rebuilt.intersect(&prep, f32::INFINITY);
        match (a, b) {
            (None, None) => {}
            (Some((sa, ha)), Some((sb, hb))) => {
                hits += 1;
                assert_eq!(
                    ha.t.to_bits(),
                    hb.t.to_bits(),
                    "{what}: ray {i} hits at {} refitted, {} rebuilt",
                    ha.t,
                    hb.t
                );
                if refitted.prim[sa] != rebuilt.prim[sb] {
                    assert_eq!(ha.t, hb.t, "{what}: ray {i} names another triangle");
                }
            }
            (a, b) => panic!("{what}: ray {i}: refitted {a:?}, rebuilt {b:?}"),
        }
        assert_eq!(
            refitted.occluded(&prep, f32::INFINITY),
            rebuilt.occluded(&prep, f32::INFINITY),
            "{what}: ray {i} is occluded in one only"
        );
    }
    assert!(
        hits > 5_000,
        "{what}: only {hits} rays hit: the test aims badly"
    );
}

#[test]
fn a_refitted_hierarchy_finds_the_hits_of_a_rebuilt_one_frame_after_frame() {
    let (rest, influences) = limb();
    let placements = [
        ("identity", Mat4::IDENTITY),
        (
            "rotated, scaled and moved",
            Mat4::from_scale_rotation_translation(
                Vec3::splat(3.5),
                Quat::from_euler(glam::EulerRot::XYZ, 0.7, -1.2, 0.3),
                Vec3::new(40.0, -7.0, 3.0),
            ),
        ),
        (
            "small and mirrored",
            Mat4::from_scale(Vec3::new(-0.01, 0.01, 0.01)),
        ),
    ];
    for (name, at) in placements {
        // Built in the first pose, then refitted frame after frame (each from the last), as
        // the scene cache does while a clip plays.
        let first = skin_mesh(&rest, &influences, &pose(0.0, at));
        let mut blas = TriangleBlas::new(&first);
        let mut refits = 0;
        for frame in 1..=12 {
            let angle = frame as f32 * 0.12;
            let posed = skin_mesh(&rest, &influences, &pose(angle, at));
            let rebuilt = TriangleBlas::new(&posed);
            match blas.refit(&posed.positions, &posed.indices) {
                Some(r) => {
                    blas = r;
                    refits += 1;
                }
                None => {
                    assert!(blas.cost_growth() > 1.0, "{name}: declined without drift");
                    blas = rebuilt.clone();
                }
            }
            assert!(blas.cost_growth() <= REFIT_COST_LIMIT, "{name}");
            let center = at.transform_point3(Vec3::ZERO);
            let size = at.transform_vector3(Vec3::Y).length();
            assert_same_hits(
                &blas,
                &rebuilt,
                (center, size),
                &format!("{name}, frame {frame}"),
            );
        }
        // A bend of up to 80° keeps most frames refitted.
        assert!(refits >= 6, "{name}: only {refits} of 12 frames refitted");
    }
}

#[test]
fn a_refit_declines_other_triangles_and_a_pose_far_from_the_built_one() {
    let (rest, _) = limb();
    let blas = TriangleBlas::new(&rest);
    assert!(
        blas.refit(&rest.positions, &rest.indices).is_some(),
        "the same pose refits"
    );
    assert!((blas.cost_growth() - 1.0).abs() < 1e-6);
    // Fewer triangles, an index past the vertices, a NaN corner: not the same triangles.
    assert!(
        blas.refit(&rest.positions, &rest.indices[3..]).is_none(),
        "a triangle fewer"
    );
    let mut bad = rest.indices.clone();
    bad[4] = rest.positions.len() as u32;
    assert!(
        blas.refit(&rest.positions, &bad).is_none(),
        "an index out of range"
    );
    let mut nan = rest.positions.clone();
    nan[7].x = f32::NAN;
    assert!(blas.refit(&nan, &rest.indices).is_none(), "a NaN corner");
    // The same triangles, each moved rigidly to a random place (a mesh blown apart): a tree
    // built for them would group them anew, the refitted one's boxes overlap everywhere.
    let soup: Vec<Vec3> = rest
        .indices
        .iter()
        .map(|&i| rest.positions[i as usize])
        .collect();
    let corners: Vec<u32> = (0..soup.len() as u32).collect();
    let blas = TriangleBlas::from_triangles(&soup, &corners);
    let mut rng = Rng::new(5, 1);
    let exploded: Vec<Vec3> = soup
        .chunks_exact(3)
        .flat_map(|t| {
            let offset = random_direction(&mut rng) * 4.0 * rng.f32();
            t.iter().map(move |p| *p + offset).collect::<Vec<_>>()
        })
        .collect();
    assert!(
        blas.refit(&exploded, &corners).is_none(),
        "a mesh blown apart is rebuilt"
    );
    // A rigid move of the whole mesh changes nothing.
    let moved: Vec<Vec3> = soup.iter().map(|p| *p * 3.0 + Vec3::X * 9.0).collect();
    let refitted = blas.refit(&moved, &corners).expect("a rigid move refits");
    assert!((refitted.cost_growth() - 1.0).abs() < 1e-3);
}
