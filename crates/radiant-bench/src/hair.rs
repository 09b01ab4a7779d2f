//! `radiant bench raster --hair`: the hair pass against strand count, shadows and MSAA.

use std::time::{Duration, Instant};

use crate::median;
use crate::raster::Options;
use radiant::glam::Vec3;
use radiant::{
    AmbientLight, AssetStore, Camera, DirectionalLight, Fibre, FurSettings, Hair, Material, Mesh,
    PointLight, RenderSettings, Shading, ShadowSettings, Transform, grow_fur, propagate_transforms,
};

/// The strand counts measured.
const COUNTS: [usize; 2] = [10_000, 100_000];

/// A ball of radius 0.6 with about `strands` strands of 4 segments grown on it (or none),
/// under a directional and a point light, filling most of the view.
fn hair_world(
    strands: usize,
    with_hair: bool,
) -> Result<
    (
        radiant::hecs::World,
        AssetStore,
        radiant::hecs::Entity,
        usize,
        usize,
    ),
    String,
> {
    let mut world = radiant::hecs::World::new();
    let mut store = AssetStore::new();
    let mesh = Mesh::icosphere(0.6, 3);
    let area = 4.0 * std::f32::consts::PI * 0.36;
    let fur = grow_fur(
        &mesh,
        &FurSettings {
            density: strands as f32 / area,
            length: 0.25,
            segments: 4,
            root_radius: 0.003,
            tip_radius: 0.001,
            ..FurSettings::default()
        },
    )
    .map_err(|e| e.to_string())?;
    let (count, segments) = (fur.strand_count(), fur.segment_count());
    let ball = store.meshes.insert(mesh);
    let skin = store
        .materials
        .insert(Material::diffuse(Vec3::new(0.3, 0.2, 0.1)));
    let e = world.spawn((Transform::IDENTITY, ball, skin, Shading::Phong));
    if with_hair {
        let h = store.strands.insert(fur);
        world
            .insert_one(
                e,
                Hair {
                    strands: h,
                    fibre: Fibre::default(),
                },
            )
            .map_err(|e| e.to_string())?;
    }
    world.spawn((DirectionalLight::new(
        Vec3::splat(2.0),
        Vec3::new(-0.3, -0.8, -0.5),
    ),));
    world.spawn((
        PointLight::new(10.0),
        Transform::from_translation(Vec3::new(1.5, 1.5, 2.5)),
    ));
    world.spawn((AmbientLight {
        radiance: Vec3::splat(0.05),
    },));
    let camera = world.spawn((
        Camera::perspective(40f32.to_radians(), 0.1, 100.0),
        Transform::looking_at(Vec3::new(0.0, 0.3, 3.0), Vec3::ZERO, Vec3::Y),
    ));
    propagate_transforms(&mut world);
    Ok((world, store, camera, count, segments))
}

/// The hair rows: for each strand count, the frame of a furry ball with its hair (MSAA, as
/// thin strands need it), with its hair and no MSAA, with its hair and no shadows, and
/// without its hair (the same ball), interleaved, on one renderer each, each frame timed from the render call to the
/// GPU's end. Also the strand bytes the first and the later frames uploaded.
pub fn run(opts: &Options) -> Result<(), String> {
    use radiant::crates::raster::Renderer;
    let first = Renderer::headless().map_err(|e| e.to_string())?;
    let ctx = first.context().clone();
    let adapter = first.context().adapter.to_string();
    println!("adapter: {adapter}");
    println!(
        "{}×{}, 4× MSAA unless said, {} timed frames per configuration after 2 warm-up frames; medians\n",
        opts.width, opts.height, opts.frames
    );
    let target = first
        .create_target(opts.width, opts.height)
        .map_err(|e| e.to_string())?;
    let mut renderers = [
        first,
        Renderer::new(ctx.clone()),
        Renderer::new(ctx.clone()),
        Renderer::new(ctx),
    ];
    let settings = |shadows: bool, msaa: bool| RenderSettings {
        msaa,
        shadows: ShadowSettings {
            enabled: shadows,
            ..ShadowSettings::default()
        },
        ..RenderSettings::default()
    };
    // (hair, shadows, MSAA): with its hair; without MSAA; without shadows; bald.
    let configs = [
        (true, true, true),
        (true, true, false),
        (true, false, true),
        (false, true, true),
    ];
    println!(
        "| strands | segments | hair (ms) | hair, no MSAA (ms) | hair, no shadows (ms) | no hair (ms) | strand bytes, first frame | strand bytes, later frames |"
    );
    println!("|---:|---:|---:|---:|---:|---:|---:|---:|");
    for &n in &COUNTS {
        let mut worlds = Vec::new();
        for &(with_hair, _, _) in &configs {
            worlds.push(hair_world(n, with_hair)?);
        }
        let mut times: [Vec<Duration>; 4] = Default::default();
        let (mut first_bytes, mut later_bytes) = (0, 0);
        for frame in 0..opts.frames + 2 {
            for (c, &(_, shadows, msaa)) in configs.iter().enumerate() {
                let (world, store, camera, _, _) = &worlds[c];
                let t0 = Instant::now();
                let stats = renderers[c]
                    .render(world, store, *camera, &target, &settings(shadows, msaa))
                    .map_err(|e| e.to_string())?;
                // The hair pass has no timestamps of its own: the frame is timed whole, to
                // the GPU's end.
                renderers[c].finish().map_err(|e| e.to_string())?;
                if frame >= 2 {
                    times[c].push(t0.elapsed());
                }
                if c == 0 {
                    if frame == 0 {
                        first_bytes = stats.uploads.strand_bytes;
                    } else {
                        later_bytes = later_bytes.max(stats.uploads.strand_bytes);
                    }
                }
            }
        }
        let [a, b, c, d] = times.map(|t| median(t).as_secs_f64() * 1e3);
        let (_, _, _, strands, segments) = &worlds[0];
        println!(
            "| {strands} | {segments} | {a:.2} | {b:.2} | {c:.2} | {d:.2} | {first_bytes} | {later_bytes} |"
        );
    }
    println!("\nadapter: {adapter}");
    Ok(())
}
