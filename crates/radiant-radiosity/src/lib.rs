//! # radiant-radiosity
//!
//! Diffuse global illumination, solved once and shown at raster speed: the textbook's
//! radiosity, for entities shaded [`Shading::Radiosity`](radiant_scene::Shading::Radiosity).
//!
//! - **Meshing** ([`elements`]): each surface's triangles are bisected at their longest
//!   edges into *patches* (what shoots) and finer *elements* (what receives), conforming, so
//!   the Gouraud-interpolated result has no T-vertex. After each solve the elements whose
//!   reflected radiance differs from a neighbour's by more than a contrast are split and the
//!   scene is solved again: shadow boundaries, contact edges and corners get small elements.
//! - **Form factors** ([`form_factor`]): the exact differential-area-to-polygon formula from
//!   each element's centre to the shooting patch, clipped to the element's hemisphere, times
//!   the fraction of 1 to 16 visibility rays through radiant-trace's BVH that arrive.
//!   Area-to-area factors integrate the same formula ([`form_factor::area_to_area`]).
//! - **Solving** ([`solver`]): progressive refinement by shooting (Cohen et al. 1988). The
//!   punctual lights (with shadow rays) and the ambient light are shot first as direct light,
//!   emissive surfaces shoot their emission, and shooting goes on until the unshot power is
//!   below a tolerance. Cohen's ambient term spreads what is left. Storage grows linearly with
//!   the element count: no form factor is stored.
//! - **The environment image** ([`environment`]): each element side gathers it as direct
//!   light, with a shadow ray per direction (the image's distribution and the cosine, by
//!   multiple importance sampling), so a sky lights the floor and not the underside of a
//!   table; the solve then reflects it like any other light.
//! - **Keeping** ([`Radiosity`]): the solution is kept between frames; a camera move reuses
//!   it, an edited light or emission shoots only the difference, and a moved surface, occluder
//!   or edited material solves again. [`RadiosityReport`] says which happened.
//! - **Output**: per-vertex irradiance / π in a refined copy of each entity's mesh
//!   ([`RadiosityMesh`](radiant_scene::RadiosityMesh)), which the raster passes draw by
//!   Gouraud interpolation and `--backend cpu` interpolates the same way.
//!
//! Elements are one-sided (the front of each triangle, as its vertex normals say); the
//! ambient light reaches every element unoccluded, as it does in the raster passes.

pub mod bake;
pub mod elements;
pub mod environment;
pub mod form_factor;
pub mod solver;

pub use bake::{Outcome, Progress, Radiosity, RadiosityReport, RadiositySettings, WhileMoving};
pub use environment::EnvironmentSource;
pub use solver::{Convergence, DirectLight, ShotStats};
