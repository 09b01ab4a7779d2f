//! A window with an orbit camera showing a scene file, hot-reloading it and its assets as they
//! are saved. The window set-up is radiant-window's; what is left is the viewer's own.
//!
//! Run with `cargo run --release --example viewer [-- scene.toml]` (default: the showcase).
//!
//! - Drag with the left mouse button to orbit, scroll to zoom.
//! - Keys 1–6 force unlit, flat, Gouraud, Phong, ray-traced or radiosity shading (radiosity
//!   on every diffuse entity: solved once, then reused while only the camera moves); 0 gives
//!   every entity its own model again. `p` switches to the path tracer, which accumulates
//!   while nothing moves, and back. `+`/`-` change the exposure, `v` turns vsync off and on.
//! - Saving the scene file (or a model or texture it uses) reloads it in place; a broken save
//!   shows its error in the title bar and keeps the last good version on screen.
//! - `--exit-after N` closes the window after N frames (for smoke tests under Xvfb).
//!
//! The frame statistics are printed to stdout once a second.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use radiant::glam::{Vec2, Vec3};
use radiant::{
    Exposure, FrameSettings, Integrator, LoadOptions, LoadedWorld, RadiosityOutcome, Renderer,
    SceneSummary, Shading, Transform, load_world, propagate_transforms,
};
use radiant_window::winit;
use radiant_window::{PresentMode, WindowOptions, WindowTarget};
use winit::application::ApplicationHandler;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{Key, NamedKey};
use winit::window::{Window, WindowId};

/// Where the camera orbits: a target, a distance, and two angles.
struct Orbit {
    target: Vec3,
    distance: f32,
    yaw: f32,
    pitch: f32,
}

impl Orbit {
    fn from_transform(t: &Transform, target: Vec3) -> Self {
        let offset = t.translation - target;
        let distance = offset.length().max(1e-3);
        Self {
            target,
            distance,
            yaw: offset.x.atan2(offset.z),
            pitch: (offset.y / distance).clamp(-1.0, 1.0).asin(),
        }
    }

    fn transform(&self) -> Transform {
        let dir = Vec3::new(
            self.pitch.cos() * self.yaw.sin(),
            self.pitch.sin(),
            self.pitch.cos() * self.yaw.cos(),
        );
        Transform::looking_at(self.target + dir * self.distance, self.target, Vec3::Y)
    }
}

struct View {
    window: WindowTarget,
    renderer: Renderer,
    orbit: Orbit,
    settings: FrameSettings,
    exposure: Exposure,
    dragging: Option<Vec2>,
    cursor: Vec2,
    last_report: Instant,
}

struct App {
    loaded: LoadedWorld,
    exit_after: Option<u64>,
    view: Option<View>,
    error: Option<String>,
}

impl App {
    fn start(&mut self, event_loop: &ActiveEventLoop) -> Result<View, String> {
        let window = Arc::new(
            event_loop
                .create_window(Window::default_attributes().with_title("radiant viewer"))
                .map_err(|e| format!("cannot open a window: {e}"))?,
        );
        let window =
            WindowTarget::new(window, &WindowOptions::default()).map_err(|e| e.to_string())?;
        println!("adapter: {}", window.context().adapter);
        let renderer = Renderer::new(window.context().clone());
        let loaded = &self.loaded;
        let bounds =
            SceneSummary::of(&loaded.world, &loaded.server.store, &loaded.material_names).bounds;
        let t = *loaded
            .world
            .get::<&Transform>(loaded.camera)
            .map_err(|e| e.to_string())?;
        // Orbit about the point on the camera's axis as far away as the scene's centre.
        let look =
            t.translation + t.rotation * Vec3::NEG_Z * (t.translation - bounds.center()).length();
        Ok(View {
            window,
            renderer,
            orbit: Orbit::from_transform(&t, look),
            settings: FrameSettings {
                background: loaded.background,
                ..FrameSettings::default()
            },
            exposure: Exposure::default(),
            dragging: None,
            cursor: Vec2::ZERO,
            last_report: Instant::now(),
        })
    }
}

impl View {
    fn redraw(&mut self, loaded: &mut LoadedWorld) -> Result<(), String> {
        if let Ok(mut t) = loaded.world.get::<&mut Transform>(loaded.camera) {
            *t = self.orbit.transform();
        }
        propagate_transforms(&mut loaded.world);
        // Radiosity entities: solved when the scene changed (a reload), reused when only the
        // camera moved. The first solve blocks this frame.
        let baked = self.renderer.bake(
            &mut loaded.world,
            &mut loaded.server.store,
            &self.settings,
            |_| {},
        );
        if matches!(
            baked.outcome,
            RadiosityOutcome::Solved | RadiosityOutcome::Reshot
        ) {
            println!(
                "radiosity {}: {} elements, {} shots in {:.2} s",
                baked.outcome.name(),
                baked.elements,
                baked.shots,
                baked.time.as_secs_f64()
            );
        }
        let Some(report) = self
            .window
            .draw(
                &mut self.renderer,
                &loaded.world,
                &loaded.server.store,
                loaded.camera,
                &self.settings,
                self.exposure,
            )
            .map_err(|e| e.to_string())?
        else {
            return Ok(());
        };
        let clock = self.window.clock();
        if self.last_report.elapsed().as_secs_f32() >= 1.0 || clock.frames() == 1 {
            println!("frame {} ({clock}):\n{report}", clock.frames());
            self.last_report = Instant::now();
        }
        // The path tracer draws again until it has all its samples.
        if report
            .trace
            .is_some_and(|t| t.traced_pixels > 0 && t.samples > 0)
        {
            self.window.window().request_redraw();
        }
        Ok(())
    }

    fn key(&mut self, key: Key<&str>, event_loop: &ActiveEventLoop) {
        match key {
            Key::Character(c) => match c {
                "0" => self.settings.force = None,
                "1" | "2" | "3" | "4" | "5" | "6" => {
                    let i = c.parse::<usize>().unwrap_or(1) - 1;
                    self.settings.force = Shading::ALL.get(i).copied();
                }
                "p" => {
                    self.settings.integrator = match self.settings.integrator {
                        Integrator::Path => Integrator::PerEntity,
                        Integrator::PerEntity => Integrator::Path,
                    }
                }
                "v" => {
                    let mode = match self.window.present_mode() {
                        PresentMode::Vsync => PresentMode::NoVsync,
                        PresentMode::NoVsync => PresentMode::Vsync,
                    };
                    self.window.set_present_mode(mode);
                }
                "+" | "=" => self.exposure.ev += 0.5,
                "-" => self.exposure.ev -= 0.5,
                _ => {}
            },
            Key::Named(NamedKey::Escape) => event_loop.exit(),
            _ => {}
        }
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.view.is_some() {
            return;
        }
        match self.start(event_loop) {
            Ok(v) => {
                v.window.window().request_redraw();
                self.view = Some(v);
            }
            Err(e) => {
                self.error = Some(e);
                event_loop.exit();
            }
        }
    }

    /// Between events: apply what was saved, and wake again in a tenth of a second to look.
    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        let Some(v) = self.view.as_mut() else { return };
        let reload = self.loaded.apply_reloads(radiant::DefaultLights::Auto);
        for line in reload.lines() {
            println!("{line}");
        }
        v.window.show_status(&reload);
        if reload.changed() {
            v.window.window().request_redraw();
        }
        event_loop.set_control_flow(ControlFlow::WaitUntil(
            Instant::now() + Duration::from_millis(100),
        ));
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        let Some(v) = self.view.as_mut() else { return };
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(size) => {
                if let Err(e) = v.window.resize(size.width, size.height) {
                    println!("error: cannot resize: {e}");
                }
                v.window.window().request_redraw();
            }
            WindowEvent::RedrawRequested => {
                if let Err(e) = v.redraw(&mut self.loaded) {
                    self.error = Some(e);
                    event_loop.exit();
                    return;
                }
                let frames = v.window.clock().frames();
                if self.exit_after.is_some_and(|n| frames >= n) {
                    event_loop.exit();
                } else if self.exit_after.is_some() {
                    v.window.window().request_redraw();
                }
            }
            WindowEvent::CursorMoved { position, .. } => {
                let p = Vec2::new(position.x as f32, position.y as f32);
                if let Some(start) = v.dragging {
                    let d = p - start;
                    v.orbit.yaw -= d.x * 0.01;
                    v.orbit.pitch = (v.orbit.pitch + d.y * 0.01).clamp(-1.5, 1.5);
                    v.dragging = Some(p);
                    v.window.window().request_redraw();
                }
                v.cursor = p;
            }
            WindowEvent::MouseInput {
                state,
                button: MouseButton::Left,
                ..
            } => {
                v.dragging = (state == ElementState::Pressed).then_some(v.cursor);
            }
            WindowEvent::MouseWheel { delta, .. } => {
                let steps = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y,
                    MouseScrollDelta::PixelDelta(p) => p.y as f32 / 40.0,
                };
                v.orbit.distance = (v.orbit.distance * 0.9f32.powf(steps)).max(0.05);
                v.window.window().request_redraw();
            }
            WindowEvent::KeyboardInput { event, .. } if event.state == ElementState::Pressed => {
                v.key(event.logical_key.as_ref(), event_loop);
                v.window.window().request_redraw();
            }
            _ => {}
        }
    }
}

fn main() {
    let mut args = std::env::args().skip(1);
    let mut scene_path: Option<PathBuf> = None;
    let mut exit_after = None;
    while let Some(a) = args.next() {
        if a == "--exit-after" {
            exit_after = args.next().and_then(|n| n.parse().ok());
        } else {
            scene_path = Some(a.into());
        }
    }
    let fail = |e: String| -> ! {
        eprintln!("error: {e}");
        std::process::exit(1);
    };
    let mut loaded = load_world(scene_path.as_deref(), &LoadOptions::default())
        .unwrap_or_else(|e| fail(e.to_string()));
    for n in &loaded.notes {
        println!("{n}");
    }
    if loaded.path.is_some() {
        match loaded.watch() {
            Ok(()) => println!("watching {} for changes", loaded.server.root().display()),
            Err(e) => println!("warning: {e}: the scene will not reload"),
        }
    }
    let event_loop = EventLoop::new().unwrap_or_else(|e| {
        fail(format!(
            "no display to open a window on ({e}); try `xvfb-run cargo run --example viewer`"
        ))
    });
    let mut app = App {
        loaded,
        exit_after,
        view: None,
        error: None,
    };
    if let Err(e) = event_loop.run_app(&mut app) {
        fail(e.to_string());
    }
    if let Some(e) = app.error {
        fail(e);
    }
}
