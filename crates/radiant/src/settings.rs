//! What a frame is asked to do: [`FrameSettings`], and the settings of each pass made from
//! it in one place.

use glam::Vec3;
use radiant_raster::RenderSettings;
use radiant_scene::{GatherOptions, Lobe, Shading};
use radiant_trace::TraceSettings;

/// Where the entities that are not ray-traced are drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Backend {
    /// The GPU raster passes (wgpu).
    #[default]
    Gpu,
    /// The CPU: each entity's own model evaluated at the ray's hit, exactly as the raster pass
    /// evaluates it, for machines without a GPU.
    Cpu,
}

/// Which integrator makes the image.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Integrator {
    /// Each entity with its own model; ray-traced ones by the Whitted tracer.
    #[default]
    PerEntity,
    /// The path tracer for the whole image: the global-illumination reference.
    Path,
}

/// Everything a frame can be asked to do.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct FrameSettings {
    /// Shade every entity at this frequency instead of its own (the CLI's `--shading`).
    pub force: Option<Shading>,
    /// Evaluate every material with this lobe instead of its own (`--shading blinn-phong`).
    pub force_lobe: Option<Lobe>,
    /// Per-entity models or the path tracer.
    pub integrator: Integrator,
    /// GPU or CPU for the raster models.
    pub backend: Backend,
    /// Depth, samples, seed and cut-off of the tracers.
    pub trace: TraceSettings,
    /// Background radiance; `None` shows the environment (the ambient light's radiance) in
    /// every pass.
    pub background: Option<Vec3>,
    /// 4× MSAA for the raster passes (ray-traced pixels are traced once, at the centre).
    pub msaa: bool,
    /// The raster passes' shadow maps (on by default). The tracers cast shadow rays whatever
    /// this says, as `--backend cpu` does for the raster models.
    pub shadows: radiant_raster::ShadowSettings,
}

impl FrameSettings {
    /// The shading options the frame's [`DrawList`](radiant_scene::DrawList) is gathered
    /// under.
    pub(crate) fn gather(&self) -> GatherOptions {
        GatherOptions {
            force: self.force,
            force_lobe: self.force_lobe,
        }
    }

    /// The raster passes' settings: ray-traced entities are left to the tracer, which
    /// composites them in.
    pub(crate) fn raster(&self) -> RenderSettings {
        RenderSettings {
            force: self.force,
            force_lobe: self.force_lobe,
            ray_traced_stand_in: None,
            background: self.background,
            msaa: self.msaa,
            shadows: self.shadows,
            ..RenderSettings::default()
        }
    }

    /// The Whitted tracer's settings, with the frame's background.
    pub(crate) fn tracer(&self) -> TraceSettings {
        TraceSettings {
            background: self.background,
            ..self.trace
        }
    }
}
