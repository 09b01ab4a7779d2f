//! `radiant bench raster --window`: the frame time of a game-style loop in a real window. N
//! rotating spheres and one ray-traced mirror, at the window's size, each frame timed from
//! present to present (update, render, trace, composite, tone-map and present), with where its
//! time went: the raster CPU work (gather, sync, encode), the GPU passes and the tracer.

use std::sync::Arc;
use std::time::{Duration, Instant};

use radiant::glam::{Quat, Vec3};
use radiant::{FrameSettings, Material, Mesh, Renderer, Shading, Transform, propagate_transforms};
use radiant_window::winit;
use radiant_window::{PresentMode, WindowOptions, WindowTarget};
use winit::application::ApplicationHandler;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::window::{Window, WindowId};

use crate::median;
use crate::raster::{Options, grid_world};

/// One configuration's medians.
struct Row {
    model: &'static str,
    entities: usize,
    frame: Duration,
    cpu: Duration,
    gpu: Duration,
    tracer: Duration,
    traced: u64,
    kept: u64,
}

struct Bench<'a> {
    opts: &'a Options,
    result: Option<Result<Vec<Row>, String>>,
}

impl ApplicationHandler for Bench<'_> {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.result.is_none() {
            self.result = Some(run_in(event_loop, self.opts));
        }
        event_loop.exit();
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _: WindowId, event: WindowEvent) {
        if let WindowEvent::CloseRequested = event {
            event_loop.exit();
        }
    }
}

/// Opens the window and times every configuration in it.
fn run_in(event_loop: &ActiveEventLoop, opts: &Options) -> Result<Vec<Row>, String> {
    let window = event_loop
        .create_window(
            Window::default_attributes()
                .with_title("radiant bench raster --window")
                .with_inner_size(winit::dpi::PhysicalSize::new(opts.width, opts.height)),
        )
        .map_err(|e| format!("cannot open a window: {e}"))?;
    let options = WindowOptions {
        // Frames are shown as soon as they are done: the loop runs at the frame's cost.
        present: PresentMode::NoVsync,
        ..WindowOptions::default()
    };
    let mut window = WindowTarget::new(Arc::new(window), &options).map_err(|e| e.to_string())?;
    let size = window.window().inner_size();
    window
        .resize(size.width, size.height)
        .map_err(|e| e.to_string())?;
    let (w, h) = window.size();
    println!("adapter: {}", window.context().adapter);
    println!(
        "window {w}×{h}, {} timed frames per configuration after 3 warm-up frames; medians\n",
        opts.frames
    );
    let mut rows = Vec::new();
    for &model in &opts.models {
        for &n in &opts.counts {
            let (mut world, mut store, camera) = grid_world(n, model, true);
            // One ray-traced mirror in front of the grid, seeing it rotate.
            let ball = store.meshes.insert(Mesh::icosphere(0.6, 3));
            let mirror = store.materials.insert(Material::mirror(Vec3::splat(0.9)));
            world.spawn((
                Transform::from_translation(Vec3::new(0.0, 0.0, 1.5)),
                ball,
                mirror,
                Shading::RayTraced,
            ));
            let spinning: Vec<_> = world
                .query::<(radiant::hecs::Entity, &Shading)>()
                .iter()
                .filter(|(_, s)| **s != Shading::RayTraced)
                .map(|(e, _)| e)
                .collect();
            let mut renderer = Renderer::new(window.context().clone());
            renderer.prepare_pipelines(false);
            let settings = FrameSettings::default();
            let (mut frame, mut cpu, mut gpu, mut tracer) = (vec![], vec![], vec![], vec![]);
            let (mut traced, mut kept) = (0, 0);
            let start = Instant::now();
            for i in 0..opts.frames + 3 {
                let t = start.elapsed().as_secs_f32();
                let spin = Quat::from_rotation_y(t) * Quat::from_rotation_x(0.5 * t);
                for &e in &spinning {
                    if let Ok(mut tr) = world.get::<&mut Transform>(e) {
                        tr.rotation = spin;
                    }
                }
                propagate_transforms(&mut world);
                let t0 = Instant::now();
                let report = window
                    .draw(
                        &mut renderer,
                        &world,
                        &store,
                        camera,
                        &settings,
                        Default::default(),
                    )
                    .map_err(|e| e.to_string())?;
                let elapsed = t0.elapsed();
                let Some(report) = report else { continue };
                if i < 3 {
                    continue;
                }
                // From present to present once the loop runs; the first timed frame by itself.
                frame.push(window.clock().last().unwrap_or(elapsed));
                if let Some(s) = &report.raster {
                    cpu.push(s.frame_time);
                    gpu.push(s.pass_times.as_ref().map_or(Duration::ZERO, |p| p.total));
                }
                if let Some(tr) = &report.trace {
                    tracer.push(tr.time + tr.build.build_time);
                    traced += tr.traced_pixels;
                    kept += tr.kept_pixels;
                }
            }
            let n_frames = frame.len().max(1) as u64;
            let med = |v: Vec<Duration>| {
                if v.is_empty() {
                    Duration::ZERO
                } else {
                    median(v)
                }
            };
            let row = Row {
                model: model.name(),
                entities: n,
                frame: med(frame),
                cpu: med(cpu),
                gpu: med(gpu),
                tracer: med(tracer),
                traced: traced / n_frames,
                kept: kept / n_frames,
            };
            eprintln!(
                "{:<12} {:>6} {:>9.2} ms a frame",
                row.model,
                n,
                row.frame.as_secs_f64() * 1e3
            );
            rows.push(row);
        }
    }
    Ok(rows)
}

/// Runs the windowed rows and prints their table. Needs a display (`xvfb-run -s "-screen 0
/// 1920x1080x24"` on a machine without one).
pub fn run(opts: &Options) -> Result<(), String> {
    let event_loop = EventLoop::new()
        .map_err(|e| format!("no display to open a window on ({e}); try xvfb-run"))?;
    let mut bench = Bench { opts, result: None };
    event_loop.run_app(&mut bench).map_err(|e| e.to_string())?;
    let rows = bench
        .result
        .unwrap_or_else(|| Err("the window never opened".into()))?;
    println!(
        "| model | rotating entities | frame, present to present (ms) | raster CPU: gather, sync, encode (ms) | GPU passes (ms) | tracer + BVH (ms) | pixels traced / kept |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|");
    let ms = |d: Duration| d.as_secs_f64() * 1e3;
    for r in &rows {
        println!(
            "| {} | {} | {:.2} | {:.2} | {:.2} | {:.2} | {} / {} |",
            r.model,
            r.entities,
            ms(r.frame),
            ms(r.cpu),
            ms(r.gpu),
            ms(r.tracer),
            r.traced,
            r.kept
        );
    }
    Ok(())
}
