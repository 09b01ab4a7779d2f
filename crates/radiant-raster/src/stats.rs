//! `FrameStats`: what a frame did, and what it skipped and why.

use std::fmt;
use std::time::Duration;

use radiant_scene::{Handle, Material, Mesh, MeshError, Shading};

/// How pass times were measured.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Timing {
    /// GPU timestamp queries around each pass.
    GpuTimestamps,
    /// Adapters without timestamp queries (llvmpipe on GL): wall-clock time from submitting a
    /// frame to the renderer hearing that the GPU finished it, for the whole frame only. It is
    /// exact after [`Renderer::finish`](crate::Renderer::finish), which waits; otherwise it
    /// includes the time until the next frame looked.
    #[default]
    CpuClock,
}

/// The GPU time of one frame's passes, read back after the GPU finished it: frames do not wait
/// for their own times (see [`FrameStats::pass_times`] and
/// [`Renderer::finish`](crate::Renderer::finish)).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PassTimes {
    /// The frame they belong to ([`FrameStats::frame`]).
    pub frame: u64,
    /// How they were measured.
    pub timing: Timing,
    /// Each timed pass, in order (empty with [`Timing::CpuClock`], which times whole frames).
    pub passes: Vec<(Shading, Duration)>,
    /// The whole frame's GPU time: the passes' sum, or the frame with [`Timing::CpuClock`].
    pub total: Duration,
}

impl PassTimes {
    /// The time of the pass for `model`, if it was timed.
    pub fn pass(&self, model: Shading) -> Option<Duration> {
        self.passes
            .iter()
            .find(|(m, _)| *m == model)
            .map(|(_, t)| *t)
    }
}

impl fmt::Display for PassTimes {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let ms = |d: Duration| d.as_secs_f64() * 1e3;
        match self.timing {
            Timing::GpuTimestamps => {
                write!(
                    f,
                    "GPU time of frame {}: {:.3} ms",
                    self.frame,
                    ms(self.total)
                )?;
                for (m, t) in &self.passes {
                    write!(f, ", {} {:.3} ms", m.name(), ms(*t))?;
                }
                Ok(())
            }
            Timing::CpuClock => write!(
                f,
                "frame {} took {:.3} ms from submit to done (CPU clock)",
                self.frame,
                ms(self.total)
            ),
        }
    }
}

/// One pass that ran.
#[derive(Clone, Debug, PartialEq)]
pub struct PassStats {
    /// The shading model the pass draws.
    pub model: Shading,
    /// Whether it draws blended surfaces (`AlphaMode::Blend`), which come after every opaque
    /// pass, back to front, a pass for each run of one model.
    pub blended: bool,
    /// Draw calls: one per (mesh, winding) group.
    pub draws: u32,
    /// Instances drawn.
    pub instances: u32,
    /// Triangles submitted (instances × triangles per mesh).
    pub triangles: u64,
    /// Flat pass only: draws whose face colours were computed per covered pixel instead of
    /// per corner (the renderer picks the stage with fewer evaluations; see
    /// [`FlatStage`](crate::FlatStage)).
    pub per_pixel_draws: u32,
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

/// Something wrong with what an entity names, found while drawing it.
#[derive(Clone, Debug, PartialEq)]
pub enum Problem {
    /// Its mesh handle names no mesh in the store: it is not drawn.
    MissingMesh(Handle<Mesh>),
    /// Its mesh failed validation: it is not drawn until the mesh changes.
    InvalidMesh {
        /// The mesh.
        mesh: Handle<Mesh>,
        /// What is wrong with it.
        error: MeshError,
    },
    /// Its material handle names no material in the store: it is drawn with
    /// [`Material::default`].
    MissingMaterial(Handle<Material>),
    /// Its material's measured BRDF table is not in the store, or does not fit in the
    /// device's largest storage buffer: the material reflects nothing (as in the tracers).
    MissingTable(Handle<radiant_scene::MeasuredBrdf>),
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Problem::MissingMesh(h) => write!(f, "{h:?}: the mesh is not in the store"),
            Problem::InvalidMesh { mesh, error } => write!(f, "{mesh:?}: {error}"),
            Problem::MissingMaterial(h) => write!(
                f,
                "{h:?}: the material is not in the store; drawn with the default material"
            ),
            Problem::MissingTable(h) => write!(
                f,
                "{h:?}: the measured BRDF table is not in the store (or too large for a storage buffer); it reflects nothing"
            ),
        }
    }
}

/// One [`Problem`] and how many entities had it this frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Invalid {
    /// What was wrong.
    pub problem: Problem,
    /// How many entities.
    pub entities: usize,
}

impl fmt::Display for Invalid {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.problem)?;
        if self.entities > 1 {
            write!(f, " ({} entities)", self.entities)?;
        }
        Ok(())
    }
}

/// Bytes written to the GPU this frame, by kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Uploads {
    /// Vertex and index data of meshes that were new or changed.
    pub mesh_bytes: u64,
    /// Segments of strand assets that were new or changed.
    pub strand_bytes: u64,
    /// Meshes uploaded.
    pub meshes: u32,
    /// Joint palettes, morph weights and posing parameters written for posed meshes posed
    /// on the GPU.
    pub pose_bytes: u64,
    /// Posed meshes posed on the GPU this frame (their pose changed).
    pub posed_on_gpu: u32,
    /// Per-instance transforms and material indices that changed.
    pub instance_bytes: u64,
    /// Material parameters that changed.
    pub material_bytes: u64,
    /// Light parameters that changed.
    pub light_bytes: u64,
    /// The per-frame uniform (camera, ambient), if it changed.
    pub frame_bytes: u64,
    /// Texels of textures that were new or changed, with their mip chains.
    pub texture_bytes: u64,
    /// Textures uploaded.
    pub textures: u32,
    /// CPU time spent making those textures' mip chains and writing them.
    pub texture_time: std::time::Duration,
    /// The shading tables (the ambient table and measured BRDFs) that were new or changed.
    pub table_bytes: u64,
    /// The shadow maps' uniform (their views and lights), if it changed.
    pub shadow_bytes: u64,
    /// The environment image's prefiltered maps, when its image or generation was new.
    pub environment_bytes: u64,
    /// CPU time spent prefiltering them (nothing when radiant-shading had them already, for
    /// Whitted) and writing them.
    pub environment_time: std::time::Duration,
}

impl Uploads {
    /// All bytes uploaded.
    pub fn total(&self) -> u64 {
        self.mesh_bytes
            + self.strand_bytes
            + self.instance_bytes
            + self.material_bytes
            + self.light_bytes
            + self.frame_bytes
            + self.texture_bytes
            + self.table_bytes
            + self.shadow_bytes
            + self.pose_bytes
            + self.environment_bytes
    }
}

/// What a frame did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FrameStats {
    /// This frame's number: 1 for a renderer's first frame, then counting up.
    pub frame: u64,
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
    /// Entities whose mesh or material is missing or invalid: one entry per distinct problem,
    /// in the order first met.
    pub invalid: Vec<Invalid>,
    /// Point, spot and directional lights in the frame.
    pub lights: usize,
    /// Data written to the GPU.
    pub uploads: Uploads,
    /// How this renderer times passes.
    pub timing: Timing,
    /// The GPU times of the latest earlier frame that had finished when this one was encoded
    /// (usually the one before). A frame never waits for its own; call
    /// [`Renderer::finish`](crate::Renderer::finish) for those.
    pub pass_times: Option<PassTimes>,
    /// Whether the frame was drawn with 4× MSAA.
    pub msaa: bool,
    /// The shadow maps: lights given maps and left without, maps rendered and skipped.
    pub shadows: crate::shadow::ShadowStats,
    /// The hair pass: strands drawn, assets uploaded, or why it was skipped.
    pub hair: crate::hair::HairStats,
    /// CPU time for the whole frame: extract, prepare, queue, encode and submit. The CPU does
    /// not wait for the GPU.
    pub frame_time: Duration,
}

impl FrameStats {
    /// The stats of the (opaque) pass for `model`, if it ran.
    pub fn pass(&self, model: Shading) -> Option<&PassStats> {
        self.passes.iter().find(|p| p.model == model && !p.blended)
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
            "frame {}: {:.2} ms on the CPU, {} entities drawn, {} culled, {} hidden, {} lights",
            self.frame,
            ms(self.frame_time),
            self.visible_entities,
            self.culled_entities,
            self.hidden_entities,
            self.lights
        )?;
        for p in &self.passes {
            let name = if p.blended {
                format!("{} blended", p.model.name())
            } else {
                p.model.name().to_string()
            };
            writeln!(
                f,
                "  pass {:<12} {:>3} draws {:>6} instances {:>9} triangles",
                name, p.draws, p.instances, p.triangles,
            )?;
        }
        let sh = &self.shadows;
        if sh.lights_mapped + sh.lights_over_budget + sh.lights_unreached > 0 {
            writeln!(
                f,
                "  shadows: {} lights mapped ({} maps rendered, {} reused, {} skipped, {} caster draws); unshadowed: {} over the budget, {} reaching no visible receiver",
                sh.lights_mapped,
                sh.maps_rendered,
                sh.maps_reused,
                sh.maps_skipped,
                sh.caster_draws,
                sh.lights_over_budget,
                sh.lights_unreached
            )?;
        }
        let h = &self.hair;
        if h.skipped.is_none() {
            writeln!(
                f,
                "  pass {:<12} {:>3} draws {:>6} strands {:>9} segments",
                "hair", h.entities, h.strands, h.segments,
            )?;
        }
        if let Some(t) = &self.pass_times {
            writeln!(f, "  {t}")?;
        }
        for (model, reason) in &self.skipped {
            writeln!(f, "  skipped {:<9} {reason}", model.name())?;
        }
        if let Some(reason) = h.skipped {
            writeln!(f, "  skipped {:<9} {reason}", "hair")?;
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
            writeln!(f, "  problem: {i}")?;
        }
        let u = &self.uploads;
        write!(
            f,
            "  uploaded {} bytes: mesh {} ({} meshes), poses {} ({} meshes posed on the GPU), strands {}, textures {} ({} textures, {:.1} ms with their mip chains), shading tables {}, instances {}, materials {}, lights {}, frame {}, shadows {}{}",
            u.total(),
            u.mesh_bytes,
            u.meshes,
            u.pose_bytes,
            u.posed_on_gpu,
            u.strand_bytes,
            u.texture_bytes,
            u.textures,
            u.texture_time.as_secs_f64() * 1e3,
            u.table_bytes,
            u.instance_bytes,
            u.material_bytes,
            u.light_bytes,
            u.frame_bytes,
            u.shadow_bytes,
            if u.environment_bytes > 0 {
                format!(
                    ", environment maps {} ({:.1} ms prefiltering and writing them)",
                    u.environment_bytes,
                    u.environment_time.as_secs_f64() * 1e3
                )
            } else {
                String::new()
            }
        )
    }
}
