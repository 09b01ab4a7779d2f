//! # radiant-window
//!
//! radiant in a [winit] window: the few lines between a window and a frame on it.
//! [`WindowTarget`] owns the window's surface and the render target, and sets up the device
//! (or takes the host's own); it resizes, picks the present mode, draws a world with a
//! [`radiant::Renderer`] and presents it, and times the frame loop ([`FrameClock`]).
//! Hot reload is an opt-in on the world side: [`radiant::LoadedWorld::watch`] and
//! [`apply_reloads`](radiant::LoadedWorld::apply_reloads), whose [`Reload`]
//! [`WindowTarget::show_status`] puts in the title bar.
//!
//! For a scene program, [`App`] is the whole loop in one call: a window, an orbit camera, hot
//! reload, the shading keys, a frame-time readout and a per-frame `update` closure over the
//! world (see the [`app`](App) docs). [`WindowTarget`] stays for hosts that own their loop.
//!
//! The headless path does not need this crate: [`radiant::Renderer::headless`] and a
//! [`radiant::RenderTarget`] work without a window.
//!
//! ## A frame loop
//!
//! ```no_run
//! use std::sync::Arc;
//! use radiant_window::{WindowOptions, WindowTarget, winit};
//! use winit::application::ApplicationHandler;
//! use winit::event::WindowEvent;
//! use winit::event_loop::{ActiveEventLoop, EventLoop};
//!
//! struct App {
//!     window: Option<(WindowTarget, radiant::Renderer)>,
//!     world: radiant::hecs::World,
//!     store: radiant::AssetStore,
//!     camera: radiant::hecs::Entity,
//! }
//!
//! impl ApplicationHandler for App {
//!     fn resumed(&mut self, event_loop: &ActiveEventLoop) {
//!         let window = Arc::new(event_loop.create_window(Default::default()).unwrap());
//!         let target = WindowTarget::new(window, &WindowOptions::default()).unwrap();
//!         let renderer = radiant::Renderer::new(target.context().clone());
//!         self.window = Some((target, renderer));
//!     }
//!
//!     fn window_event(&mut self, event_loop: &ActiveEventLoop, _: winit::window::WindowId, event: WindowEvent) {
//!         let Some((target, renderer)) = self.window.as_mut() else { return };
//!         match event {
//!             WindowEvent::CloseRequested => event_loop.exit(),
//!             WindowEvent::Resized(size) => target.resize(size.width, size.height).unwrap(),
//!             WindowEvent::RedrawRequested => {
//!                 let settings = radiant::FrameSettings::default();
//!                 target
//!                     .draw(renderer, &self.world, &self.store, self.camera, &settings, Default::default())
//!                     .unwrap();
//!                 target.window().request_redraw();
//!             }
//!             _ => {}
//!         }
//!     }
//! }
//!
//! let mut world = radiant::hecs::World::new();
//! let camera = world.spawn((radiant::Camera::default(), radiant::Transform::IDENTITY));
//! let mut app = App { window: None, world, store: radiant::AssetStore::new(), camera };
//! EventLoop::new().unwrap().run_app(&mut app).unwrap();
//! ```

pub mod app;

pub use app::{App, AppError, Args, Frame, Input};

use std::collections::VecDeque;
use std::sync::Arc;
use std::time::{Duration, Instant};

use radiant::hecs::{Entity, World};
use radiant::{
    AssetStore, Exposure, FrameReport, FrameSettings, GpuContext, Reload, RenderError,
    RenderTarget, Renderer,
};
use winit::window::Window;

pub use winit;

/// Why a window cannot be drawn to.
#[derive(Debug, thiserror::Error)]
pub enum WindowError {
    /// The window gave no surface.
    #[error("cannot create a surface for the window: {0}")]
    Surface(#[from] wgpu::CreateSurfaceError),
    /// No adapter can present to the surface.
    #[error("no adapter can draw to this window: {0}")]
    Adapter(#[from] wgpu::RequestAdapterError),
    /// The adapter gave no device.
    #[error("cannot create a device: {0}")]
    Device(#[from] wgpu::RequestDeviceError),
    /// The surface and the adapter have no configuration in common.
    #[error("the window's surface is not supported by the adapter")]
    Unsupported,
    /// Rendering failed.
    #[error(transparent)]
    Render(#[from] RenderError),
}

/// When a finished frame is shown.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PresentMode {
    /// At the display's refresh, never tearing (`Fifo` where nothing better exists): a frame
    /// loop then runs at most at the refresh rate.
    #[default]
    Vsync,
    /// As soon as it is done (`Immediate` or `Mailbox` where the platform has them, else
    /// vsync): for measuring what a frame costs.
    NoVsync,
}

impl PresentMode {
    fn wgpu(self) -> wgpu::PresentMode {
        match self {
            Self::Vsync => wgpu::PresentMode::AutoVsync,
            Self::NoVsync => wgpu::PresentMode::AutoNoVsync,
        }
    }
}

/// How [`WindowTarget::new`] sets up.
#[derive(Clone, Copy, Debug, Default)]
pub struct WindowOptions {
    /// When frames are shown.
    pub present: PresentMode,
    /// Which adapter to prefer where there are several.
    pub power: wgpu::PowerPreference,
}

/// A window's surface with a radiant render target of its size: [`draw`](Self::draw) renders
/// a world into the target and presents it.
pub struct WindowTarget {
    window: Arc<Window>,
    instance: wgpu::Instance,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    ctx: GpuContext,
    target: RenderTarget,
    present: PresentMode,
    clock: FrameClock,
    title: String,
}

impl WindowTarget {
    /// Sets up a device of its own for `window`: an instance from the environment
    /// (`WGPU_BACKEND` and friends), an adapter that can present to the window, and a
    /// device with GPU timestamps where the adapter has them.
    pub fn new(window: Arc<Window>, options: &WindowOptions) -> Result<Self, WindowError> {
        let instance =
            wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let surface = instance.create_surface(window.clone())?;
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: options.power,
            force_fallback_adapter: false,
            compatible_surface: Some(&surface),
            apply_limit_buckets: false,
        }))?;
        let (device, queue) =
            pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
                label: Some("radiant window"),
                required_features: adapter.features() & wgpu::Features::TIMESTAMP_QUERY,
                required_limits: adapter.limits(),
                experimental_features: wgpu::ExperimentalFeatures::disabled(),
                memory_hints: wgpu::MemoryHints::Performance,
                trace: wgpu::Trace::Off,
            }))?;
        Self::configured(window, instance, surface, &adapter, device, queue, options)
    }

    /// For a host that has its own device: `window`'s surface on `instance`, drawn with
    /// `device` and `queue` of `adapter` (which must be able to present to it).
    pub fn with_device(
        window: Arc<Window>,
        instance: &wgpu::Instance,
        adapter: &wgpu::Adapter,
        device: wgpu::Device,
        queue: wgpu::Queue,
        options: &WindowOptions,
    ) -> Result<Self, WindowError> {
        let surface = instance.create_surface(window.clone())?;
        Self::configured(
            window,
            instance.clone(),
            surface,
            adapter,
            device,
            queue,
            options,
        )
    }

    fn configured(
        window: Arc<Window>,
        instance: wgpu::Instance,
        surface: wgpu::Surface<'static>,
        adapter: &wgpu::Adapter,
        device: wgpu::Device,
        queue: wgpu::Queue,
        options: &WindowOptions,
    ) -> Result<Self, WindowError> {
        let size = window.inner_size();
        let mut config = surface
            .get_default_config(adapter, size.width.max(1), size.height.max(1))
            .ok_or(WindowError::Unsupported)?;
        config.present_mode = options.present.wgpu();
        surface.configure(&device, &config);
        let ctx = GpuContext::from_device(adapter, device, queue);
        let target = RenderTarget::new(&ctx, config.width, config.height)?;
        let title = window.title();
        Ok(Self {
            window,
            instance,
            surface,
            config,
            ctx,
            target,
            present: options.present,
            clock: FrameClock::default(),
            title,
        })
    }

    /// The device, for a [`Renderer`] (`Renderer::new(target.context().clone())`).
    pub fn context(&self) -> &GpuContext {
        &self.ctx
    }

    /// The window.
    pub fn window(&self) -> &Window {
        &self.window
    }

    /// The target's size in pixels: the window's inner size when it was last resized.
    pub fn size(&self) -> (u32, u32) {
        (self.config.width, self.config.height)
    }

    /// The width over the height, for a camera.
    pub fn aspect(&self) -> f32 {
        self.config.width as f32 / self.config.height as f32
    }

    /// The render target the frames are drawn into (HDR, before tone mapping).
    pub fn target(&self) -> &RenderTarget {
        &self.target
    }

    /// The frame loop's timing.
    pub fn clock(&self) -> &FrameClock {
        &self.clock
    }

    /// The present mode in use.
    pub fn present_mode(&self) -> PresentMode {
        self.present
    }

    /// Presents with `mode` from the next frame on.
    pub fn set_present_mode(&mut self, mode: PresentMode) {
        self.present = mode;
        self.config.present_mode = mode.wgpu();
        self.surface.configure(&self.ctx.device, &self.config);
    }

    /// Follows the window to `width` × `height` pixels (call it on `WindowEvent::Resized`).
    /// A zero size (a minimised window) is ignored until the next real one.
    pub fn resize(&mut self, width: u32, height: u32) -> Result<(), WindowError> {
        if width == 0 || height == 0 || (width, height) == self.size() {
            return Ok(());
        }
        self.config.width = width;
        self.config.height = height;
        self.surface.configure(&self.ctx.device, &self.config);
        self.target = RenderTarget::new(&self.ctx, width, height)?;
        Ok(())
    }

    /// Renders `world` from `camera` into the target and presents it, tone-mapped with
    /// `exposure`. `None` when the surface had no frame to give (the window is hidden, or
    /// its surface was outdated or lost and has been set up again): draw again later.
    pub fn draw(
        &mut self,
        renderer: &mut Renderer,
        world: &World,
        assets: &AssetStore,
        camera: Entity,
        settings: &FrameSettings,
        exposure: Exposure,
    ) -> Result<Option<FrameReport>, WindowError> {
        let Some(frame) = self.next_frame()? else {
            return Ok(None);
        };
        let report = renderer.render(world, assets, camera, &self.target, settings)?;
        let view = frame.texture.create_view(&Default::default());
        renderer.present(&self.target, &view, self.config.format, exposure);
        self.ctx.queue.present(frame);
        self.clock.tick();
        Ok(Some(report))
    }

    /// Puts a reload's outcome in the title bar: the error while a file is broken (the last
    /// good version stays on screen), the title alone again once a reload succeeds.
    pub fn show_status(&mut self, reload: &Reload) {
        if let Some(e) = reload.error() {
            self.window
                .set_title(&format!("{} — error: {e}", self.title));
        } else if reload.changed() {
            self.window.set_title(&self.title);
        }
    }

    /// The surface's next texture; `None` when there is none now.
    fn next_frame(&mut self) -> Result<Option<wgpu::SurfaceTexture>, WindowError> {
        match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(f) => Ok(Some(f)),
            wgpu::CurrentSurfaceTexture::Suboptimal(f) => {
                // Shown once as it is; the surface is set up again for the next one.
                self.surface.configure(&self.ctx.device, &self.config);
                Ok(Some(f))
            }
            wgpu::CurrentSurfaceTexture::Outdated => {
                self.surface.configure(&self.ctx.device, &self.config);
                Ok(None)
            }
            wgpu::CurrentSurfaceTexture::Lost => {
                self.surface = self.instance.create_surface(self.window.clone())?;
                self.surface.configure(&self.ctx.device, &self.config);
                Ok(None)
            }
            _ => Ok(None),
        }
    }
}

/// The frame loop's timing: the intervals between the last [`FrameClock::WINDOW`] presented
/// frames (a frame's whole cost, waits for the display included).
#[derive(Clone, Debug, Default)]
pub struct FrameClock {
    last: Option<Instant>,
    intervals: VecDeque<Duration>,
    frames: u64,
}

impl FrameClock {
    /// How many intervals the median is taken over.
    pub const WINDOW: usize = 120;

    /// Notes a presented frame; returns the interval since the one before.
    pub fn tick(&mut self) -> Option<Duration> {
        let now = Instant::now();
        self.frames += 1;
        let interval = self.last.map(|l| now - l);
        self.last = Some(now);
        if let Some(i) = interval {
            if self.intervals.len() == Self::WINDOW {
                self.intervals.pop_front();
            }
            self.intervals.push_back(i);
        }
        interval
    }

    /// Frames presented so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// The last interval.
    pub fn last(&self) -> Option<Duration> {
        self.intervals.back().copied()
    }

    /// The median of the recent intervals.
    pub fn median(&self) -> Option<Duration> {
        let mut v: Vec<Duration> = self.intervals.iter().copied().collect();
        v.sort();
        v.get(v.len() / 2).copied()
    }

    /// Frames per second, from the median interval.
    pub fn fps(&self) -> Option<f64> {
        self.median()
            .filter(|m| !m.is_zero())
            .map(|m| 1.0 / m.as_secs_f64())
    }
}

impl std::fmt::Display for FrameClock {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match (self.median(), self.fps()) {
            (Some(m), Some(fps)) => write!(
                f,
                "{:.2} ms a frame ({fps:.1} fps, median of the last {})",
                m.as_secs_f64() * 1e3,
                self.intervals.len()
            ),
            _ => write!(f, "no interval yet ({} frames)", self.frames),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_clock_keeps_a_window_of_intervals_and_takes_their_median() {
        let mut c = FrameClock::default();
        assert_eq!(c.tick(), None);
        assert!(c.median().is_none() && c.fps().is_none());
        for _ in 0..(FrameClock::WINDOW + 10) {
            assert!(c.tick().is_some());
        }
        assert_eq!(c.frames(), FrameClock::WINDOW as u64 + 11);
        assert_eq!(c.intervals.len(), FrameClock::WINDOW);
        c.intervals = [3, 1, 2].map(Duration::from_millis).into_iter().collect();
        assert_eq!(c.median(), Some(Duration::from_millis(2)));
        assert_eq!(c.fps(), Some(500.0));
        assert!(c.to_string().starts_with("2.00 ms a frame (500.0 fps"));
    }
}
