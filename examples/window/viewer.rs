//! A window with an orbit camera, rendering a scene file with radiant embedded in a host's
//! own wgpu device, the way a game would.
//!
//! Run with `cargo run --release --example viewer [-- scene.toml]` (default: the showcase).
//!
//! - Drag with the left mouse button to orbit, scroll to zoom.
//! - Keys 1–6 force unlit, flat, Gouraud, Phong, Blinn-Phong or ray-traced shading; 0 gives
//!   every entity its own model again. `+`/`-` change the exposure.
//! - `--exit-after N` closes the window after N frames (for smoke tests under Xvfb).
//!
//! The frame statistics are printed to stdout once a second.

use std::sync::Arc;
use std::time::Instant;

use radiant::glam::{Vec2, Vec3};
use radiant::{
    AssetStore, Exposure, FrameSettings, GpuContext, RenderTarget, Renderer, Scene, SceneSummary,
    Shading, Transform, camera_or_framed, propagate_transforms,
};
use winit::application::ApplicationHandler;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, EventLoop};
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
    window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    renderer: Renderer,
    device: wgpu::Device,
    queue: wgpu::Queue,
    target: RenderTarget,
    world: radiant::hecs::World,
    store: AssetStore,
    camera: radiant::hecs::Entity,
    orbit: Orbit,
    settings: FrameSettings,
    exposure: Exposure,
    dragging: Option<Vec2>,
    cursor: Vec2,
    frames: u64,
    last_report: Instant,
}

struct App {
    scene: Scene,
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
        let instance =
            wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let surface = instance
            .create_surface(window.clone())
            .map_err(|e| format!("cannot create a surface: {e}"))?;
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            force_fallback_adapter: false,
            compatible_surface: Some(&surface),
            apply_limit_buckets: false,
        }))
        .map_err(|e| format!("no adapter can draw to this window: {e}"))?;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("viewer"),
            required_features: adapter.features() & wgpu::Features::TIMESTAMP_QUERY,
            required_limits: adapter.limits(),
            experimental_features: wgpu::ExperimentalFeatures::disabled(),
            memory_hints: wgpu::MemoryHints::Performance,
            trace: wgpu::Trace::Off,
        }))
        .map_err(|e| format!("cannot create a device: {e}"))?;
        let size = window.inner_size();
        let config = surface
            .get_default_config(&adapter, size.width.max(1), size.height.max(1))
            .ok_or("the surface is not supported by the adapter")?;
        surface.configure(&device, &config);

        // The host's device, handed to radiant.
        let ctx = GpuContext::from_device(&adapter, device.clone(), queue.clone());
        println!("adapter: {}", ctx.adapter);
        let renderer = Renderer::new(ctx);
        let target = renderer
            .create_target(config.width, config.height)
            .map_err(|e| e.to_string())?;

        let mut world = radiant::hecs::World::new();
        let mut store = AssetStore::new();
        let spawned = store.spawn_scene(&self.scene, &mut world);
        propagate_transforms(&mut world);
        let bounds = SceneSummary::of(&world, &store, &spawned.materials).bounds;
        let aspect = config.width as f32 / config.height as f32;
        let (camera, framed) = camera_or_framed(&mut world, &store, aspect);
        let t = *world.get::<&Transform>(camera).map_err(|e| e.to_string())?;
        // Orbit about what the camera looks at: the framed centre, or the point on its axis
        // as far away as the centre is.
        let look = if framed {
            bounds.center()
        } else {
            t.translation + t.rotation * Vec3::NEG_Z * (t.translation - bounds.center()).length()
        };
        let orbit = Orbit::from_transform(&t, look);
        Ok(View {
            window,
            surface,
            config,
            renderer,
            device,
            queue,
            target,
            world,
            store,
            camera,
            orbit,
            settings: FrameSettings {
                background: self.scene.background,
                ..FrameSettings::default()
            },
            exposure: Exposure::default(),
            dragging: None,
            cursor: Vec2::ZERO,
            frames: 0,
            last_report: Instant::now(),
        })
    }
}

impl View {
    fn redraw(&mut self) -> Result<(), String> {
        if let Ok(mut t) = self.world.get::<&mut Transform>(self.camera) {
            *t = self.orbit.transform();
        }
        propagate_transforms(&mut self.world);
        let frame = match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(f)
            | wgpu::CurrentSurfaceTexture::Suboptimal(f) => f,
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                self.surface.configure(&self.device, &self.config);
                return Ok(());
            }
            _ => return Ok(()),
        };
        let stats = self
            .renderer
            .render(
                &self.world,
                &self.store,
                self.camera,
                &self.target,
                &self.settings,
            )
            .map_err(|e| e.to_string())?;
        let view = frame.texture.create_view(&Default::default());
        self.renderer
            .present(&self.target, &view, self.config.format, self.exposure);
        self.queue.present(frame);
        self.frames += 1;
        if self.last_report.elapsed().as_secs_f32() >= 1.0 || self.frames == 1 {
            println!("frame {}:\n{stats}", self.frames);
            self.last_report = Instant::now();
        }
        Ok(())
    }

    fn resize(&mut self, width: u32, height: u32) {
        if width == 0 || height == 0 {
            return;
        }
        self.config.width = width;
        self.config.height = height;
        self.surface.configure(&self.device, &self.config);
        if let Ok(t) = self.renderer.create_target(width, height) {
            self.target = t;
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
                v.window.request_redraw();
                self.view = Some(v);
            }
            Err(e) => {
                self.error = Some(e);
                event_loop.exit();
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        let Some(v) = self.view.as_mut() else { return };
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(size) => {
                v.resize(size.width, size.height);
                v.window.request_redraw();
            }
            WindowEvent::RedrawRequested => {
                if let Err(e) = v.redraw() {
                    self.error = Some(e);
                    event_loop.exit();
                    return;
                }
                if self.exit_after.is_some_and(|n| v.frames >= n) {
                    event_loop.exit();
                } else if self.exit_after.is_some() {
                    v.window.request_redraw();
                }
            }
            WindowEvent::CursorMoved { position, .. } => {
                let p = Vec2::new(position.x as f32, position.y as f32);
                if let Some(start) = v.dragging {
                    let d = p - start;
                    v.orbit.yaw -= d.x * 0.01;
                    v.orbit.pitch = (v.orbit.pitch + d.y * 0.01).clamp(-1.5, 1.5);
                    v.dragging = Some(p);
                    v.window.request_redraw();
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
                v.window.request_redraw();
            }
            WindowEvent::KeyboardInput { event, .. } if event.state == ElementState::Pressed => {
                match event.logical_key.as_ref() {
                    Key::Character(c) => match c {
                        "0" => v.settings.force = None,
                        "1" | "2" | "3" | "4" | "5" | "6" => {
                            let i = c.parse::<usize>().unwrap_or(1) - 1;
                            v.settings.force = Shading::ALL.get(i).copied();
                        }
                        "+" | "=" => v.exposure.ev += 0.5,
                        "-" => v.exposure.ev -= 0.5,
                        _ => {}
                    },
                    Key::Named(NamedKey::Escape) => event_loop.exit(),
                    _ => {}
                }
                v.window.request_redraw();
            }
            _ => {}
        }
    }
}

fn main() {
    let mut args = std::env::args().skip(1);
    let mut scene_path = None;
    let mut exit_after = None;
    while let Some(a) = args.next() {
        if a == "--exit-after" {
            exit_after = args.next().and_then(|n| n.parse().ok());
        } else {
            scene_path = Some(a);
        }
    }
    let scene = match &scene_path {
        Some(p) => Scene::load(p),
        None => Scene::parse(radiant::SHOWCASE, "showcase.toml (embedded)"),
    };
    let scene = match scene {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    };
    let event_loop = match EventLoop::new() {
        Ok(l) => l,
        Err(e) => {
            eprintln!(
                "error: no display to open a window on ({e}); try `xvfb-run cargo run --example viewer`"
            );
            std::process::exit(1);
        }
    };
    let mut app = App {
        scene,
        exit_after,
        view: None,
        error: None,
    };
    if let Err(e) = event_loop.run_app(&mut app) {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
    if let Some(e) = app.error {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}
