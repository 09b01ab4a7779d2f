//! The one-call runner for scene programs: [`App`].
//!
//! A window, an orbit camera, hot reload of a scene file (or of the files a world built in
//! code loads), the shading keys, a frame-time readout, and a per-frame `update` closure over
//! the world. A host that owns its event loop uses [`WindowTarget`] instead.
//!
//! ```no_run
//! use radiant::glam::{Quat, Vec3};
//! use radiant::{Material, Mesh, PointLight, Shading, Transform, Camera};
//! use radiant_window::App;
//!
//! fn main() -> Result<(), radiant_window::AppError> {
//!     App::world("assets", |world, server| {
//!         let cube = server.store.meshes.insert(Mesh::cube(1.0));
//!         let red = server.store.materials.insert(Material::diffuse(Vec3::new(0.8, 0.1, 0.1)));
//!         world.spawn((cube, red, Shading::Phong, Transform::IDENTITY));
//!         world.spawn((PointLight::new(40.0), Transform::from_translation(Vec3::new(2.0, 3.0, 2.0))));
//!         let eye = Transform::looking_at(Vec3::new(0.0, 1.5, 4.0), Vec3::ZERO, Vec3::Y);
//!         world.spawn((Camera::default(), eye))
//!     })?
//!     .title("a spinning cube")
//!     .run_with(|frame| {
//!         for (t, _) in frame.world.query_mut::<(&mut Transform, &Shading)>() {
//!             t.rotation = Quat::from_rotation_y(frame.time);
//!         }
//!     })
//! }
//! ```
//!
//! Keys: 0–6 force no shading, unlit, flat, Gouraud, Phong, ray-traced or radiosity; `p`
//! switches to the path tracer and back; `+`/`-` change the exposure; `v` turns vsync off and
//! on; space pauses and resumes the animations; Escape quits. A model with animations plays
//! its first clip, looping ([`play_all`]), and the title bar
//! counts the clips. Dragging with the left button orbits the camera and the wheel zooms,
//! unless [`App::orbit`] turned that off. Command-line arguments ([`Args`]): a scene file,
//! `--exit-after N` (close after N frames: smoke tests; [`Frame::scripted`] is true), and
//! `--screenshot FILE` (save the last frame at exit). What the runner has to say (the adapter,
//! reloads, radiosity solves, the frame report once a second) goes to stdout, or wherever
//! [`App::on_message`] sends it.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use radiant::animation::{AnimationPlayer, animate, play_all};
use radiant::glam::{Vec2, Vec3};
use radiant::hecs::{Entity, World};
use radiant::{
    AssetServer, AssetStore, DefaultLights, Exposure, FrameReport, FrameSettings, Integrator,
    LoadError, LoadOptions, LoadedWorld, RadiosityOutcome, Renderer, SceneSummary, Shading,
    Transform, load_world, propagate_transforms,
};
use winit::application::ApplicationHandler;
use winit::event::{ElementState, KeyEvent, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{Key, KeyCode, NamedKey, PhysicalKey};
use winit::window::{Window, WindowId};

use crate::{PresentMode, WindowError, WindowOptions, WindowTarget};

/// Whether every animation player is paused (true for none).
fn animations_paused(world: &World) -> bool {
    world.query::<&AnimationPlayer>().iter().all(|p| p.paused)
}

/// Why an [`App`] stopped.
#[derive(thiserror::Error)]
pub enum AppError {
    /// The scene did not load.
    #[error(transparent)]
    Load(#[from] LoadError),
    /// There is no display to open a window on.
    #[error("no display to open a window on ({0}); try running under `xvfb-run`")]
    NoDisplay(String),
    /// The window could not be opened or drawn to.
    #[error(transparent)]
    Window(#[from] WindowError),
    /// Something else failed: the event loop, the screenshot.
    #[error("{0}")]
    Failed(String),
}

/// Shown as its message, so that `fn main() -> Result<(), AppError>` prints it readably.
impl std::fmt::Debug for AppError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        std::fmt::Display::fmt(self, f)
    }
}

/// The command line a scene program takes: a scene file, `--exit-after N`, `--screenshot FILE`,
/// `--environment FILE`.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Args {
    /// The scene file, the one argument that is not an option.
    pub scene: Option<PathBuf>,
    /// Close the window after this many frames.
    pub exit_after: Option<u64>,
    /// Save the last frame here at exit (PNG or EXR by its extension).
    pub screenshot: Option<PathBuf>,
    /// Light the scene with this environment image (`--environment FILE`, `.hdr` or OpenEXR).
    pub environment: Option<PathBuf>,
}

impl Args {
    /// The process's arguments.
    pub fn parse() -> Self {
        Self::from_args(std::env::args().skip(1))
    }

    /// Parses `args` (without the program's name).
    pub fn from_args(args: impl IntoIterator<Item = String>) -> Self {
        let mut out = Self::default();
        let mut args = args.into_iter();
        while let Some(a) = args.next() {
            match a.as_str() {
                "--exit-after" => out.exit_after = args.next().and_then(|n| n.parse().ok()),
                "--screenshot" => out.screenshot = args.next().map(PathBuf::from),
                "--environment" => out.environment = args.next().map(PathBuf::from),
                _ => out.scene = Some(a.into()),
            }
        }
        out
    }
}

/// The keys held down, and those pressed since the last frame (by their physical position).
#[derive(Clone, Debug, Default)]
pub struct Input {
    held: BTreeSet<KeyCode>,
    pressed: BTreeSet<KeyCode>,
}

impl Input {
    /// Whether `key` is down.
    pub fn held(&self, key: KeyCode) -> bool {
        self.held.contains(&key)
    }

    /// Whether `key` went down since the last frame (key repeat aside).
    pub fn pressed(&self, key: KeyCode) -> bool {
        self.pressed.contains(&key)
    }

    fn key(&mut self, event: &KeyEvent) {
        let PhysicalKey::Code(code) = event.physical_key else {
            return;
        };
        if event.state == ElementState::Pressed {
            if !event.repeat {
                self.pressed.insert(code);
            }
            self.held.insert(code);
        } else {
            self.held.remove(&code);
        }
    }
}

/// What an [`App`]'s `update` closure sees each frame, before the frame is drawn.
pub struct Frame<'a> {
    /// The world (transforms are propagated after `update`).
    pub world: &'a mut World,
    /// Its assets.
    pub store: &'a mut AssetStore,
    /// The camera drawn through.
    pub camera: Entity,
    /// Seconds since the last frame (at most 0.1: a stall is not a long step).
    pub dt: f32,
    /// Seconds of frames so far (the sum of `dt`).
    pub time: f32,
    /// This frame's number, from 1.
    pub number: u64,
    /// The keyboard.
    pub input: &'a Input,
    /// The frame's settings; the shading keys change them too.
    pub settings: &'a mut FrameSettings,
    /// The scene file (or a file it uses) was reloaded since the last frame.
    pub reloaded: bool,
    /// The program runs by itself (`--exit-after`): a game drives itself.
    pub scripted: bool,
    /// The last frame's report.
    pub last_report: Option<&'a FrameReport>,
    /// Put into the title bar after the frame time (a score, say).
    pub status: &'a mut String,
}

type Update = Box<dyn FnMut(&mut Frame<'_>)>;

/// A scene program's window: see the [module](self) for what it does.
pub struct App {
    loaded: LoadedWorld,
    title: String,
    orbit: bool,
    settings: FrameSettings,
    args: Args,
    /// Where the runner's lines go (stdout unless [`on_message`](Self::on_message) says).
    log: Box<dyn FnMut(&str)>,
    /// Lines from loading, said when the window opens.
    pending: Vec<String>,
}

/// The default sink of an [`App`]'s lines: stdout, where a closed stdout is no panic.
fn to_stdout(line: &str) {
    use std::io::Write;
    let _ = writeln!(std::io::stdout().lock(), "{line}");
}

impl App {
    /// The scene file at `path` (`.toml`, `.gltf` or `.glb`; `None`: the embedded showcase),
    /// loaded and watched: saving it, or a file it uses, reloads it in place, and a broken
    /// save keeps the last good version on screen with its error in the title bar.
    pub fn scene(path: Option<&Path>) -> Result<Self, AppError> {
        let mut loaded = load_world(path, &LoadOptions::default())?;
        let mut pending = loaded.notes.clone();
        if loaded.path.is_some() {
            pending.push(match loaded.watch() {
                Ok(()) => format!("watching {} for changes", loaded.server.root().display()),
                Err(e) => format!("warning: {e}: the scene will not reload"),
            });
        }
        Ok(Self::of(loaded, pending))
    }

    /// A world built in code: `build` spawns into the world and the server's store and
    /// returns the camera. Files it loads through the server (from `asset_root`, which is
    /// watched) reload in place when saved.
    pub fn world(
        asset_root: impl Into<PathBuf>,
        build: impl FnOnce(&mut World, &mut AssetServer) -> Entity,
    ) -> Result<Self, AppError> {
        let mut world = World::new();
        let mut server = AssetServer::new(asset_root);
        let camera = build(&mut world, &mut server);
        propagate_transforms(&mut world);
        let mut loaded = LoadedWorld {
            world,
            server,
            camera,
            background: None,
            notes: Vec::new(),
            path: None,
            material_names: Default::default(),
        };
        let pending = match loaded.watch() {
            Ok(()) => Vec::new(),
            Err(e) => vec![format!("warning: {e}: assets will not reload")],
        };
        Ok(Self::of(loaded, pending))
    }

    fn of(mut loaded: LoadedWorld, mut pending: Vec<String>) -> Self {
        let args = Args::parse();
        // `--environment FILE`: a bad file is said in the title bar and the scene shown
        // without it.
        if let Some(file) = &args.environment {
            pending.push(match loaded.set_environment(file, 1.0, 0.0) {
                Ok(()) => format!("lit by the environment image {}", file.display()),
                Err(e) => format!("warning: --environment: {e}"),
            });
        }
        Self {
            settings: FrameSettings {
                background: loaded.background,
                ..FrameSettings::default()
            },
            loaded,
            title: "radiant".into(),
            orbit: true,
            args,
            log: Box::new(to_stdout),
            pending,
        }
    }

    /// Where the runner's lines go instead of stdout: what loading noted, the adapter, each
    /// reload, each radiosity solve, the frame report once a second, the exit.
    pub fn on_message(mut self, log: impl FnMut(&str) + 'static) -> Self {
        self.log = Box::new(log);
        self
    }

    fn say(&mut self, line: &str) {
        (self.log)(line);
    }

    /// The window's title.
    pub fn title(mut self, title: impl Into<String>) -> Self {
        self.title = title.into();
        self
    }

    /// Whether the mouse orbits the camera (on by default; a program that places the camera
    /// itself turns it off).
    pub fn orbit(mut self, on: bool) -> Self {
        self.orbit = on;
        self
    }

    /// The first frame's settings.
    pub fn settings(mut self, settings: FrameSettings) -> Self {
        self.settings = settings;
        self
    }

    /// The command line to follow instead of the process's own.
    pub fn args(mut self, args: Args) -> Self {
        self.args = args;
        self
    }

    /// The world, its assets and its camera, to add to before running.
    pub fn loaded(&mut self) -> &mut LoadedWorld {
        &mut self.loaded
    }

    /// Opens the window and draws when something changes (an input, a reload, the path
    /// tracer's next samples), until it is closed.
    pub fn run(self) -> Result<(), AppError> {
        self.run_inner(None)
    }

    /// Opens the window and draws continuously, calling `update` before each frame.
    pub fn run_with(self, update: impl FnMut(&mut Frame<'_>) + 'static) -> Result<(), AppError> {
        self.run_inner(Some(Box::new(update)))
    }

    fn run_inner(mut self, update: Option<Update>) -> Result<(), AppError> {
        for line in std::mem::take(&mut self.pending) {
            self.say(&line);
        }
        let event_loop = EventLoop::new().map_err(|e| AppError::NoDisplay(e.to_string()))?;
        let mut runner = Runner {
            app: self,
            update,
            view: None,
            error: None,
        };
        event_loop
            .run_app(&mut runner)
            .map_err(|e| AppError::Failed(e.to_string()))?;
        runner.error.map_or(Ok(()), Err)
    }
}

/// Where the camera orbits: a target, a distance, and two angles.
struct Orbit {
    target: Vec3,
    distance: f32,
    yaw: f32,
    pitch: f32,
}

impl Orbit {
    /// The orbit through `t` about the point on its axis as far away as `centre`.
    fn about(t: &Transform, centre: Vec3) -> Self {
        let target = t.translation + t.rotation * Vec3::NEG_Z * (t.translation - centre).length();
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

/// The open window and what the frame loop keeps.
struct View {
    window: WindowTarget,
    renderer: Renderer,
    orbit: Option<Orbit>,
    exposure: Exposure,
    dragging: Option<Vec2>,
    cursor: Vec2,
    input: Input,
    last_frame: Instant,
    time: f32,
    reloaded: bool,
    report: Option<FrameReport>,
    status: String,
    since_readout: Instant,
    error_shown: bool,
    /// What the pointer handling has to say (a failed resize), for the runner's log.
    said: Vec<String>,
    /// The animation clips of the world's models (0 when nothing is animated).
    clips: usize,
}

struct Runner {
    app: App,
    update: Option<Update>,
    view: Option<View>,
    error: Option<AppError>,
}

impl Runner {
    fn open(&mut self, event_loop: &ActiveEventLoop) -> Result<View, AppError> {
        let attributes = Window::default_attributes()
            .with_title(self.app.title.clone())
            .with_inner_size(winit::dpi::PhysicalSize::new(960, 540));
        let window = event_loop
            .create_window(attributes)
            .map_err(|e| AppError::Failed(format!("cannot open a window: {e}")))?;
        let window = WindowTarget::new(Arc::new(window), &WindowOptions::default())?;
        self.app
            .say(&format!("adapter: {}", window.context().adapter));
        let mut renderer = Renderer::new(window.context().clone());
        renderer.prepare_pipelines(self.app.settings.msaa);
        // A playing animation would solve radiosity from the start every frame: the viewer
        // shows the Gouraud stand-in while the geometry moves, and solves once it holds still
        // (space pauses).
        renderer.set_radiosity_settings(radiant::RadiositySettings {
            moving: radiant::WhileMoving::StandIn,
            ..renderer.radiosity_settings()
        });
        let loaded = &self.app.loaded;
        let orbit = if self.app.orbit {
            let summary =
                SceneSummary::of(&loaded.world, &loaded.server.store, &loaded.material_names);
            loaded
                .world
                .get::<&Transform>(loaded.camera)
                .ok()
                .map(|t| Orbit::about(&t, summary.bounds.center()))
        } else {
            None
        };
        Ok(View {
            window,
            renderer,
            orbit,
            exposure: Exposure::default(),
            dragging: None,
            cursor: Vec2::ZERO,
            input: Input::default(),
            last_frame: Instant::now(),
            time: 0.0,
            reloaded: false,
            report: None,
            status: String::new(),
            since_readout: Instant::now(),
            error_shown: false,
            said: Vec::new(),
            clips: 0,
        })
    }

    /// One frame: the orbit, the update, the radiosity bake, the draw, the readout.
    fn frame(&mut self) -> Result<(), AppError> {
        let (Some(v), app) = (self.view.as_mut(), &mut self.app) else {
            return Ok(());
        };
        let loaded = &mut app.loaded;
        let now = Instant::now();
        let dt = (now - v.last_frame).as_secs_f32().min(0.1);
        v.last_frame = now;
        v.time += dt;
        if let Some(orbit) = &v.orbit
            && let Ok(mut t) = loaded.world.get::<&mut Transform>(loaded.camera)
        {
            *t = orbit.transform();
        }
        // Animated models play (space pauses them): players advance, then their clips are
        // sampled into the nodes' transforms, before the update sees the world.
        v.clips = play_all(&mut loaded.world);
        animate(&mut loaded.world, dt);
        if let Some(update) = self.update.as_mut() {
            update(&mut Frame {
                world: &mut loaded.world,
                store: &mut loaded.server.store,
                camera: loaded.camera,
                dt,
                time: v.time,
                number: v.window.clock().frames() + 1,
                input: &v.input,
                settings: &mut app.settings,
                reloaded: v.reloaded,
                scripted: app.args.exit_after.is_some(),
                last_report: v.report.as_ref(),
                status: &mut v.status,
            });
        }
        v.input.pressed.clear();
        v.reloaded = false;
        propagate_transforms(&mut loaded.world);
        v.renderer
            .pose(&mut loaded.world, &mut loaded.server.store, &app.settings);
        // Radiosity: solved when the scene changed, reused while only the camera moves.
        let store = &mut loaded.server.store;
        let baked = v
            .renderer
            .bake(&mut loaded.world, store, &app.settings, |_| {});
        if matches!(
            baked.outcome,
            RadiosityOutcome::Solved | RadiosityOutcome::Reshot
        ) {
            (app.log)(&format!(
                "radiosity {}: {} elements, {} shots in {:.2} s",
                baked.outcome.name(),
                baked.elements,
                baked.shots,
                baked.time.as_secs_f64()
            ));
        }
        let (world, store) = (&loaded.world, &loaded.server.store);
        let drawn = v.window.draw(
            &mut v.renderer,
            world,
            store,
            loaded.camera,
            &app.settings,
            v.exposure,
        )?;
        if let Some(report) = drawn {
            v.report = Some(report);
        }
        self.readout();
        Ok(())
    }

    /// Once a second, and after the first frame: the frame time in the title bar (unless a
    /// reload error is shown there) and the last frame's report on stdout.
    fn readout(&mut self) {
        let Some(v) = self.view.as_mut() else { return };
        let clock = v.window.clock();
        if clock.frames() != 1 && v.since_readout.elapsed() < Duration::from_secs(1) {
            return;
        }
        v.since_readout = Instant::now();
        if let Some(report) = &v.report {
            self.app
                .say(&format!("frame {} ({clock}):\n{report}", clock.frames()));
        }
        if !v.error_shown {
            let ms = clock.median().unwrap_or_default().as_secs_f64() * 1e3;
            let mut title = format!("{} — {ms:.1} ms a frame", self.app.title);
            if v.clips > 0 {
                let paused = if animations_paused(&self.app.loaded.world) {
                    ", paused"
                } else {
                    ""
                };
                title = format!("{title} — {} animation clips{paused}", v.clips);
            }
            if !v.status.is_empty() {
                title = format!("{title} — {}", v.status);
            }
            v.window.window().set_title(&title);
        }
    }

    /// The runner's own keys.
    fn key(&mut self, event: &KeyEvent, event_loop: &ActiveEventLoop) {
        let (Some(v), settings) = (self.view.as_mut(), &mut self.app.settings) else {
            return;
        };
        v.input.key(event);
        if event.state != ElementState::Pressed {
            return;
        }
        match event.logical_key.as_ref() {
            Key::Character("0") => settings.force = None,
            Key::Character(c @ ("1" | "2" | "3" | "4" | "5" | "6")) => {
                let i = c.parse::<usize>().unwrap_or(1) - 1;
                settings.force = Shading::ALL.get(i).copied();
            }
            Key::Character("p") => {
                settings.integrator = match settings.integrator {
                    Integrator::Path => Integrator::PerEntity,
                    Integrator::PerEntity => Integrator::Path,
                }
            }
            Key::Character("v") => {
                let mode = match v.window.present_mode() {
                    PresentMode::Vsync => PresentMode::NoVsync,
                    PresentMode::NoVsync => PresentMode::Vsync,
                };
                v.window.set_present_mode(mode);
            }
            Key::Character("+" | "=") => v.exposure.ev += 0.5,
            Key::Character("-") => v.exposure.ev -= 0.5,
            Key::Named(NamedKey::Space) if v.clips > 0 => {
                let world = &mut self.app.loaded.world;
                let pause = !animations_paused(world);
                for p in world.query_mut::<&mut AnimationPlayer>() {
                    p.paused = pause;
                }
            }
            Key::Named(NamedKey::Escape) => event_loop.exit(),
            _ => {}
        }
    }

    /// Whether to draw again at once: a program with an update animates; the path tracer
    /// draws until it has its samples; a smoke test runs its frames.
    fn wants_redraw(&self) -> bool {
        let accumulating = self
            .view
            .as_ref()
            .and_then(|v| v.report.as_ref())
            .and_then(|r| r.trace)
            .is_some_and(|t| t.traced_pixels > 0 && t.samples > 0);
        let animated = self.view.as_ref().is_some_and(|v| v.clips > 0);
        self.update.is_some() || self.app.args.exit_after.is_some() || accumulating || animated
    }
}

impl ApplicationHandler for Runner {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.view.is_some() {
            return;
        }
        match self.open(event_loop) {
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

    /// Between events: apply what was saved; then draw on (an animation) or look again in a
    /// tenth of a second.
    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        let continuous = self.wants_redraw();
        let Some(v) = self.view.as_mut() else { return };
        let reload = self.app.loaded.apply_reloads(DefaultLights::Auto);
        for line in reload.lines() {
            self.app.say(&line);
        }
        v.window.show_status(&reload);
        if reload.changed() {
            v.error_shown = reload.error().is_some();
            v.reloaded = true;
            v.window.window().request_redraw();
        }
        if continuous {
            event_loop.set_control_flow(ControlFlow::Poll);
        } else {
            let next = Instant::now() + Duration::from_millis(100);
            event_loop.set_control_flow(ControlFlow::WaitUntil(next));
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        if self.view.is_none() {
            return;
        }
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::RedrawRequested => {
                if let Err(e) = self.frame() {
                    self.error = Some(e);
                    event_loop.exit();
                    return;
                }
                let frames = self.view.as_ref().map_or(0, |v| v.window.clock().frames());
                if self.app.args.exit_after.is_some_and(|n| frames >= n) {
                    event_loop.exit();
                } else if self.wants_redraw()
                    && let Some(v) = &self.view
                {
                    v.window.window().request_redraw();
                }
            }
            WindowEvent::KeyboardInput { event, .. } => {
                self.key(&event, event_loop);
                self.redraw();
            }
            other => {
                let Some(v) = self.view.as_mut() else { return };
                let again = v.pointer(other);
                for line in std::mem::take(&mut v.said) {
                    self.app.say(&line);
                }
                if again {
                    self.redraw();
                }
            }
        }
    }

    fn exiting(&mut self, _: &ActiveEventLoop) {
        let Some(v) = &self.view else { return };
        let clock = v.window.clock();
        self.app
            .say(&format!("exiting after {} frames: {clock}", clock.frames()));
        let Some(path) = self.app.args.screenshot.clone() else {
            return;
        };
        let saved = v
            .window
            .target()
            .read(v.window.context())
            .map_err(|e| e.to_string())
            .and_then(|image| {
                radiant::output::save(&image, &path, Default::default()).map_err(|e| e.to_string())
            });
        match saved {
            Ok(()) => self.app.say(&format!("wrote {}", path.display())),
            Err(e) => {
                self.error = Some(AppError::Failed(format!("cannot save the screenshot: {e}")))
            }
        }
    }
}

impl Runner {
    fn redraw(&self) {
        if let Some(v) = &self.view {
            v.window.window().request_redraw();
        }
    }
}

impl View {
    /// Resizes, orbits and zooms; whether the frame must be drawn again.
    fn pointer(&mut self, event: WindowEvent) -> bool {
        match event {
            WindowEvent::Resized(size) => {
                if let Err(e) = self.window.resize(size.width, size.height) {
                    self.said.push(format!("error: cannot resize: {e}"));
                }
                true
            }
            WindowEvent::CursorMoved { position, .. } => {
                let p = Vec2::new(position.x as f32, position.y as f32);
                self.cursor = p;
                let (Some(start), Some(orbit)) = (self.dragging, self.orbit.as_mut()) else {
                    return false;
                };
                let d = p - start;
                orbit.yaw -= d.x * 0.01;
                orbit.pitch = (orbit.pitch + d.y * 0.01).clamp(-1.5, 1.5);
                self.dragging = Some(p);
                true
            }
            WindowEvent::MouseInput {
                state,
                button: MouseButton::Left,
                ..
            } => {
                self.dragging = (state == ElementState::Pressed).then_some(self.cursor);
                false
            }
            WindowEvent::MouseWheel { delta, .. } => {
                let Some(orbit) = self.orbit.as_mut() else {
                    return false;
                };
                let steps = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y,
                    MouseScrollDelta::PixelDelta(p) => p.y as f32 / 40.0,
                };
                orbit.distance = (orbit.distance * 0.9f32.powf(steps)).max(0.05);
                true
            }
            _ => false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arguments_are_a_scene_and_two_options_in_any_order() {
        let args = |a: &[&str]| Args::from_args(a.iter().map(|s| s.to_string()));
        assert_eq!(args(&[]), Args::default());
        let a = args(&["--exit-after", "12", "level.toml", "--screenshot", "s.png"]);
        assert_eq!(a.scene.as_deref(), Some(Path::new("level.toml")));
        assert_eq!(a.exit_after, Some(12));
        assert_eq!(a.screenshot.as_deref(), Some(Path::new("s.png")));
        // A count that is not a number is no count.
        assert_eq!(args(&["--exit-after", "x"]).exit_after, None);
        let a = args(&["--environment", "sky.hdr", "level.toml"]);
        assert_eq!(a.environment.as_deref(), Some(Path::new("sky.hdr")));
        assert_eq!(a.scene.as_deref(), Some(Path::new("level.toml")));
    }

    #[test]
    fn the_orbit_starts_where_the_camera_is() {
        for (eye, centre) in [
            (Vec3::new(0.0, 2.0, 6.0), Vec3::ZERO),
            (Vec3::new(-3.0, 1.0, -4.0), Vec3::new(1.0, 0.5, 2.0)),
            (Vec3::new(10.0, -2.0, 0.5), Vec3::new(0.0, 0.0, 0.0)),
        ] {
            let t = Transform::looking_at(eye, centre, Vec3::Y);
            let o = Orbit::about(&t, centre);
            let back = o.transform();
            assert!(
                (back.translation - eye).length() < 1e-3 * eye.length().max(1.0),
                "{eye}"
            );
            let fwd = |t: &Transform| t.rotation * Vec3::NEG_Z;
            assert!(fwd(&back).dot(fwd(&t)) > 0.9999, "{eye}");
        }
    }
}
