//! `radiant bench accuracy`: every pass swept over its knobs, timed, and measured against a
//! reference, as a CSV file, a Markdown table and log-log plots of error against time.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use crate::median;
use radiant::crates::trace::{AnalyticSphere, intersect_sphere};
use radiant::glam::{Quat, Vec2, Vec3};
use radiant::image::Rgba32FImage;
use radiant::output::downsample;
use radiant::{
    AmbientLight, AssetStore, Backend, Camera, DirectionalLight, FrameSettings, GlobalTransform,
    Integrator, Lobe, Material, MeasuredBrdf, Mesh, PointLight, RadiositySettings, Renderer,
    Sampling, Scene, Shading, ShadingModel, SpotLight, Surface, TraceSettings, Transform,
    collect_lights, propagate_transforms, shade,
};

mod csv;
mod plot;
mod radiosity;
mod reference;
mod scenes;
mod sweep;

use csv::*;
pub use plot::replot;
use plot::*;
use radiosity::*;
use reference::*;
use scenes::*;
use sweep::*;

/// Options of `bench accuracy`.
pub struct Options {
    /// Fewer knobs and smaller images (about a minute; what CI runs).
    pub quick: bool,
    /// Where to write the results and cache the references.
    pub out: PathBuf,
}

/// Sweeps every pass over its knob, writes `accuracy.csv`, `accuracy.md` and the plots, and
/// fails if the error orderings or the path tracer's convergence rate do not hold.
/// Runs every sweep, writes the CSV, the tables and the plots under `opts.out`, and fails if
/// the orderings the engine promises do not hold.
pub fn run(opts: &Options) -> Result<(), String> {
    let start = Instant::now();
    std::fs::create_dir_all(&opts.out).map_err(|e| format!("{}: {e}", opts.out.display()))?;
    let gpu =
        Renderer::headless().map_err(|e| format!("{e}: the raster sweeps need a GPU adapter"))?;
    let adapter = gpu
        .context()
        .map(|c| c.adapter.to_string())
        .unwrap_or_default();
    println!(
        "adapter: {adapter}; CPU: {} threads",
        radiant::crates::trace::rayon_threads()
    );
    let mut sweep = Sweep {
        gpu,
        cpu: Renderer::cpu_only(),
        frames: 5,
        rows: Vec::new(),
    };
    local_shading(&mut sweep, opts)?;
    let coarse = coarse_sphere(&mut sweep)?;
    let slopes = global_illumination(&mut sweep, opts)?;
    texture_mapping(&mut sweep, opts)?;
    write_outputs(&sweep.rows, &opts.out)?;
    let checked = check_promises(&coarse, &slopes);
    println!("total time {:.1} s", start.elapsed().as_secs_f64());
    checked
}

/// The raster models the sweeps force: each its frequency, and Blinn-Phong its lobe too.
const RASTER_MODELS: [ShadingModel; 4] = [
    ShadingModel::of(Shading::Flat),
    ShadingModel::of(Shading::Gouraud),
    ShadingModel::of(Shading::Phong),
    ShadingModel::BLINN_PHONG,
];

/// The settings forcing raster `model`, with(out) MSAA, over `background`.
fn raster(model: ShadingModel, msaa: bool, background: Option<Vec3>) -> FrameSettings {
    FrameSettings {
        force: Some(model.shading),
        force_lobe: model.lobe,
        msaa,
        background,
        ..FrameSettings::default()
    }
}

/// The settings of the path tracer (on the CPU) at `spp`, up to `max_depth`, with `sampler`.
fn path(spp: u32, max_depth: u32, sampler: Sampling, background: Option<Vec3>) -> FrameSettings {
    FrameSettings {
        integrator: Integrator::Path,
        backend: Backend::Cpu,
        trace: TraceSettings {
            spp,
            max_depth,
            seed: 7,
            sampler,
            ..TraceSettings::default()
        },
        background,
        ..FrameSettings::default()
    }
}

/// The settings of the Whitted tracer for every entity (on the CPU), up to `max_depth`.
fn whitted(max_depth: u32, background: Option<Vec3>) -> FrameSettings {
    FrameSettings {
        force: Some(Shading::RayTraced),
        backend: Backend::Cpu,
        trace: TraceSettings {
            max_depth,
            ..TraceSettings::default()
        },
        background,
        ..FrameSettings::default()
    }
}

/// 1. Local shading: raster models against tessellation and MSAA, on a sphere under each
///    light type, against the analytic sphere.
fn local_shading(sweep: &mut Sweep, opts: &Options) -> Result<(), String> {
    let size = if opts.quick { (64, 64) } else { (160, 160) };
    let levels: &[u32] = if opts.quick {
        &[0, 1, 2, 4]
    } else {
        &[0, 1, 2, 3, 4, 5, 6]
    };
    let material = Material {
        ka: Vec3::new(0.6, 0.3, 0.2),
        ..Material::phong(Vec3::new(0.6, 0.3, 0.2), Vec3::splat(0.3), 40.0)
    };
    // The Phong-family sphere under each light type, and a gold sphere of the glTF BRDF
    // (metallic 1, roughness 0.3) under the point light, whose lobe no model can force.
    let gold = Material::metallic_roughness(Vec3::new(1.0, 0.766, 0.336), 1.0, 0.3);
    // And the shipped measured table, a tabulation of gold of roughness 0.5, against the
    // analytic BRDF it tabulates: its error is the table's interpolation.
    let table =
        MeasuredBrdf::from_merl(SHIPPED_TABLE).map_err(|e| format!("the shipped table: {e}"))?;
    let gold_05 = Material::metallic_roughness(Vec3::new(1.0, 0.71, 0.29), 1.0, 0.5);
    let cases = [
        (LightType::Point, material, None, "sphere, point light"),
        (LightType::Spot, material, None, "sphere, spot light"),
        (
            LightType::Directional,
            material,
            None,
            "sphere, directional light",
        ),
        (
            LightType::Point,
            gold,
            None,
            "gold sphere, gltf brdf, point light",
        ),
        (
            LightType::Point,
            gold_05,
            Some(&table),
            "measured gold sphere, point light",
        ),
    ];
    for (light, material, table, scene) in cases {
        let models: &[ShadingModel] = match (material.brdf, table) {
            (radiant::Brdf::Empirical(_), None) => &RASTER_MODELS,
            _ => &RASTER_MODELS[..3],
        };
        println!("{scene}");
        // Each model against the exact sphere under its own lobe: Blinn-Phong's highlight is a
        // different function, not an error of Phong's.
        let exact = sphere_scene(light, 0, Quat::IDENTITY, (material, table), true);
        let reference = |lobe| sphere_reference(&exact, &material, lobe, size);
        let references = [reference(Lobe::Phong), reference(Lobe::BlinnPhong)];
        for &level in levels {
            let w = sphere_scene(light, level, Quat::IDENTITY, (material, table), false);
            for &model in models {
                let reference = &references[(model.lobe == Some(Lobe::BlinnPhong)) as usize];
                let (pass, knob, value) = (model.name(), "icosphere level", level as f64);
                let case = Case {
                    scene,
                    pass,
                    knob,
                    value,
                };
                sweep.measure_raster(&w, size, model, None, reference, case)?;
            }
        }
        // The tracer's own evaluation (Whitted on the analytic sphere) as the exact end.
        let settings = FrameSettings {
            force: Some(Shading::Phong),
            backend: Backend::Cpu,
            ..FrameSettings::default()
        };
        let pass = "cpu phong (analytic sphere)";
        let case = Case {
            scene,
            pass,
            knob: "-",
            value: 0.0,
        };
        sweep.measure(&exact, size, &settings, &references[0], case)?;
    }
    Ok(())
}

/// Per model of the coarse sphere: RMSE, relMSE, maximum error and time, averaged over its
/// orientations.
type Coarse = BTreeMap<&'static str, (f64, f64, f64, Duration)>;

/// 2. The coarse sphere of the textbook's comparison: icosphere level 1, e = 100, errors
///    averaged over 8 orientations (where the highlight falls decides Gouraud's error).
fn coarse_sphere(sweep: &mut Sweep) -> Result<Coarse, String> {
    println!("coarse sphere (icosphere level 1, e = 100, 8 orientations)");
    let material = (
        Material::phong(Vec3::new(0.6, 0.3, 0.2), Vec3::splat(0.1), 100.0),
        None,
    );
    let size = (96, 96);
    let mut coarse = Coarse::new();
    for k in 0..8 {
        let k = k as f32;
        let rotation = Quat::from_euler(radiant::glam::EulerRot::XYZ, k * 0.7, k * 1.3, k * 0.4);
        let exact = sphere_scene(LightType::Directional, 0, rotation, material, true);
        let reference = sphere_reference(&exact, &material.0, Lobe::Phong, size);
        let w = sphere_scene(LightType::Directional, 1, rotation, material, false);
        for model in [Shading::Flat, Shading::Gouraud, Shading::Phong] {
            let settings = raster(ShadingModel::of(model), false, None);
            let (_, time, (rmse, relmse, max)) = sweep.render(&w, size, &settings, &reference)?;
            let e = coarse.entry(model.name()).or_default();
            e.0 += rmse / 8.0;
            e.1 += relmse / 8.0;
            e.2 += max / 8.0;
            e.3 += time / 8;
        }
    }
    for (pass, &(rmse, relmse, max, time)) in &coarse {
        let case = Case {
            scene: "coarse sphere",
            pass,
            knob: "icosphere level",
            value: 1.0,
        };
        sweep
            .rows
            .push(Row::of(case, false, time, (rmse, relmse, max)));
    }
    Ok(coarse)
}

/// Per scene: the path tracer's fit with Sobol points and with independent numbers.
type Slopes = Vec<(&'static str, PathFit, PathFit)>;

/// 3. Global illumination: the path tracer against spp, Whitted against depth, and the
///    raster models, against a converged path-traced reference; on the Cornell box,
///    radiosity against its element size too.
fn global_illumination(sweep: &mut Sweep, opts: &Options) -> Result<Slopes, String> {
    let size = if opts.quick { (40, 30) } else { (128, 96) };
    let depths: &[u32] = if opts.quick {
        &[1, 2, 4]
    } else {
        &[1, 2, 3, 4, 6, 8]
    };
    // The reference has 16 384 spp in both modes; --quick makes it cheap by its size.
    let reference_spp = 16384;
    let cache = opts.out.join("cache");
    let mut slopes = Vec::new();
    let mut radiosity_table = Vec::new();
    for (scene, mut w) in [
        ("cornell box", cornell_box()?),
        ("glass and mirror", glass_and_mirror()),
        ("showcase", showcase()?),
        ("environment", environment_lit()),
    ] {
        println!("{scene}");
        let file = scene.replace(' ', "-");
        let (reference, ref_err) =
            path_reference(&mut sweep.cpu, &w, &file, size, reference_spp, &cache)?;
        // The default sampler (Sobol) as "path", and independent numbers beside it.
        let [sobol, independent] = [Sampling::Sobol, Sampling::Independent].map(|sampler| {
            let pass = path_pass(sampler);
            let mut fit = Vec::new();
            for &spp in spps(opts) {
                let settings = path(spp, 32, sampler, w.background);
                let case = Case {
                    scene,
                    pass: &pass,
                    knob: "spp",
                    value: spp as f64,
                };
                let row = sweep.measure(&w, size, &settings, &reference, case)?;
                fit.push(((spp as f64).ln(), row.rmse));
            }
            Ok::<_, String>(PathFit {
                slope: log_log_slope(&fit),
                last_rmse: fit.last().map_or(f64::NAN, |p| p.1),
            })
        });
        let (sobol, independent) = (sobol?, independent?);
        println!(
            "  path tracer: log-log slope of RMSE against spp {:.3} with Sobol points, {:.3} with independent numbers (expected −0.5 to −1 and −0.5); RMSE at {} spp {:.5} and {:.5}; reference error {ref_err:.5}",
            sobol.slope,
            independent.slope,
            spps(opts).last().copied().unwrap_or(0),
            sobol.last_rmse,
            independent.last_rmse
        );
        slopes.push((scene, sobol, independent));
        for &depth in depths {
            let case = Case {
                scene,
                pass: "whitted",
                knob: "max depth",
                value: depth as f64,
            };
            sweep.measure(&w, size, &whitted(depth, w.background), &reference, case)?;
        }
        for model in RASTER_MODELS {
            let case = Case {
                scene,
                pass: model.name(),
                knob: "-",
                value: 0.0,
            };
            sweep.measure_raster(&w, size, model, w.background, &reference, case)?;
        }
        if scene == "cornell box" || scene == "environment" {
            radiosity_sweep(
                sweep,
                &mut w,
                (scene, size),
                &reference,
                opts,
                &mut radiosity_table,
            )?;
        }
    }
    write_radiosity_table(&radiosity_table, &opts.out)?;
    Ok(slopes)
}

/// The path tracer's sample counts.
fn spps(opts: &Options) -> &'static [u32] {
    if opts.quick {
        &[1, 4, 16, 64, 256]
    } else {
        &[1, 4, 16, 64, 256, 1024, 4096]
    }
}

/// Radiosity on `scene` against its element size, each solve beside the path tracer's error
/// at the same time; the finest solve's picture saved beside the reference.
fn radiosity_sweep(
    sweep: &mut Sweep,
    w: &mut World,
    (scene, size): (&str, (u32, u32)),
    reference: &[Vec3],
    opts: &Options,
    table: &mut Vec<String>,
) -> Result<(), String> {
    let sizes: &[f32] = if opts.quick {
        &[8.0, 16.0]
    } else {
        &[6.0, 8.0, 12.0, 16.0, 24.0, 32.0]
    };
    for &per_side in sizes {
        let (solved, kept, line, img) = radiosity_rows(
            &mut sweep.gpu,
            w,
            (scene, size, sweep.frames),
            per_side,
            reference,
        )?;
        let path_then = error_at_time(&sweep.rows, scene, "path", solved.time);
        println!(
            "  radiosity, elements of 1/{per_side} of the scene: RMSE {:.5} after {:.1} ms (solve and frame), {:.2} ms a frame after; the path tracer at that time: {}",
            solved.rmse,
            solved.time.as_secs_f64() * 1e3,
            kept.time.as_secs_f64() * 1e3,
            path_then.map_or("outside its measured range".into(), |e| format!(
                "RMSE {e:.5} ({})",
                if e > solved.rmse {
                    "radiosity is closer"
                } else {
                    "the path tracer is closer"
                }
            ))
        );
        table.push(line);
        sweep.rows.push(solved);
        sweep.rows.push(kept);
        if Some(&per_side) == sizes.last() {
            save_pair(&img, reference, size, &opts.out, &scene.replace(' ', "-"))?;
        }
    }
    Ok(())
}

/// 4. Texture mapping: a checker plane receding to the horizon, against the checker
///    box-filtered over each pixel, for every pass.
fn texture_mapping(sweep: &mut Sweep, opts: &Options) -> Result<(), String> {
    let size = if opts.quick { (80, 60) } else { (160, 120) };
    println!("receding checker");
    let w = receding_checker();
    let reference = checker_reference(&w, size, if opts.quick { 8 } else { 16 });
    let scene = "receding checker, textured";
    for model in [Shading::Flat, Shading::Gouraud, Shading::Phong] {
        let case = Case {
            scene,
            pass: model.name(),
            knob: "-",
            value: 0.0,
        };
        let model = ShadingModel::of(model);
        sweep.measure_raster(&w, size, model, w.background, &reference, case)?;
    }
    let case = Case {
        scene,
        pass: "whitted (ray cones)",
        knob: "max depth",
        value: 1.0,
    };
    sweep.measure(&w, size, &whitted(1, w.background), &reference, case)?;
    let spps = spps(opts);
    for &spp in &spps[..spps.len().min(5)] {
        let settings = path(spp, 2, Sampling::default(), w.background);
        let case = Case {
            scene,
            pass: "path",
            knob: "spp",
            value: spp as f64,
        };
        sweep.measure(&w, size, &settings, &reference, case)?;
    }
    Ok(())
}

/// The orderings the engine promises: the coarse sphere's errors fall from flat to Gouraud to
/// Phong, and the path tracer's error falls at the Monte Carlo rate (faster with Sobol points).
fn check_promises(coarse: &Coarse, slopes: &Slopes) -> Result<(), String> {
    let c = |m: &str| coarse[m];
    println!(
        "coarse sphere, e = 100: RMSE flat {:.5} > Gouraud {:.5} > Phong {:.5}; relMSE flat {:.5} > Gouraud {:.5} > Phong {:.5}",
        c("flat").0,
        c("gouraud").0,
        c("phong").0,
        c("flat").1,
        c("gouraud").1,
        c("phong").1
    );
    let mut failures = Vec::new();
    if !(c("flat").0 > c("gouraud").0 && c("gouraud").0 > c("phong").0) {
        failures
            .push("RMSE on the coarse sphere is not ordered flat > Gouraud > Phong".to_string());
    }
    if !(c("flat").1 > c("gouraud").1 && c("gouraud").1 > c("phong").1) {
        failures
            .push("relMSE on the coarse sphere is not ordered flat > Gouraud > Phong".to_string());
    }
    for (scene, sobol, independent) in slopes {
        // Independent samples: the Monte Carlo rate, N^-1/2.
        if !(-0.7..=-0.3).contains(&independent.slope) {
            failures.push(format!(
                "{scene}: the path tracer's RMSE with independent numbers falls with slope {:.3}, not about −0.5",
                independent.slope
            ));
        }
        // Scrambled nets: at least that rate, and at most N^-1 (smooth integrands; a
        // discontinuous one in two dimensions gets N^-3/4), and less error at the most samples.
        if !(-1.1..=-0.4).contains(&sobol.slope) || sobol.last_rmse >= independent.last_rmse {
            failures.push(format!(
                "{scene}: with Sobol points the path tracer's RMSE falls with slope {:.3} (expected −0.5 to −1) to {:.5} (independent numbers: {:.5})",
                sobol.slope, sobol.last_rmse, independent.last_rmse
            ));
        }
    }
    if failures.is_empty() {
        Ok(())
    } else {
        Err(failures.join("; "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_round_trip_keeps_commas_and_quotes() {
        let row = Row {
            scene: "sphere, point light".into(),
            pass: "say \"cheese\"".into(),
            knob: "spp".into(),
            value: 16.0,
            msaa: true,
            time: Duration::from_micros(1500),
            rmse: 0.25,
            relmse: 0.125,
            max: 2.0,
        };
        let dir = std::env::temp_dir().join(format!("radiant-csv-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        write_outputs(std::slice::from_ref(&row), &dir).unwrap();
        let back = read_csv(&dir.join("accuracy.csv")).unwrap();
        assert_eq!(back.len(), 1);
        let b = &back[0];
        assert_eq!(
            (b.scene.as_str(), b.pass.as_str()),
            ("sphere, point light", "say \"cheese\"")
        );
        assert_eq!(
            (b.value, b.msaa, b.rmse, b.relmse, b.max),
            (16.0, true, 0.25, 0.125, 2.0)
        );
        assert!((b.time.as_secs_f64() - 0.0015).abs() < 1e-9);
        assert!(dir.join("sphere-point-light.png").is_file());
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn a_damaged_csv_is_an_error_naming_the_line() {
        let dir = std::env::temp_dir().join(format!("radiant-csv-bad-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("accuracy.csv");
        std::fs::write(&file, "header\na,b,c,1,false,NaN,1,1,1\n").unwrap();
        let err = read_csv(&file).err().unwrap();
        assert!(
            err.contains("accuracy.csv:2: field 6 is not a number"),
            "{err}"
        );
        std::fs::write(&file, "header\na,b\n").unwrap();
        let err = read_csv(&file).err().unwrap();
        assert!(
            err.contains("accuracy.csv:2: expected 9 fields, found 2"),
            "{err}"
        );
        std::fs::remove_dir_all(&dir).ok();
    }
}
