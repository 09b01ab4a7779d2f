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
//! Xvfb); `--screenshot FILE.png` saves the last frame. The window, the reloads, the frame
//! loop and its readout are radiant-window's [`App`]; what is here is the game.

use std::path::Path;
use std::time::Duration;

use radiant::glam::{Quat, Vec3};
use radiant::hecs::{Entity, World};
use radiant::{FrameReport, LoadedWorld, Material, Mesh, Shading, Transform, Visible};
use radiant_window::winit::keyboard::KeyCode;
use radiant_window::{App, AppError, Args, Frame};

/// How far the yard's walls let the cube go from the centre.
const YARD: f32 = 6.3;
/// The cube's speed, m/s, and turning rate, rad/s.
const SPEED: f32 = 3.5;
const TURN: f32 = 2.5;
/// How close the cube must come to a coin to pick it up.
const REACH: f32 = 0.8;

/// The keys the game reads.
#[derive(Default)]
struct Input {
    forward: bool,
    back: bool,
    left: bool,
    right: bool,
}

impl Input {
    fn of(frame: &Frame<'_>) -> Self {
        let held = |a, b| frame.input.held(a) || frame.input.held(b);
        Self {
            forward: held(KeyCode::KeyW, KeyCode::ArrowUp),
            back: held(KeyCode::KeyS, KeyCode::ArrowDown),
            left: held(KeyCode::KeyA, KeyCode::ArrowLeft),
            right: held(KeyCode::KeyD, KeyCode::ArrowRight),
        }
    }
}

/// The game's own entities and state, next to the level's.
struct Game {
    player: Entity,
    heading: f32,
    coins: Vec<Entity>,
    score: usize,
    /// Whether the camera follows the cube (else it stays where the level puts it).
    follow: bool,
    /// Where the level puts the camera.
    overview: Transform,
    /// This second's frames.
    spent: Spent,
    since_print: f32,
}

impl Game {
    /// Spawns the cube and the coins into the level.
    fn new(level: &mut LoadedWorld) -> Self {
        let store = &mut level.server.store;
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
        let world = &mut level.world;
        let player = world.spawn((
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
                world.spawn((
                    Transform::from_translation(at)
                        .with_rotation(Quat::from_rotation_x(std::f32::consts::FRAC_PI_2)),
                    coin,
                    gold,
                    Shading::Gouraud,
                ))
            })
            .collect();
        let overview = world
            .get::<&Transform>(level.camera)
            .map(|t| *t)
            .unwrap_or_default();
        Self {
            player,
            heading: std::f32::consts::PI,
            coins,
            score: 0,
            follow: false,
            overview,
            spent: Spent::default(),
            since_print: 0.0,
        }
    }

    /// One step of the game's systems: drive the cube, spin the coins, pick up what the cube
    /// reaches, and follow it with the camera.
    fn update(&mut self, frame: &mut Frame<'_>) {
        if frame.reloaded {
            // The file places the camera anew (the following camera moves it again).
            if let Ok(t) = frame.world.get::<&Transform>(frame.camera) {
                self.overview = *t;
            }
        }
        if frame.input.pressed(KeyCode::KeyC) {
            self.toggle_camera(frame.world, frame.camera);
        }
        let mut input = Input::of(frame);
        if frame.scripted {
            // Driven by itself: forward, turning, so that it sweeps the ring of coins.
            (input.forward, input.left) = (true, true);
        }
        self.drive(frame.world, &input, frame.dt);
        self.spin_coins(frame.world, frame.time);
        self.pick_up(frame.world);
        if self.follow {
            self.follow(frame.world, frame.camera);
        }
        *frame.status = format!("{} of {} coins", self.score, self.coins.len());
        if let Some(r) = frame.last_report {
            self.spent.add(r);
        }
        self.since_print += frame.dt;
        if self.since_print >= 1.0 {
            println!("frame {}: {}", frame.number, self.spent);
            (self.spent, self.since_print) = (Spent::default(), 0.0);
        }
    }

    fn drive(&mut self, world: &mut World, i: &Input, dt: f32) {
        let turn = (i.left as i32 - i.right as i32) as f32;
        let push = (i.forward as i32 - i.back as i32) as f32;
        self.heading += turn * TURN * dt;
        let ahead = Vec3::new(self.heading.sin(), 0.0, self.heading.cos());
        if let Ok(mut t) = world.get::<&mut Transform>(self.player) {
            let p = t.translation + ahead * push * SPEED * dt;
            t.translation = p.clamp(Vec3::new(-YARD, p.y, -YARD), Vec3::new(YARD, p.y, YARD));
            t.rotation = Quat::from_rotation_y(self.heading);
        }
    }

    fn spin_coins(&mut self, world: &mut World, time: f32) {
        let spin =
            Quat::from_rotation_y(time * 2.0) * Quat::from_rotation_x(std::f32::consts::FRAC_PI_2);
        for &c in &self.coins {
            if let Ok(mut t) = world.get::<&mut Transform>(c) {
                t.rotation = spin;
                t.translation.y = 0.6 + 0.1 * (time * 3.0 + t.translation.x).sin();
            }
        }
    }

    fn pick_up(&mut self, world: &mut World) {
        let Ok(at) = world.get::<&Transform>(self.player).map(|t| t.translation) else {
            return;
        };
        for &c in &self.coins {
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
    fn toggle_camera(&mut self, world: &mut World, camera: Entity) {
        self.follow = !self.follow;
        if !self.follow
            && let Ok(mut c) = world.get::<&mut Transform>(camera)
        {
            *c = self.overview;
        }
    }

    /// The camera behind and above the cube, looking at it.
    fn follow(&mut self, world: &mut World, camera: Entity) {
        let Ok(at) = world.get::<&Transform>(self.player).map(|t| t.translation) else {
            return;
        };
        let behind = Vec3::new(self.heading.sin(), 0.0, self.heading.cos()) * -6.0;
        if let Ok(mut t) = world.get::<&mut Transform>(camera) {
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

fn main() -> Result<(), AppError> {
    let args = Args::parse();
    let default = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/game/level.toml");
    let mut app = App::scene(Some(args.scene.as_deref().unwrap_or(&default)))?
        .title("radiant: coin yard")
        .orbit(false);
    let mut game = Game::new(app.loaded());
    app.run_with(move |frame| game.update(frame))
}
