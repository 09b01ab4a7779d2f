//! Scenes made by others, rebuilt at test time from their published numbers, as glTF.
//!
//! - [`mitsuba_cornell_box`]: Mitsuba 3's own Cornell box, `mi.cornell_box()` in its Python
//!   API (`src/python/python/util.py`): five walls and a lamp as rectangles, two boxes as cubes,
//!   each placed by its `to_world` transform, Lambertian reflectances in RGB and the lamp's
//!   radiance. Only the numbers are taken from it.

use std::f32::consts::PI;

use crate::gltf_writer::{Accessor, GltfWriter};

/// How [`mitsuba_cornell_box`] writes its shapes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CornellOptions {
    /// Each shape's `to_world` as its node's translation, rotation and scale (`false`), or
    /// applied to its vertices, with identity nodes (`true`).
    pub baked: bool,
    /// Write vertex normals (Mitsuba's rectangle and cube have face normals); the issue's
    /// file had none.
    pub normals: bool,
}

/// A rotation about `axis` by `degrees`, as a quaternion `[x, y, z, w]`.
fn axis_angle(axis: [f32; 3], degrees: f32) -> [f32; 4] {
    let h = degrees.to_radians() * 0.5;
    let (s, c) = h.sin_cos();
    [axis[0] * s, axis[1] * s, axis[2] * s, c]
}

fn rotate(q: [f32; 4], v: [f32; 3]) -> [f32; 3] {
    // v + 2w (u × v) + 2 u × (u × v), with u the vector part.
    let u = [q[0], q[1], q[2]];
    let cross = |a: [f32; 3], b: [f32; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let t = cross(u, v).map(|x| 2.0 * x);
    let ut = cross(u, t);
    [0, 1, 2].map(|i| v[i] + q[3] * t[i] + ut[i])
}

/// One of Mitsuba's shapes: its kind, `to_world` (translate · rotate · scale), material.
struct Shape {
    name: &'static str,
    cube: bool,
    translate: [f32; 3],
    rotation: [f32; 4],
    scale: [f32; 3],
    reflectance: [f32; 3],
    radiance: [f32; 3],
}

/// Mitsuba's rectangle: [−1, 1]² in the z = 0 plane, facing +z.
fn rectangle() -> (Vec<[f32; 3]>, Vec<[f32; 3]>, Vec<u32>) {
    let p = vec![
        [-1.0, -1.0, 0.0],
        [1.0, -1.0, 0.0],
        [1.0, 1.0, 0.0],
        [-1.0, 1.0, 0.0],
    ];
    (p, vec![[0.0, 0.0, 1.0]; 4], vec![0, 1, 2, 2, 3, 0])
}

/// Mitsuba's cube: [−1, 1]³, each face with its own four vertices, wound outwards.
fn cube() -> (Vec<[f32; 3]>, Vec<[f32; 3]>, Vec<u32>) {
    let (mut p, mut n, mut i) = (Vec::new(), Vec::new(), Vec::new());
    for axis in 0..3 {
        for sign in [1.0f32, -1.0] {
            let mut normal = [0.0; 3];
            normal[axis] = sign;
            // u, v with u × v = normal.
            let mut u = [0.0; 3];
            u[(axis + 1) % 3] = 1.0;
            let mut v = [0.0; 3];
            v[(axis + 2) % 3] = sign;
            let base = p.len() as u32;
            for (a, b) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                p.push([0, 1, 2].map(|k| normal[k] + a * u[k] + b * v[k]));
                n.push(normal);
            }
            i.extend([base, base + 1, base + 2, base + 2, base + 3, base]);
        }
    }
    (p, n, i)
}

/// Mitsuba 3's `mi.cornell_box()` as a glTF document: eight shapes (the lamp, floor, ceiling,
/// back, green and red walls, the small and the large box), each a node with a mesh and a
/// Lambertian metallic-roughness material (metallic 0, roughness 1,
/// `KHR_materials_specular` factor 0), the lamp's radiance as `emissiveFactor` ×
/// `KHR_materials_emissive_strength`; no `doubleSided`; and Mitsuba's camera (at (0, 0, 3.9)
/// looking at the origin, 39.3077° field of view, square). The walls and lamp face into the
/// room (the lamp down), the boxes' faces outwards.
pub fn mitsuba_cornell_box(options: CornellOptions) -> GltfWriter {
    let white = [0.885809, 0.698859, 0.666422];
    let green = [0.105421, 0.37798, 0.076425];
    let red = [0.570068, 0.0430135, 0.0443706];
    let x = [1.0, 0.0, 0.0];
    let y = [0.0, 1.0, 0.0];
    let none = [0.0; 3];
    let shape = |name, cube, translate, rotation, scale, reflectance, radiance| Shape {
        name,
        cube,
        translate,
        rotation,
        scale,
        reflectance,
        radiance,
    };
    let shapes = [
        shape(
            "light",
            false,
            [0.0, 0.99, 0.01],
            axis_angle(x, 90.0),
            [0.23, 0.19, 0.19],
            white,
            [18.387, 13.9873, 6.75357],
        ),
        shape(
            "floor",
            false,
            [0.0, -1.0, 0.0],
            axis_angle(x, -90.0),
            [1.0; 3],
            white,
            none,
        ),
        shape(
            "ceiling",
            false,
            [0.0, 1.0, 0.0],
            axis_angle(x, 90.0),
            [1.0; 3],
            white,
            none,
        ),
        shape(
            "back",
            false,
            [0.0, 0.0, -1.0],
            [0.0, 0.0, 0.0, 1.0],
            [1.0; 3],
            white,
            none,
        ),
        shape(
            "green-wall",
            false,
            [1.0, 0.0, 0.0],
            axis_angle(y, -90.0),
            [1.0; 3],
            green,
            none,
        ),
        shape(
            "red-wall",
            false,
            [-1.0, 0.0, 0.0],
            axis_angle(y, 90.0),
            [1.0; 3],
            red,
            none,
        ),
        shape(
            "small-box",
            true,
            [0.335, -0.7, 0.38],
            axis_angle(y, -17.0),
            [0.3; 3],
            white,
            none,
        ),
        shape(
            "large-box",
            true,
            [-0.33, -0.4, -0.28],
            axis_angle(y, 18.25),
            [0.3, 0.61, 0.3],
            white,
            none,
        ),
    ];
    let mut w = GltfWriter::new("radiant-testdata: Mitsuba 3's mi.cornell_box()");
    w.extensions_used = vec![
        "KHR_materials_specular".into(),
        "KHR_materials_emissive_strength".into(),
    ];
    for s in &shapes {
        let (mut p, mut n, i) = if s.cube { cube() } else { rectangle() };
        if options.baked {
            for v in &mut p {
                let scaled = [0, 1, 2].map(|k| v[k] * s.scale[k]);
                let r = rotate(s.rotation, scaled);
                *v = [0, 1, 2].map(|k| r[k] + s.translate[k]);
            }
            for v in &mut n {
                // Scale is positive and the normals axis-aligned in the shape's space.
                *v = rotate(s.rotation, *v);
            }
        }
        let positions = w.accessor(Accessor::vec3_f32(&p));
        let indices = w.accessor(Accessor::indices(&i));
        let normals = if options.normals {
            format!(r#","NORMAL":{}"#, w.accessor(Accessor::floats(&n)))
        } else {
            String::new()
        };
        let strength = s.radiance.iter().copied().fold(0.0f32, f32::max);
        let emissive = if strength > 0.0 {
            format!(
                r#","emissiveFactor":{:?},"extensions":{{"KHR_materials_specular":{{"specularFactor":0}},"KHR_materials_emissive_strength":{{"emissiveStrength":{strength:?}}}}}"#,
                s.radiance.map(|e| e / strength)
            )
        } else {
            r#","extensions":{"KHR_materials_specular":{"specularFactor":0}}"#.into()
        };
        let [r, g, b] = s.reflectance;
        let material = w.material(&format!(
            r#"{{"name":"{}","pbrMetallicRoughness":{{"baseColorFactor":[{r:?},{g:?},{b:?},1.0],"metallicFactor":0.0,"roughnessFactor":1.0}}{emissive}}}"#,
            s.name
        ));
        let mesh = w.mesh_json(&format!(
            r#"{{"name":"{}","primitives":[{{"attributes":{{"POSITION":{positions}{normals}}},"indices":{indices},"material":{material}}}]}}"#,
            s.name
        ));
        let node = if options.baked {
            format!(r#"{{"name":"{}","mesh":{mesh}}}"#, s.name)
        } else {
            format!(
                r#"{{"name":"{}","mesh":{mesh},"translation":{:?},"rotation":{:?},"scale":{:?}}}"#,
                s.name, s.translate, s.rotation, s.scale
            )
        };
        w.node(&node);
    }
    // Mitsuba's camera looks from (0, 0, 3.9) at the origin, along −z, as a glTF camera does
    // with no rotation; `fov_axis` "smaller" of a square image is its vertical field of view.
    let camera = w.camera(&format!(
        r#"{{"type":"perspective","perspective":{{"yfov":{:?},"aspectRatio":1.0,"znear":0.001,"zfar":100.0}}}}"#,
        39.3077f32 * PI / 180.0
    ));
    w.node(&format!(
        r#"{{"name":"camera","camera":{camera},"translation":[0.0,0.0,3.9]}}"#
    ));
    w
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cube_is_wound_outwards_and_the_lamp_faces_down() {
        let (p, _, i) = cube();
        for t in i.chunks(3) {
            let [a, b, c] = [p[t[0] as usize], p[t[1] as usize], p[t[2] as usize]];
            let e1 = [0, 1, 2].map(|k| b[k] - a[k]);
            let e2 = [0, 1, 2].map(|k| c[k] - a[k]);
            let n = [
                e1[1] * e2[2] - e1[2] * e2[1],
                e1[2] * e2[0] - e1[0] * e2[2],
                e1[0] * e2[1] - e1[1] * e2[0],
            ];
            let centre = [0, 1, 2].map(|k| (a[k] + b[k] + c[k]) / 3.0);
            let outwards: f32 = (0..3).map(|k| n[k] * centre[k]).sum();
            assert!(outwards > 0.0, "{t:?}");
        }
        let down = rotate(axis_angle([1.0, 0.0, 0.0], 90.0), [0.0, 0.0, 1.0]);
        assert!((down[1] + 1.0).abs() < 1e-6, "{down:?}");
        let floor_up = rotate(axis_angle([1.0, 0.0, 0.0], -90.0), [0.0, 0.0, 1.0]);
        assert!((floor_up[1] - 1.0).abs() < 1e-6, "{floor_up:?}");
        let red_right = rotate(axis_angle([0.0, 1.0, 0.0], 90.0), [0.0, 0.0, 1.0]);
        assert!((red_right[0] - 1.0).abs() < 1e-6, "{red_right:?}");
    }
}
