//! Scene files: the showcase parses and spawns; malformed files give errors that name the file,
//! line, column and field, with a suggestion where one makes sense.

use radiant_scene::{
    Assets, GlobalTransform, LightKind, Scene, SceneError, Shading, collect_lights,
    propagate_transforms,
};

const SHOWCASE: &str = include_str!("../../../assets/scenes/showcase.toml");

fn invalid(text: &str) -> String {
    match Scene::parse(text, "bad.toml") {
        Ok(_) => panic!("expected an error for:\n{text}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn showcase_parses_and_spawns() {
    let scene = Scene::parse(SHOWCASE, "showcase.toml").unwrap_or_else(|e| panic!("{e}"));
    let kinds: Vec<&str> = scene.lights.iter().map(|l| l.light.name()).collect();
    assert_eq!(kinds, ["directional", "point", "spot", "ambient"]);
    let models: Vec<&str> = scene
        .entities
        .iter()
        .map(|e| e.shading.map_or(Shading::Phong.name(), |m| m.name()))
        .collect();
    assert_eq!(
        models,
        [
            "phong",
            "flat",
            "gouraud",
            "phong",
            "blinn-phong",
            "ray-traced",
            "ray-traced"
        ]
    );
    // The four figure-5.7 spheres are one coarse mesh.
    let fig: Vec<_> = scene.entities[1..5]
        .iter()
        .map(|e| e.geometry.clone())
        .collect();
    assert!(fig.windows(2).all(|w| w[0] == w[1]));
    if let LightKind::Spot(s) = scene.lights[2].light {
        assert!((s.angle - 22f32.to_radians()).abs() < 1e-6);
    } else {
        panic!("third light should be the spot");
    }

    let mut world = hecs::World::new();
    let (mut meshes, mut materials) = (Assets::new(), Assets::new());
    let spawned = scene.spawn(&mut world, &mut meshes, &mut materials);
    assert_eq!(spawned.entities.len(), 7);
    assert_eq!(
        meshes.len(),
        3,
        "plane, coarse sphere and icosphere are shared"
    );
    // The four named materials, and the Blinn-Phong sphere's: its named material with the
    // Blinn-Phong lobe (Blinn-Phong shading is Phong shading of such a material).
    assert_eq!(materials.len(), 5);
    let material_of = |e| {
        let h = *world
            .get::<&radiant_scene::Handle<radiant_scene::Material>>(e)
            .unwrap();
        *materials.get(h).unwrap()
    };
    let (phong, blinn) = (
        material_of(spawned.entities[3]),
        material_of(spawned.entities[4]),
    );
    assert_eq!(blinn, phong.with_lobe(radiant_scene::Lobe::BlinnPhong));
    assert_eq!(
        *world.get::<&Shading>(spawned.entities[4]).unwrap(),
        Shading::Phong
    );
    propagate_transforms(&mut world);
    let g = world.get::<&GlobalTransform>(spawned.entities[1]).unwrap();
    assert_eq!(g.translation(), glam::Vec3::new(-3.3, 0.8, 0.8));
    let lights = collect_lights(&world);
    assert_eq!(lights.lights.len(), 3);
    assert!(lights.ambient.max_element() > 0.0);
}

#[test]
fn typo_in_a_field_names_line_column_and_suggests() {
    let e = invalid("[materials.red]\nkd = 0.5\nshinines = 10\n");
    assert_eq!(
        e,
        "bad.toml:3:1: `materials.red.shinines`: unknown field `shinines`, expected one of `ka`, \
         `kd`, `ks`, `shininess`, `emission`, `kr`, `kt`, `ior`, `normalization`, `lobe`, \
         `brdf`, `base_color`, `metallic`, `roughness` (did you mean `shininess`?)"
    );
}

#[test]
fn wrong_type() {
    let e = invalid("[materials.red]\nkd = \"red\"\n");
    assert_eq!(
        e,
        "bad.toml:2:6: `materials.red.kd`: invalid type: string \"red\", expected a number or an \
         array of three numbers"
    );
}

#[test]
fn missing_material_suggests_the_nearest() {
    let e = invalid(
        "[materials.red]\nkd = 1\n\n[[entities]]\nmesh = { shape = \"cube\" }\nmaterial = \"rde\"\n",
    );
    assert_eq!(
        e,
        "bad.toml:6:12: `entities[0].material`: no material is named `rde` (did you mean `red`?)"
    );
}

#[test]
fn nan_is_rejected() {
    let e = invalid("[[lights]]\ntype = \"point\"\nposition = [0, 1, 0]\nintensity = nan\n");
    assert_eq!(
        e,
        "bad.toml:4:13: `lights[0].intensity`: must be finite, got [NaN, NaN, NaN]"
    );
}

#[test]
fn negative_cone_angle() {
    let e = invalid(
        "[[lights]]\ntype = \"spot\"\nposition = [0, 2, 0]\ndirection = [0, -1, 0]\n\
         intensity = 5\nangle = -10\n",
    );
    assert_eq!(
        e,
        "bad.toml:6:9: `lights[0].angle`: must be between 0 and 180, got -10"
    );
}

#[test]
fn bad_toml_syntax() {
    let err = Scene::parse("[camera\nposition = [0, 0, 1]\n", "bad.toml").unwrap_err();
    assert!(matches!(err, SceneError::Syntax(_)), "{err:?}");
    let d = err.diagnostic().unwrap();
    assert_eq!((d.line, d.column), (Some(1), Some(8)), "{err}");
    assert!(err.to_string().starts_with("bad.toml:1:8: "), "{err}");
}

#[test]
fn unknown_light_type_and_shading_suggest() {
    let e = invalid("[[lights]]\ntype = \"spto\"\n");
    assert_eq!(
        e,
        "bad.toml:2:8: `lights[0].type`: unknown variant `spto`, expected one of `point`, `spot`, \
         `directional`, `ambient` (did you mean `spot`?)"
    );
    let e = invalid("[[entities]]\nmesh = { shape = \"cube\" }\nshading = \"phongg\"\n");
    assert_eq!(
        e,
        "bad.toml:3:11: `entities[0].shading`: unknown variant `phongg`, expected one of `unlit`, \
         `flat`, `gouraud`, `phong`, `blinn-phong`, `ray-traced` (did you mean `phong`?)"
    );
}

#[test]
fn field_that_does_not_apply_to_the_type() {
    let e = invalid("[[lights]]\ntype = \"point\"\nintensity = 1\nangle = 30\n");
    assert_eq!(
        e,
        "bad.toml:4:1: `lights[0].angle`: `angle` does not apply to a point light"
    );
    let e = invalid("[[entities]]\nmesh = { shape = \"cube\", radius = 2 }\n");
    assert_eq!(
        e,
        "bad.toml:2:26: `entities[0].mesh.radius`: `radius` does not apply to a cube"
    );
}

#[test]
fn missing_required_field() {
    let e = invalid("[[lights]]\ntype = \"directional\"\ntheta = 10\n");
    assert_eq!(
        e,
        "bad.toml:1:1: `lights[0]`: a directional light needs `irradiance`"
    );
    let e = invalid("[[entities]]\nname = \"x\"\n");
    assert_eq!(
        e,
        "bad.toml:1:1: `entities[0]`: an entity needs a `mesh` (a procedural shape) or a `model` (a glTF file)"
    );
}

#[test]
fn parents_must_exist_and_not_loop() {
    let e = invalid("[[entities]]\nname = \"a\"\nmesh = { shape = \"cube\" }\nparent = \"b\"\n");
    assert_eq!(
        e,
        "bad.toml:4:10: `entities[0].parent`: no entity is named `b`"
    );
    let e = invalid(
        "[[entities]]\nname = \"a\"\nmesh = { shape = \"cube\" }\nparent = \"b\"\n\n\
         [[entities]]\nname = \"b\"\nmesh = { shape = \"cube\" }\nparent = \"a\"\n",
    );
    assert_eq!(
        e,
        "bad.toml:4:10: `entities[0].parent`: the parents form a cycle"
    );
}

#[test]
fn model_references() {
    let scene = Scene::parse(
        "[materials.gold]\nkd = [0.8, 0.6, 0.2]\n\n[[entities]]\nname = \"duck\"\nmodel = \"models/duck.glb\"\nmaterial = \"gold\"\ntranslation = [1, 0, 0]\n",
        "m.toml",
    )
    .unwrap();
    assert_eq!(scene.model_paths(), ["models/duck.glb"]);
    let mut world = hecs::World::new();
    let (mut meshes, mut materials) = (Assets::new(), Assets::new());
    let spawned = scene.spawn(&mut world, &mut meshes, &mut materials);
    let src = world
        .get::<&radiant_scene::ModelSource>(spawned.entities[0])
        .unwrap();
    assert_eq!(src.path, "models/duck.glb");
    assert_eq!(src.material, Some(spawned.materials["gold"]));
    assert_eq!(src.shading, None);
    let e = invalid("[[entities]]\nmesh = { shape = \"cube\" }\nmodel = \"x.glb\"\n");
    assert_eq!(
        e,
        "bad.toml:3:1: `entities[0].model`: `model` does not apply to an entity that already has a `mesh`"
    );
}

#[test]
fn unreadable_file_names_the_path() {
    let err = Scene::load("/definitely/not/here.toml").unwrap_err();
    let s = err.to_string();
    assert!(
        s.starts_with("/definitely/not/here.toml: cannot read the scene file: "),
        "{s}"
    );
}

#[test]
fn gltf_brdf_materials() {
    let scene = Scene::parse(
        "[materials.gold]\nbrdf = \"gltf\"\nbase_color = [1.0, 0.766, 0.336]\nmetallic = 1\nroughness = 0.3\n\n\
         [materials.chalk]\nbrdf = \"gltf\"\n\n\
         [[entities]]\nmesh = { shape = \"cube\" }\nmaterial = \"gold\"\n",
        "m.toml",
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let mut world = hecs::World::new();
    let (mut meshes, mut materials) = (Assets::new(), Assets::new());
    let spawned = scene.spawn(&mut world, &mut meshes, &mut materials);
    let gold = materials.get(spawned.materials["gold"]).unwrap();
    let p = gold.metallic_roughness_params().expect("a glTF BRDF");
    assert_eq!((p.metallic, p.roughness), (1.0, 0.3));
    assert_eq!(gold.kd, glam::Vec3::new(1.0, 0.766, 0.336));
    // glTF's defaults: white, metallic 1, roughness 1.
    let chalk = materials.get(spawned.materials["chalk"]).unwrap();
    let p = chalk.metallic_roughness_params().unwrap();
    assert_eq!(
        (p.metallic, p.roughness, chalk.kd),
        (1.0, 1.0, glam::Vec3::ONE)
    );

    let e = invalid("[materials.m]\nbrdf = \"gltf\"\nks = 0.5\n");
    assert_eq!(
        e,
        "bad.toml:3:1: `materials.m.ks`: `ks` does not apply to a `brdf = \"gltf\"` material (it has `base_color`, `metallic` and `roughness`)"
    );
    let e = invalid("[materials.m]\nmetallic = 1\n");
    assert_eq!(
        e,
        "bad.toml:2:1: `materials.m.metallic`: `metallic` does not apply to an empirical material (write `brdf = \"gltf\"` for the glTF BRDF)"
    );
    let e = invalid("[materials.m]\nbrdf = \"gltf\"\nroughness = 1.5\n");
    assert_eq!(
        e,
        "bad.toml:3:13: `materials.m.roughness`: must be between 0 and 1, got 1.5"
    );
    let e = invalid("[materials.m]\nbrdf = \"ggx\"\n");
    assert!(
        e.starts_with("bad.toml:2:8: `materials.m.brdf`: unknown variant `ggx`, expected `empirical` or `gltf`"),
        "{e}"
    );
}

/// `shadows = false` on a light and `cast_shadows` / `receive_shadows = false` on an entity
/// become the opt-out markers; the defaults add none; a typo is an error naming the field.
#[test]
fn shadow_opt_outs_become_markers() {
    use radiant_scene::{NoShadows, NotShadowCaster, NotShadowReceiver};
    let text = r#"
[[lights]]
type = "point"
position = [0, 3, 0]
intensity = 10
shadows = false

[[lights]]
type = "directional"
theta = 30
phi = 0
irradiance = 1

[[entities]]
name = "ghost"
mesh = { shape = "cube", size = 1 }
cast_shadows = false

[[entities]]
name = "sticker"
mesh = { shape = "cube", size = 1 }
receive_shadows = false

[[entities]]
name = "plain"
mesh = { shape = "cube", size = 1 }
"#;
    let scene = Scene::parse(text, "shadows.toml").unwrap_or_else(|e| panic!("{e}"));
    let mut world = hecs::World::new();
    let (mut meshes, mut materials) = (Assets::new(), Assets::new());
    let spawned = scene.spawn(&mut world, &mut meshes, &mut materials);
    let has = |e: hecs::Entity| {
        (
            world.get::<&NotShadowCaster>(e).is_ok(),
            world.get::<&NotShadowReceiver>(e).is_ok(),
        )
    };
    assert_eq!(has(spawned.entities[0]), (true, false));
    assert_eq!(has(spawned.entities[1]), (false, true));
    assert_eq!(has(spawned.entities[2]), (false, false));
    let dark: Vec<bool> = spawned
        .lights
        .iter()
        .map(|&l| world.get::<&NoShadows>(l).is_ok())
        .collect();
    assert_eq!(dark, [true, false]);
    let lights = collect_lights(&world);
    assert_eq!(lights.shadows, [false, true]);
    let e = invalid(&text.replace("cast_shadows", "cast_shadow"));
    assert!(e.contains("cast_shadow"), "{e}");
}

const HAIR: &str = include_str!("../../../assets/scenes/hair.toml");

#[test]
fn hair_grows_once_per_shape_and_fur_and_follows_the_file() {
    use radiant_scene::{Hair, SceneMapping};
    let scene = Scene::parse(HAIR, "hair.toml").unwrap_or_else(|e| panic!("{e}"));
    let fur = scene.entities[1].hair.expect("the furry ball has hair");
    assert_eq!(fur.fur.density, 12000.0);
    assert_eq!(fur.fur.segments, 6);
    assert!((fur.fibre.scale_tilt - 2f32.to_radians()).abs() < 1e-6);
    let mut world = hecs::World::new();
    let (mut meshes, mut materials, mut strands) = (Assets::new(), Assets::new(), Assets::new());
    let mut mapping = SceneMapping::default();
    mapping.apply(&scene, &mut world, &mut meshes, &mut materials, None);
    assert_eq!(mapping.apply_hair(&scene, &mut world, &mut strands), 1);
    let ball = mapping.spawned().entities[1];
    let h = *world.get::<&Hair>(ball).unwrap();
    let grown = strands.get(h.strands).unwrap();
    assert!(grown.strand_count() > 15_000, "{}", grown.strand_count());
    // Applied again: nothing grows.
    mapping.apply(&scene, &mut world, &mut meshes, &mut materials, None);
    assert_eq!(mapping.apply_hair(&scene, &mut world, &mut strands), 0);
    assert_eq!(world.get::<&Hair>(ball).unwrap().strands, h.strands);
    // A thinner coat grows again and the old strands leave the store; no hair, no component.
    let thinner = HAIR.replace("density = 12000", "density = 3000");
    let scene2 = Scene::parse(&thinner, "hair.toml").unwrap();
    mapping.apply(&scene2, &mut world, &mut meshes, &mut materials, None);
    assert_eq!(mapping.apply_hair(&scene2, &mut world, &mut strands), 1);
    assert_eq!(strands.len(), 1);
    assert!(!strands.contains(h.strands));
    let bald = HAIR.replace("hair = {", "# hair = {");
    let scene3 = Scene::parse(&bald, "hair.toml").unwrap();
    mapping.apply(&scene3, &mut world, &mut meshes, &mut materials, None);
    mapping.apply_hair(&scene3, &mut world, &mut strands);
    assert!(world.get::<&Hair>(ball).is_err());
    assert_eq!(strands.len(), 0);
}

#[test]
fn bad_hair_is_named_with_its_field() {
    let base = "[[entities]]\nmesh = { shape = \"icosphere\" }\n";
    let e = invalid(&format!("{base}hair = {{ densty = 10 }}\n"));
    assert!(
        e.contains("entities[0].hair.densty") && e.contains("did you mean `density`?"),
        "{e}"
    );
    let e = invalid(&format!("{base}hair = {{ roughness = 2 }}\n"));
    assert!(
        e.contains("hair.roughness") && e.contains("between 0.01 and 1"),
        "{e}"
    );
    let e = invalid(&format!("{base}hair = {{ density = 1e12 }}\n"));
    assert!(e.contains("hair.density") && e.contains("at most"), "{e}");
    let e = invalid("[[entities]]\nmodel = \"duck.glb\"\nhair = {}\n");
    assert!(e.contains("`hair` does not apply"), "{e}");
}
