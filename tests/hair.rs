//! The hair scene (`assets/scenes/hair.toml`): the raster pass's Kajiya-Kay ribbons against
//! Whitted's round strands (`--backend cpu`), the same model on both sides.
//!
//! Metric (the issue's): the relative difference of the image means, under 3 %, and the
//! share of pixels whose error is within 10 % of the image's peak, at least 99 %. And, more
//! telling, the difference of the means over the fur alone (the pixels whose centre sees
//! hair), under 3 % too. Both images are rendered at four times the size and box-filtered
//! down, the GPU with 4× MSAA as well: a strand is thinner than a pixel, so what is compared
//! is coverage and self-shadowing as much as shading. On failure both images and the
//! difference are written under the test's temporary folder.
//!
//! Measured (llvmpipe, GL): image means 0.08 % apart; over the fur 2.2 %, the raster fur the
//! brighter (its shadow maps see less of the fibres' shadows on each other than shadow rays
//! do: without shadows the fur's means are 0.2 % apart). At twice the size instead of four
//! times the fur's gap is 5.8 %: part of it is sampling, which shrinks with resolution.

use std::path::Path;

use radiant::output::downsample;
use radiant::{Backend, FrameSettings, LoadOptions, Renderer, load_world};

/// The compared image's size.
const SIZE: (u32, u32) = (160, 120);
/// Samples per pixel side, box-filtered.
const SUPERSAMPLE: u32 = 4;

#[test]
fn the_raster_hair_pass_matches_whitted_on_the_hair_scene() {
    let name = "the_raster_hair_pass_matches_whitted_on_the_hair_scene";
    let Some(gpu) = radiant::crates::raster::testing::renderer_or_skip(name) else {
        return;
    };
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenes/hair.toml");
    let options = LoadOptions {
        aspect: SIZE.0 as f32 / SIZE.1 as f32,
        ..LoadOptions::default()
    };
    let loaded = load_world(Some(&scene), &options).unwrap_or_else(|e| panic!("{e}"));
    let render = |renderer: &mut Renderer, backend: Backend| {
        let settings = FrameSettings {
            backend,
            msaa: true,
            ..FrameSettings::default()
        };
        let (image, report) = renderer
            .render_image(
                &loaded.world,
                &loaded.server.store,
                loaded.camera,
                (SIZE.0 * SUPERSAMPLE, SIZE.1 * SUPERSAMPLE),
                &settings,
                |_, _| {},
            )
            .unwrap_or_else(|e| panic!("{e}"));
        (downsample(&image, SUPERSAMPLE), report)
    };
    let mut on_gpu = Renderer::new(gpu.context().clone());
    let (raster, report) = render(&mut on_gpu, Backend::Gpu);
    let stats = report.raster.expect("raster stats");
    assert!(stats.hair.strands > 10_000, "{:?}", stats.hair);
    assert!(stats.msaa, "the comparison assumes 4x MSAA");
    let (whitted, _) = render(&mut Renderer::cpu_only(), Backend::Cpu);

    let mean = |img: &radiant::image::Rgba32FImage| {
        img.pixels()
            .flat_map(|p| &p.0[..3])
            .map(|&v| f64::from(v))
            .sum::<f64>()
            / f64::from(img.width() * img.height() * 3)
    };
    let (m_gpu, m_cpu) = (mean(&raster), mean(&whitted));
    let mean_error = (m_gpu - m_cpu).abs() / m_cpu;
    let peak = whitted
        .pixels()
        .flat_map(|p| &p.0[..3])
        .fold(0.0f32, |a, &b| a.max(b));
    let mut diff = radiant::image::RgbaImage::new(SIZE.0, SIZE.1);
    let mut within = 0usize;
    for ((a, b), d) in raster.pixels().zip(whitted.pixels()).zip(diff.pixels_mut()) {
        let e = (0..3)
            .map(|c| (a.0[c] - b.0[c]).abs())
            .fold(0.0f32, f32::max)
            / peak;
        within += usize::from(e <= 0.1);
        let v = (e * 10.0 * 255.0).clamp(0.0, 255.0) as u8;
        d.0 = [v, v, v, 255];
    }
    let share = within as f64 / f64::from(SIZE.0 * SIZE.1);
    println!(
        "{name}: means {m_gpu:.5} (raster) and {m_cpu:.5} (Whitted), {:.2} % apart; {:.2} % of pixels within 10 % of the peak ({peak:.3})",
        mean_error * 100.0,
        share * 100.0
    );
    // The fur alone: the mean over the pixels whose centre sees hair (found by the tracer),
    // where the two passes differ most, also within 3 %.
    let fur = fur_pixels(&loaded);
    let fur_mean = |img: &radiant::image::Rgba32FImage| {
        fur.iter()
            .map(|&(x, y)| {
                img.get_pixel(x, y).0[..3]
                    .iter()
                    .map(|&v| f64::from(v))
                    .sum::<f64>()
            })
            .sum::<f64>()
            / (3 * fur.len()) as f64
    };
    let (f_gpu, f_cpu) = (fur_mean(&raster), fur_mean(&whitted));
    let fur_error = (f_gpu - f_cpu).abs() / f_cpu;
    println!(
        "{name}: over the {} pixels of fur: means {f_gpu:.5} and {f_cpu:.5}, {:.2} % apart",
        fur.len(),
        fur_error * 100.0
    );
    // For the record, the per-pixel error relative to each pixel (with a floor of a tenth of
    // the image mean), as the other image tests measure it: large at the fur's edge, where a
    // strand thinner than a pixel covers a different share of 16 MSAA samples than of 4 rays.
    let (relative, _) = radiant::crates::raster::testing::hdr_stats(&raster, &whitted);
    println!("{name}: per-pixel {relative}");
    assert!(fur.len() > 1000, "{} pixels of fur", fur.len());
    if mean_error >= 0.03
        || fur_error >= 0.03
        || share < 0.99
        || std::env::var_os("RADIANT_HAIR_IMAGES").is_some()
    {
        let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("image-tests");
        std::fs::create_dir_all(&out).unwrap();
        let save = |img: &radiant::image::Rgba32FImage, file: &str| {
            radiant::output::save(img, &out.join(file), Default::default()).unwrap();
        };
        save(&raster, "hair-raster.png");
        save(&whitted, "hair-whitted.png");
        diff.save(out.join("hair-difference.png")).unwrap();
        assert!(
            mean_error < 0.03 && fur_error < 0.03 && share >= 0.99,
            "raster against Whitted: means {:.2} % apart ({:.2} % over the fur), {:.2} % of pixels within 10 % of the peak; images in {}",
            mean_error * 100.0,
            fur_error * 100.0,
            share * 100.0,
            out.display()
        );
    }
}

/// The pixels of the compared image whose centre's primary ray hits hair.
fn fur_pixels(loaded: &radiant::LoadedWorld) -> Vec<(u32, u32)> {
    use radiant::crates::trace::{Geometry, SceneCache, View};
    let (scene, _) = SceneCache::new().build(&loaded.world, &loaded.server.store, |_| true);
    let camera = *loaded
        .world
        .get::<&radiant::Camera>(loaded.camera)
        .expect("a camera");
    let transform = *loaded
        .world
        .get::<&radiant::GlobalTransform>(loaded.camera)
        .expect("a placed camera");
    let view = View {
        camera,
        transform,
        width: SIZE.0,
        height: SIZE.1,
    };
    let mut out = Vec::new();
    for y in 0..SIZE.1 {
        for x in 0..SIZE.0 {
            let ray = view.ray(x as f32 + 0.5, y as f32 + 0.5);
            if let Some(hit) = scene.intersect(&ray)
                && matches!(scene.instance(hit.instance).geometry, Geometry::Hair { .. })
            {
                out.push((x, y));
            }
        }
    }
    out
}
