//! `FrameStats`: what a frame did, and what it skipped and why.

use std::fmt;
use std::time::Duration;

use radiant_scene::Shading;

/// How pass times were measured.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Timing {
    /// GPU timestamp queries around each pass.
    GpuTimestamps,
    /// Wall-clock time from submitting a pass to the GPU finishing it (adapters without
    /// timestamp queries, such as llvmpipe on GL).
    #[default]
    CpuClock,
}

/// One pass that ran.
#[derive(Clone, Debug, PartialEq)]
pub struct PassStats {
    /// The shading model the pass draws.
    pub model: Shading,
    /// Draw calls: one per (mesh, winding) group.
    pub draws: u32,
    /// Instances drawn.
    pub instances: u32,
    /// Triangles submitted (instances × triangles per mesh).
    pub triangles: u64,
    /// Time taken, measured as [`FrameStats::timing`] says.
    pub time: Duration,
}

/// Why a pass was not encoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SkipReason {
    /// No entity in the world uses this model.
    NoEntities,
    /// Entities use it, but all were outside the view frustum.
    AllCulled,
    /// Entities use it, but all are hidden (`Visible(false)`).
    AllHidden,
}

impl fmt::Display for SkipReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            SkipReason::NoEntities => "no entity uses it",
            SkipReason::AllCulled => "all its entities are outside the view",
            SkipReason::AllHidden => "all its entities are hidden",
        })
    }
}

/// Entities drawn with a different model from the one they asked for.
#[derive(Clone, Debug, PartialEq)]
pub struct Substitution {
    /// The model the entities asked for.
    pub requested: Shading,
    /// The model they were drawn with.
    pub drawn_with: Shading,
    /// How many entities.
    pub entities: usize,
    /// Why.
    pub reason: &'static str,
}

/// Bytes written to the GPU this frame, by kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Uploads {
    /// Vertex and index data of meshes that were new or changed.
    pub mesh_bytes: u64,
    /// Meshes uploaded.
    pub meshes: u32,
    /// Per-instance transforms and material indices that changed.
    pub instance_bytes: u64,
    /// Material parameters that changed.
    pub material_bytes: u64,
    /// Light parameters that changed.
    pub light_bytes: u64,
    /// The per-frame uniform (camera, ambient), if it changed.
    pub frame_bytes: u64,
}

impl Uploads {
    /// All bytes uploaded.
    pub fn total(&self) -> u64 {
        self.mesh_bytes
            + self.instance_bytes
            + self.material_bytes
            + self.light_bytes
            + self.frame_bytes
    }
}

/// What a frame did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FrameStats {
    /// The passes that ran, in order.
    pub passes: Vec<PassStats>,
    /// The passes that were not encoded, and why.
    pub skipped: Vec<(Shading, SkipReason)>,
    /// Entities drawn with a stand-in model.
    pub substitutions: Vec<Substitution>,
    /// Entities drawn.
    pub visible_entities: usize,
    /// Entities outside the view frustum, not drawn.
    pub culled_entities: usize,
    /// Entities hidden by `Visible(false)`.
    pub hidden_entities: usize,
    /// Entities not drawn because their mesh or material is missing or invalid, with the
    /// reason (one line per distinct problem).
    pub invalid: Vec<String>,
    /// Point, spot and directional lights in the frame.
    pub lights: usize,
    /// Data written to the GPU.
    pub uploads: Uploads,
    /// How pass times were measured.
    pub timing: Timing,
    /// Whether the frame was drawn with 4× MSAA.
    pub msaa: bool,
    /// CPU time for the whole frame: gather, sync, encode, submit and wait.
    pub frame_time: Duration,
}

impl FrameStats {
    /// The stats of the pass for `model`, if it ran.
    pub fn pass(&self, model: Shading) -> Option<&PassStats> {
        self.passes.iter().find(|p| p.model == model)
    }

    /// Draw calls in all passes.
    pub fn draws(&self) -> u32 {
        self.passes.iter().map(|p| p.draws).sum()
    }

    /// Triangles in all passes.
    pub fn triangles(&self) -> u64 {
        self.passes.iter().map(|p| p.triangles).sum()
    }
}

impl fmt::Display for FrameStats {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let ms = |d: Duration| d.as_secs_f64() * 1e3;
        writeln!(
            f,
            "frame: {:.2} ms, {} entities drawn, {} culled, {} hidden, {} lights",
            ms(self.frame_time),
            self.visible_entities,
            self.culled_entities,
            self.hidden_entities,
            self.lights
        )?;
        let timing = match self.timing {
            Timing::GpuTimestamps => "GPU",
            Timing::CpuClock => "CPU",
        };
        for p in &self.passes {
            writeln!(
                f,
                "  pass {:<12} {:>3} draws {:>6} instances {:>9} triangles  {:>8.3} ms ({timing})",
                p.model.name(),
                p.draws,
                p.instances,
                p.triangles,
                ms(p.time)
            )?;
        }
        for (model, reason) in &self.skipped {
            writeln!(f, "  skipped {:<9} {reason}", model.name())?;
        }
        for s in &self.substitutions {
            writeln!(
                f,
                "  note: {} {} entit{} drawn with {}: {}",
                s.entities,
                s.requested.name(),
                if s.entities == 1 { "y" } else { "ies" },
                s.drawn_with.name(),
                s.reason
            )?;
        }
        for i in &self.invalid {
            writeln!(f, "  not drawn: {i}")?;
        }
        let u = &self.uploads;
        write!(
            f,
            "  uploaded {} bytes: mesh {} ({} meshes), instances {}, materials {}, lights {}, frame {}",
            u.total(),
            u.mesh_bytes,
            u.meshes,
            u.instance_bytes,
            u.material_bytes,
            u.light_bytes,
            u.frame_bytes
        )
    }
}
