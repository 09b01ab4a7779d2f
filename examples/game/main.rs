//! Coin yard: a small game on radiant's public API alone.
//!
//! Drive the cube (W A S D or the arrow keys) round a walled yard and pick up the spinning
//! coins. C switches between the level's overview camera and one that follows the cube. The yard comes from `examples/game/level.toml` and reloads in place when it is saved
//! (a broken save shows its error in the title bar and keeps the last good yard). A mirror
//! pillar and a glass block are ray-traced every frame; the traced layer is kept between
//! frames, so under the overview camera only the pixels whose rays reach the moving cube or a
//! coin are traced again (a following camera moves every frame, and every traced pixel with
//! it).
//! The frame time, from the window's clock and each frame's `FrameReport`, is in the title bar
//! and printed once a second.
//!
//! Run with `cargo run --release --example game`. `--exit-after N` drives the cube by itself
//! and closes the window after N frames, printing where the time went (a smoke test under
//! Xvfb); `--screenshot FILE.png` saves the last frame.

use std::path::Path;
use std::sync::Arc;
use std::time::{Duration, Instant};

use radiant::glam::{Quat, Vec3};
use radiant::hecs::Entity;
use radiant::{
    DefaultLights, FrameReport, FrameSettings, LoadOptions, LoadedWorld, Material, Mesh, Renderer,
    Shading, Transform, Visible, load_world, propagate_transforms,
};
use radiant_window::winit;
use radiant_window::{WindowOptions, WindowTarget};
use winit::application::ApplicationHandler;
use winit::event::{ElementState, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{KeyCode, PhysicalKey};
use winit::window::{Window, WindowId};

/// How far the yard's walls let the cube go from the centre.
const YARD: f32 = 6.3;
/// The cube's speed, m/s, and turning rate, rad/s.
const SPEED: f32 = 3.5;
const TURN: f32 = 2.5;
/// How close the cube must come to a coin to pick it up.
const REACH: f32 = 0.8;

/// The keys held down.
#[derive(Default)]
struct Input {
    forward: bool,
    back: bool,
    left: bool,
    right: bool,
}

impl Input {
    fn set(&mut self, key: KeyCode, down: bool) {
        match key {
            KeyCode::KeyW | KeyCode::ArrowUp => self.forward = down,
            KeyCode::KeyS | KeyCode::ArrowDown => self.back = down,
            KeyCode::KeyA | KeyCode::ArrowLeft => self.left = down,
            KeyCode::KeyD | KeyCode::ArrowRight => self.right = down,
            _ => {}
        }
    }
}

/// The game's own entities and state, next to the level's.
struct Game {
    level: LoadedWorld,
    player: Entity,
    heading: f32,
    coins: Vec<Entity>,
    score: usize,
    input: Input,
    time: f32,
    /// Whether the camera follows the cube (else it stays where the level puts it).
    follow: bool,
    /// Where the level puts the camera.
    overview: Transform,
}

impl Game {
    /// Loads the level and spawns the cube and the coins into it.
    fn new(level: &Path) -> Result<Self, String> {
        let mut loaded =
            load_world(Some(level), &LoadOptions::default()).map_err(|e| e.to_string())?;
        let store = &mut loaded.server.store;
        let cube = store.meshes.insert(Mesh::cube(0.6));
        let coin = store.meshes.insert(Mesh::cylinder(0.35, 0.08, 24));
        let paint = store.materials.insert(Material::phong(
            Vec3::new(0.15, 0.35, 0.85),
            Vec3::splat(0.5),
            60.0,
        ));
        let gold = store.materials.insert(Material::phong(
            Vec3::new(0.85, 0.65, 0.15),
            Vec3::splat(0.8),
            120.0,
        ));
        let player = loaded.world.spawn((
            Transform::from_translation(Vec3::new(0.0, 0.3, 3.0)),
            cube,
            paint,
            Shading::Phong,
        ));
        // Coins on a ring round the yard, standing on edge.
        let coins = (0..8)
            .map(|i| {
                let a = i as f32 / 8.0 * std::f32::consts::TAU;
                let at = Vec3::new(4.5 * a.cos(), 0.6, 4.5 * a.sin());
                loaded.world.spawn((
                    Transform::from_translation(at)
                        .with_rotation(Quat::from_rotation_x(std::f32::consts::FRAC_PI_2)),
                    coin,
                    gold,
                    Shading::Gouraud,
                ))
            })
            .collect();
        propagate_transforms(&mut loaded.world);
        let overview = *loaded
            .world
            .get::<&Transform>(loaded.camera)
            .map_err(|e| e.to_string())?;
        Ok(Self {
            level: loaded,
            player,
            heading: std::f32::consts::PI,
            coins,
            score: 0,
            input: Input::default(),
            time: 0.0,
            follow: false,
            overview,
        })
    }

    /// One step of the game's systems: drive the cube, spin the coins, pick up what the cube
    /// reaches, and follow it with the camera.
    fn update(&mut self, dt: f32) {
        self.time += dt;
        self.drive(dt);
        self.spin_coins();
        self.pick_up();
        if self.follow {
            self.follow();
        }
        propagate_transforms(&mut self.level.world);
    }

    fn drive(&mut self, dt: f32) {
        let i = &self.input;
        let turn = (i.left as i32 - i.right as i32) as f32;
        let push = (i.forward as i32 - i.back as i32) as f32;
        self.heading += turn * TURN * dt;
        let ahead = Vec3::new(self.heading.sin(), 0.0, self.heading.cos());
        if let Ok(mut t) = self.level.world.get::<&mut Transform>(self.player) {
            let p = t.translation + ahead * push * SPEED * dt;
            t.translation = p.clamp(Vec3::new(-YARD, p.y, -YARD), Vec3::new(YARD, p.y, YARD));
            t.rotation = Quat::from_rotation_y(self.heading);
        }
    }

    fn spin_coins(&mut self) {
        let spin = Quat::from_rotation_y(self.time * 2.0)
            * Quat::from_rotation_x(std::f32::consts::FRAC_PI_2);
        for &c in &self.coins {
            if let Ok(mut t) = self.level.world.get::<&mut Transform>(c) {
                t.rotation = spin;
                t.translation.y = 0.6 + 0.1 * (self.time * 3.0 + t.translation.x).sin();
            }
        }
    }

    fn pick_up(&mut self) {
        let Ok(at) = self
            .level
            .world
            .get::<&Transform>(self.player)
            .map(|t| t.translation)
        else {
            return;
        };
        for &c in &self.coins {
            let world = &mut self.level.world;
            let near = world
                .get::<&Transform>(c)
                .is_ok_and(|t| (t.translation - at).with_y(0.0).length() < REACH);
            let shown = world.get::<&Visible>(c).map_or(true, |v| v.0);
            if near && shown && world.insert_one(c, Visible(false)).is_ok() {
                self.score += 1;
                println!("coin! {} of {}", self.score, self.coins.len());
            }
        }
    }

    /// Follows the cube, or goes back to the level's overview (as the file places it).
    fn toggle_camera(&mut self) {
        self.follow = !self.follow;
        if !self.follow
            && let Ok(mut c) = self.level.world.get::<&mut Transform>(self.level.camera)
        {
            *c = self.overview;
        }
    }

    /// The camera behind and above the cube, looking at it.
    fn follow(&mut self) {
        let world = &mut self.level.world;
        let Ok(at) = world.get::<&Transform>(self.player).map(|t| t.translation) else {
            return;
        };
        let behind = Vec3::new(self.heading.sin(), 0.0, self.heading.cos()) * -6.0;
        if let Ok(mut t) = world.get::<&mut Transform>(self.level.camera) {
            *t = Transform::looking_at(at + behind + Vec3::Y * 3.5, at, Vec3::Y);
        }
    }
}

/// Where a second's frames spent their time, summed from their reports.
#[derive(Default)]
struct Spent {
    frames: u32,
    cpu: Duration,
    gpu: Duration,
    tracer: Duration,
    traced: u64,
    kept: u64,
}

impl Spent {
    fn add(&mut self, r: &FrameReport) {
        self.frames += 1;
        if let Some(s) = &r.raster {
            self.cpu += s.frame_time;
            self.gpu += s.pass_times.as_ref().map_or(Duration::ZERO, |t| t.total);
        }
        if let Some(t) = &r.trace {
            self.tracer += t.time + t.build.build_time;
            self.traced += t.traced_pixels;
            self.kept += t.kept_pixels;
        }
    }
}

impl std::fmt::Display for Spent {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let n = self.frames.max(1) as f64;
        let ms = |d: Duration| d.as_secs_f64() * 1e3 / n;
        write!(
            f,
            "per frame: raster CPU (gather, sync, encode) {:.2} ms, GPU passes {:.2} ms, tracer {:.2} ms; pixels traced {:.0}, kept {:.0}",
            ms(self.cpu),
            ms(self.gpu),
            ms(self.tracer),
            self.traced as f64 / n,
            self.kept as f64 / n
        )
    }
}

struct Running {
    window: WindowTarget,
    renderer: Renderer,
    settings: FrameSettings,
    last: Instant,
    /// This second's frames, and every frame's.
    spent: Spent,
    total: Spent,
    since_print: Instant,
}

struct App {
    game: Game,
    exit_after: Option<u64>,
    /// Where to save the last frame, at exit.
    screenshot: Option<std::path::PathBuf>,
    running: Option<Running>,
    error: Option<String>,
}

impl App {
    fn start(&mut self, event_loop: &ActiveEventLoop) -> Result<Running, String> {
        let window = event_loop
            .create_window(
                Window::default_attributes()
                    .with_title("radiant: coin yard")
                    .with_inner_size(winit::dpi::PhysicalSize::new(960, 540)),
            )
            .map_err(|e| format!("cannot open a window: {e}"))?;
        let window = WindowTarget::new(Arc::new(window), &WindowOptions::default())
            .map_err(|e| e.to_string())?;
        println!("adapter: {}", window.context().adapter);
        let mut renderer = Renderer::new(window.context().clone());
        renderer.prepare_pipelines(false);
        Ok(Running {
            window,
            renderer,
            settings: FrameSettings {
                background: self.game.level.background,
                ..FrameSettings::default()
            },
            last: Instant::now(),
            spent: Spent::default(),
            total: Spent::default(),
            since_print: Instant::now(),
        })
    }

    fn frame(&mut self) -> Result<(), String> {
        let Some(r) = self.running.as_mut() else {
            return Ok(());
        };
        let now = Instant::now();
        // A long stall (a reload, a resize) is not a long step.
        let dt = (now - r.last).as_secs_f32().min(0.1);
        r.last = now;
        if self.exit_after.is_some() {
            // Driven by itself: forward, turning, so that it sweeps the ring of coins.
            self.game.input.forward = true;
            self.game.input.left = true;
        }
        self.game.update(dt);
        let level = &self.game.level;
        let report = r
            .window
            .draw(
                &mut r.renderer,
                &level.world,
                &level.server.store,
                level.camera,
                &r.settings,
                Default::default(),
            )
            .map_err(|e| e.to_string())?;
        if let Some(report) = report {
            r.spent.add(&report);
            r.total.add(&report);
        }
        if r.since_print.elapsed() >= Duration::from_secs(1) {
            let clock = r.window.clock();
            println!("frame {}: {clock}; {}", clock.frames(), r.spent);
            r.window.window().set_title(&format!(
                "radiant: coin yard: {} of {} coins; {:.1} ms a frame",
                self.game.score,
                self.game.coins.len(),
                clock.median().unwrap_or_default().as_secs_f64() * 1e3
            ));
            r.spent = Spent::default();
            r.since_print = Instant::now();
        }
        Ok(())
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.running.is_some() {
            return;
        }
        match self.start(event_loop) {
            Ok(r) => {
                r.window.window().request_redraw();
                self.running = Some(r);
            }
            Err(e) => {
                self.error = Some(e);
                event_loop.exit();
            }
        }
    }

    /// A game draws continuously; between frames it applies what was saved.
    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        let Some(r) = self.running.as_mut() else {
            return;
        };
        let reload = self.game.level.apply_reloads(DefaultLights::Auto);
        for line in reload.lines() {
            println!("{line}");
        }
        r.window.show_status(&reload);
        if reload.changed() {
            // The file places the camera anew (the following camera moves it again).
            let level = &self.game.level;
            if let Ok(t) = level.world.get::<&Transform>(level.camera) {
                self.game.overview = *t;
            }
        }
        event_loop.set_control_flow(ControlFlow::Poll);
        r.window.window().request_redraw();
    }

    fn exiting(&mut self, _: &ActiveEventLoop) {
        let (Some(path), Some(r)) = (&self.screenshot, &self.running) else {
            return;
        };
        let saved = r
            .window
            .target()
            .read(r.window.context())
            .map_err(|e| e.to_string())
            .and_then(|image| {
                radiant::output::save(&image, path, Default::default()).map_err(|e| e.to_string())
            });
        match saved {
            Ok(()) => println!("wrote {}", path.display()),
            Err(e) => self.error = Some(format!("cannot save the screenshot: {e}")),
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(size) => {
                if let Some(r) = self.running.as_mut()
                    && let Err(e) = r.window.resize(size.width, size.height)
                {
                    println!("error: cannot resize: {e}");
                }
            }
            WindowEvent::KeyboardInput { event, .. } => {
                if let PhysicalKey::Code(code) = event.physical_key {
                    let pressed = event.state == ElementState::Pressed;
                    match code {
                        KeyCode::Escape => event_loop.exit(),
                        KeyCode::KeyC if pressed && !event.repeat => self.game.toggle_camera(),
                        _ => {}
                    }
                    self.game
                        .input
                        .set(code, event.state == ElementState::Pressed);
                }
            }
            WindowEvent::RedrawRequested => {
                if let Err(e) = self.frame() {
                    self.error = Some(e);
                    event_loop.exit();
                    return;
                }
                let frames = self
                    .running
                    .as_ref()
                    .map_or(0, |r| r.window.clock().frames());
                if self.exit_after.is_some_and(|n| frames >= n) {
                    if let Some(r) = &self.running {
                        println!(
                            "exiting after {frames} frames: {}; {}",
                            r.window.clock(),
                            r.total
                        );
                    }
                    event_loop.exit();
                }
            }
            _ => {}
        }
    }
}

fn main() {
    let mut args = std::env::args().skip(1);
    let mut exit_after = None;
    let mut screenshot = None;
    let mut level = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/game/level.toml");
    while let Some(a) = args.next() {
        match a.as_str() {
            "--exit-after" => exit_after = args.next().and_then(|n| n.parse().ok()),
            "--screenshot" => screenshot = args.next().map(std::path::PathBuf::from),
            _ => level = a.into(),
        }
    }
    let fail = |e: String| -> ! {
        eprintln!("error: {e}");
        std::process::exit(1);
    };
    let mut game = Game::new(&level).unwrap_or_else(|e| fail(e));
    match game.level.watch() {
        Ok(()) => println!("watching {} for changes", level.display()),
        Err(e) => println!("warning: {e}: the level will not reload"),
    }
    let event_loop = EventLoop::new().unwrap_or_else(|e| {
        fail(format!(
            "no display to open a window on ({e}); try `xvfb-run cargo run --example game`"
        ))
    });
    let mut app = App {
        game,
        exit_after,
        screenshot,
        running: None,
        error: None,
    };
    if let Err(e) = event_loop.run_app(&mut app) {
        fail(e.to_string());
    }
    if let Some(e) = app.error {
        fail(e);
    }
}
