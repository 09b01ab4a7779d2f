//! glTF materials import as the glTF metallic-roughness BRDF, whatever pass draws them: a
//! transmissive material, which makes its entity ray-traced, keeps it in the tracer too.

use glam::Vec3;
use radiant_assets::Model;
use radiant_scene::{Brdf, MetallicRoughness, Shading};

#[test]
fn metallic_roughness_materials_import_as_the_gltf_brdf_in_every_pass() {
    let dir = std::env::temp_dir().join(format!("radiant-gltf-materials-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bin: Vec<u8> = [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]
        .iter()
        .flatten()
        .flat_map(|c| c.to_le_bytes())
        .collect();
    std::fs::write(dir.join("tri.bin"), &bin).unwrap();
    let path = dir.join("two.gltf");
    std::fs::write(
        &path,
        r#"{"asset":{"version":"2.0"},"extensionsUsed":["KHR_materials_transmission"],
        "scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],
        "meshes":[{"primitives":[{"attributes":{"POSITION":0},"material":0},
                                 {"attributes":{"POSITION":0},"material":1}]}],
        "materials":[
          {"name":"plastic","pbrMetallicRoughness":{"baseColorFactor":[0.8,0.2,0.1,1],"metallicFactor":0,"roughnessFactor":0.5}},
          {"name":"glass","pbrMetallicRoughness":{"metallicFactor":0,"roughnessFactor":0.5},
           "extensions":{"KHR_materials_transmission":{"transmissionFactor":1}}}],
        "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}],
        "bufferViews":[{"buffer":0,"byteLength":36}],"buffers":[{"uri":"tri.bin","byteLength":36}]}"#,
    )
    .unwrap();
    let model = Model::load(&path, None).unwrap_or_else(|e| panic!("{e}"));
    let [plastic, glass] = [&model.materials[0], &model.materials[1]];
    assert_eq!(plastic.shading, Shading::Phong, "evaluated per pixel");
    assert_eq!(glass.shading, Shading::RayTraced, "transmission is traced");
    let brdf = |metallic, roughness| {
        Brdf::Gltf(MetallicRoughness {
            metallic,
            roughness,
            ..MetallicRoughness::default()
        })
    };
    assert_eq!(plastic.material.brdf, brdf(0.0, 0.5), "{plastic:?}");
    assert_eq!(
        plastic.material.kd,
        Vec3::new(0.8, 0.2, 0.1),
        "the base colour"
    );
    assert_eq!(glass.material.brdf, brdf(0.0, 0.5), "{glass:?}");
    assert_eq!(glass.material.kt, Vec3::ONE);
    assert_eq!(
        glass.material.kd,
        Vec3::ZERO,
        "all of the base is transmitted"
    );
    std::fs::remove_dir_all(&dir).ok();
}
