//! What a frame did: [`FrameReport`], with the tracer's [`TraceReport`], and how it prints.

use std::fmt;
use std::time::{Duration, Instant};

use radiant_radiosity::{Outcome, RadiosityReport};
use radiant_raster::FrameStats;
use radiant_trace::{BuildStats, RayCounts};

#[cfg(doc)]
use crate::{Backend, Renderer};

/// Which tracer made the ray-traced part of a frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Tracer {
    /// Whitted, for the ray-traced entities, composited over the raster passes.
    #[default]
    Whitted,
    /// Whitted for the whole image, each entity's own model evaluated at its hits
    /// ([`Backend::Cpu`]).
    WhittedCpuBackend,
    /// The path tracer, for the whole image.
    Path,
}

impl Tracer {
    /// Its name in reports: `whitted`, `whitted (cpu backend)` or `path`.
    pub fn name(self) -> &'static str {
        match self {
            Tracer::Whitted => "whitted",
            Tracer::WhittedCpuBackend => "whitted (cpu backend)",
            Tracer::Path => "path",
        }
    }
}

impl std::fmt::Display for Tracer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// What the ray-traced part of a frame did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TraceReport {
    /// The tracer.
    pub integrator: Tracer,
    /// Rays cast, by kind.
    pub rays: RayCounts,
    /// What the hierarchies cost.
    pub build: BuildStats,
    /// Pixels traced (primary rays are cast only there).
    pub traced_pixels: u64,
    /// Pixels of the covered region whose last value was composited again, because none of
    /// their rays reaches anything that changed ([`Renderer::render`] keeps the traced layer
    /// between frames).
    pub kept_pixels: u64,
    /// Pixels whose value came from the tracer.
    pub composited_pixels: u64,
    /// The path tracer in [`Renderer::render`]: samples per pixel accumulated so far (0 for
    /// the Whitted tracer).
    pub samples: u32,
    /// Time spent tracing (excluding the build).
    pub time: Duration,
}

impl TraceReport {
    /// The report of tracer `integrator`, which cast `rays` over hierarchies that cost `build`
    /// and started tracing at `started`; its pixel counts are the caller's to fill in.
    pub(crate) fn traced(
        integrator: Tracer,
        rays: RayCounts,
        build: BuildStats,
        started: Instant,
    ) -> Self {
        Self {
            integrator,
            rays,
            build,
            time: started.elapsed(),
            ..Self::default()
        }
    }
}

/// What a frame did: the raster passes' statistics and the tracer's.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FrameReport {
    /// The raster passes (absent with the CPU backend or the path tracer).
    pub raster: Option<FrameStats>,
    /// The tracer (absent when no entity is ray-traced: then no ray is cast and no BVH built).
    pub trace: Option<TraceReport>,
    /// The radiosity solution, if [`Renderer::bake`] ran since the last frame: solved,
    /// re-shot or reused, and what it cost.
    pub radiosity: Option<RadiosityReport>,
    /// The whole frame.
    pub total: Duration,
}

impl fmt::Display for FrameReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(r) = &self.radiosity {
            writeln!(f, "{}", RadiosityLine(r))?;
        }
        if let Some(r) = &self.raster {
            writeln!(f, "{r}")?;
        }
        match &self.trace {
            None => writeln!(
                f,
                "ray tracing: skipped, no ray-traced entity (0 rays, no BVH)"
            )?,
            Some(t) => {
                writeln!(
                    f,
                    "ray tracing ({}): {:.2} ms over {} pixels ({} kept), {} composited; scene: {} BLAS built, {} refitted, TLAS {}, {} small meshes merged ({}), {} instances updated, emitters {} ({:.2} ms)",
                    t.integrator,
                    t.time.as_secs_f64() * 1e3,
                    t.traced_pixels,
                    t.kept_pixels,
                    t.composited_pixels,
                    t.build.blas_builds,
                    t.build.blas_refits,
                    if t.build.tlas_rebuilt {
                        "rebuilt"
                    } else {
                        "reused"
                    },
                    t.build.merged,
                    if t.build.merged_rebuilt {
                        "rebuilt"
                    } else {
                        "reused"
                    },
                    t.build.instances_updated,
                    if t.build.emitters_rebuilt {
                        "gathered"
                    } else {
                        "kept"
                    },
                    t.build.build_time.as_secs_f64() * 1e3
                )?;
                if t.samples > 0 {
                    writeln!(f, "  {} samples per pixel", t.samples)?;
                }
                let r = &t.rays;
                writeln!(
                    f,
                    "  rays: {} primary, {} shadow, {} reflection, {} refraction, {} bounce ({} total)",
                    r.primary,
                    r.shadow,
                    r.reflection,
                    r.refraction,
                    r.bounce,
                    r.total()
                )?;
            }
        }
        write!(f, "total: {:.2} ms", self.total.as_secs_f64() * 1e3)
    }
}

/// A radiosity report as one line of a frame report.
struct RadiosityLine<'a>(&'a RadiosityReport);

impl fmt::Display for RadiosityLine<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let r = self.0;
        match r.outcome {
            Outcome::Nothing => write!(f, "radiosity: skipped, no radiosity entity"),
            Outcome::StandIn => write!(
                f,
                "radiosity: stand-in, the geometry is moving (radiosity entities drawn Gouraud until it holds still for a frame)"
            ),
            Outcome::Reused => write!(
                f,
                "radiosity: reused ({} elements, nothing shot)",
                r.elements
            ),
            Outcome::Solved | Outcome::Reshot => write!(
                f,
                "radiosity: {} in {:.1} ms: {} surfaces ({} emissive), {} emitters of other passes, {} patches, {} elements, {} shots, {} rays, {:.2} % unshot, {:.1} MB",
                r.outcome.name(),
                r.time.as_secs_f64() * 1e3,
                r.surfaces,
                r.emissive_surfaces,
                r.emitters,
                r.patches,
                r.elements,
                r.shots,
                r.rays,
                r.unshot * 100.0,
                r.memory_bytes as f64 / 1e6
            ),
        }
    }
}
