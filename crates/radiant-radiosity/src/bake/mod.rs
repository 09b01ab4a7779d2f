//! The radiosity system: which entities take part, when to solve again, and the baked meshes.

use std::collections::{HashMap, HashSet};
use std::time::{Duration, Instant};

use glam::{Affine3A, Mat3, Vec3, Vec4};
use hecs::{Entity, World};
use radiant_scene::{
    Assets, DrawList, GatherOptions, Handle, LightSet, Lobe, Material, Mesh, RadiosityMesh,
    RenderAssets, Shading, Texture,
};
use radiant_shading::luminance;
use radiant_trace::environment::TracedEnvironment;
use radiant_trace::ray::Ray;
use radiant_trace::{SceneCache, TraceScene};

use crate::elements::SurfaceMesh;
use crate::environment::EnvironmentSource;
use crate::solver::{
    BACK, Convergence, DirectLight, Element, FRONT, ShotStats, Solver, Visibility,
};

/// How finely radiosity meshes and how far it converges. Sizes are fractions of the scene's
/// size: the diagonal of the bounds of every surface that takes part.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RadiositySettings {
    /// The longest patch edge (what shoots).
    pub patch_size: f32,
    /// The longest element edge before adaptive refinement (what receives).
    pub element_size: f32,
    /// Adaptive passes: after each solve, the elements whose reflected radiance differs from
    /// a neighbour's by more than `contrast` times the mean are split, and the scene is solved
    /// again.
    pub refine_passes: u32,
    /// See `refine_passes`.
    pub contrast: f32,
    /// No element edge is split below this.
    pub min_element: f32,
    /// No refinement goes past this many elements.
    pub max_elements: usize,
    /// When shooting stops.
    pub convergence: Convergence,
    /// What a frame does whose surfaces or occluders moved since the solution (an animated
    /// entity, a moved one).
    pub moving: WhileMoving,
    /// Directions each element side draws from the environment image, and as many from the
    /// cosine, each with a shadow ray ([`EnvironmentSource`]); unused without an image.
    pub environment_samples: u32,
}

/// What [`Radiosity::update`] does when the geometry changed since the solution. A form
/// factor depends on both surfaces' places and on everything between them, so a moved
/// surface or occluder changes the whole solution: there is no incremental re-solve.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum WhileMoving {
    /// Solve from the start in every frame the geometry changed: each frame correct, each
    /// one as slow as a first solve. What a render of single frames wants.
    #[default]
    Resolve,
    /// While the geometry changes from frame to frame, solve nothing and show the Gouraud
    /// stand-in (the baked meshes are removed, so the raster passes draw radiosity entities
    /// Gouraud and the frame report names the substitution); solve once it has held still
    /// for a frame. What an interactive program playing an animation wants.
    StandIn,
}

impl Default for RadiositySettings {
    fn default() -> Self {
        Self {
            patch_size: 1.0 / 8.0,
            element_size: 1.0 / 24.0,
            refine_passes: 2,
            contrast: 0.15,
            min_element: 1.0 / 256.0,
            max_elements: 60_000,
            convergence: Convergence::default(),
            moving: WhileMoving::default(),
            environment_samples: 64,
        }
    }
}

/// What [`Radiosity::update`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Outcome {
    /// No entity is shaded by radiosity: nothing solved, nothing baked.
    #[default]
    Nothing,
    /// Meshed and solved from the start: the first time, or a surface, material, occluder or
    /// setting changed.
    Solved,
    /// Only lights or emissions changed: their difference was shot into the kept solution.
    Reshot,
    /// Nothing that lights the surfaces changed (a camera move, say): the solution is kept.
    Reused,
    /// The geometry moved since the last frame and [`WhileMoving::StandIn`] holds: nothing
    /// solved, the baked meshes removed, the radiosity entities drawn Gouraud.
    StandIn,
}

impl Outcome {
    /// `"solved"`, `"re-shot"`, `"reused"` or `"none"`.
    pub fn name(self) -> &'static str {
        match self {
            Outcome::Nothing => "none",
            Outcome::Solved => "solved",
            Outcome::Reshot => "re-shot",
            Outcome::Reused => "reused",
            Outcome::StandIn => "stand-in",
        }
    }
}

/// What a solve cost and reached.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RadiosityReport {
    /// Solved, re-shot or reused.
    pub outcome: Outcome,
    /// Entities shaded by radiosity.
    pub surfaces: usize,
    /// Of those, the ones that emit (an emissive lamp under radiosity is one of the surfaces).
    pub emissive_surfaces: usize,
    /// Emitting entities of other passes that shoot into the solution.
    pub emitters: usize,
    /// Patches (shooters).
    pub patches: usize,
    /// Elements (receivers), after refinement.
    pub elements: usize,
    /// Shots, over every pass.
    pub shots: usize,
    /// Visibility and shadow rays cast.
    pub rays: u64,
    /// Unshot power left, as a fraction of what was put in.
    pub unshot: f32,
    /// Bytes the kept solution holds (solver and meshes).
    pub memory_bytes: usize,
    /// Time spent meshing and solving (zero when reused).
    pub time: Duration,
}

/// Where a solve is, for a progress bar.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Progress {
    /// The solve's pass (0 before any refinement).
    pub pass: u32,
    /// Passes in all.
    pub passes: u32,
    /// This pass's shots and unshot fraction so far.
    pub shots: ShotStats,
    /// The tolerance the unshot fraction must fall below.
    pub tolerance: f32,
}

/// One entity's part of the solution.
struct Surface {
    entity: Entity,
    mesh: SurfaceMesh,
    to_world: Affine3A,
    /// Its patches: world corners and front normal.
    patches: Vec<([Vec3; 3], Vec3)>,
    /// Its first patch in the solver.
    first_patch: u32,
    /// Its first element in the solver (elements are in triangle order).
    first_element: u32,
    /// A radiosity surface (it receives and is baked); otherwise an emitter of another pass.
    receives: bool,
    /// Diffuse reflectance (kd × diffuse fraction × texture mean).
    reflectance: Vec3,
    /// The diffuse fraction of the base colour.
    fraction: f32,
    emission: Vec3,
}

/// What a solution depends on, apart from lights and emission.
#[derive(Clone, Debug, PartialEq)]
struct GeometryKey {
    settings: RadiositySettings,
    entities: Vec<EntityKey>,
}

#[derive(Clone, Debug, PartialEq)]
struct EntityKey {
    entity: u64,
    transform: [u32; 12],
    mesh: Handle<Mesh>,
    generation: u64,
    /// 0: occluder, 1: emitter of another pass, 2: radiosity.
    role: u8,
    /// The material without its emission.
    material: Material,
    texture: Option<(Handle<Texture>, u64)>,
    casts: bool,
}

#[derive(Clone, Debug, PartialEq)]
struct LightKey {
    lights: LightSet,
    emissions: Vec<(u64, [u32; 3])>,
    /// The generation of the environment's image (a reloaded file lights anew).
    environment_image: Option<u64>,
}

/// A kept solution.
struct State {
    geometry: GeometryKey,
    lights: LightKey,
    surfaces: Vec<Surface>,
    solver: Solver,
    /// How far a shadow ray to a directional light goes.
    far: f32,
}

/// The radiosity of a world, kept between frames. [`update`](Self::update) solves when what
/// lights the radiosity surfaces changed, and [`install`](Self::install) writes the baked
/// meshes into the store and the entities ([`RadiosityMesh`]).
///
/// ```
/// use glam::Vec3;
/// use radiant_assets::AssetStore;
/// use radiant_radiosity::{Outcome, Radiosity, RadiositySettings};
/// use radiant_scene::{Material, Mesh, PointLight, Shading, Transform, propagate_transforms};
///
/// let mut world = hecs::World::new();
/// let mut store = AssetStore::new();
/// let floor = store.meshes.insert(Mesh::plane(2.0, 2.0, 1));
/// let grey = store.materials.insert(Material::diffuse(Vec3::splat(0.5)));
/// world.spawn((Transform::IDENTITY, floor, grey, Shading::Radiosity));
/// world.spawn((PointLight::new(4.0), Transform::from_translation(Vec3::Y)));
/// propagate_transforms(&mut world);
///
/// let mut radiosity = Radiosity::new(RadiositySettings::default());
/// let report = radiosity.update(&world, &store, None, |_| {});
/// assert_eq!(report.outcome, Outcome::Solved);
/// radiosity.install(&mut world, &mut store.meshes);
/// // Nothing changed: the next update keeps the solution.
/// assert_eq!(radiosity.update(&world, &store, None, |_| {}).outcome, Outcome::Reused);
/// ```
pub struct Radiosity {
    settings: RadiositySettings,
    cache: SceneCache,
    state: Option<State>,
    /// Baked meshes waiting for [`install`](Self::install).
    pending: Option<Vec<(Entity, Mesh)>>,
    /// The handles installed so far, by entity.
    installed: HashMap<Entity, Handle<Mesh>>,
    /// The geometry of the last frame that showed the stand-in ([`WhileMoving::StandIn`]).
    moved: Option<GeometryKey>,
    last: RadiosityReport,
}

/// Visibility through the tracer's BVH.
struct SceneVisibility<'a>(&'a TraceScene);

impl Visibility for SceneVisibility<'_> {
    fn visible(&self, from: Vec3, to: Vec3) -> bool {
        !self.0.occluded(&Ray {
            o: from,
            d: to - from,
            t_max: 1.0 - 1e-4,
        })
    }
}

impl Radiosity {
    /// A system with nothing solved yet.
    pub fn new(settings: RadiositySettings) -> Self {
        Self {
            settings,
            cache: SceneCache::new(),
            state: None,
            pending: None,
            installed: HashMap::new(),
            moved: None,
            last: RadiosityReport::default(),
        }
    }

    /// The settings.
    pub fn settings(&self) -> &RadiositySettings {
        &self.settings
    }

    /// Changes the settings; the next update solves from the start.
    pub fn set_settings(&mut self, settings: RadiositySettings) {
        self.settings = settings;
    }

    /// The last update's report.
    pub fn last_report(&self) -> RadiosityReport {
        self.last
    }

    /// Brings the solution up to date with `world`: solves from the start if a radiosity
    /// surface, a material, an occluder or the settings changed; shoots only the difference
    /// if just lights or emissions did; keeps it otherwise. `force` is the frame's forced
    /// shading (`--shading radiosity` puts every diffuse entity in). `progress` hears each
    /// pass's shots.
    pub fn update(
        &mut self,
        world: &World,
        assets: &impl RenderAssets,
        force: Option<Shading>,
        progress: impl FnMut(&Progress),
    ) -> RadiosityReport {
        let options = GatherOptions {
            force,
            force_lobe: None,
        };
        self.update_from(&DrawList::of(world, assets, options), assets, progress)
    }

    /// [`update`](Self::update) from a frame's [`DrawList`], under the shading it was
    /// gathered with.
    pub fn update_from(
        &mut self,
        list: &DrawList,
        assets: &impl RenderAssets,
        mut progress: impl FnMut(&Progress),
    ) -> RadiosityReport {
        let start = Instant::now();
        let gathered = gather(list, assets, &self.settings);
        if !gathered.inputs.iter().any(|s| s.receives) {
            let had = self.state.take().is_some() || !self.installed.is_empty();
            self.pending = had.then(Vec::new);
            self.last = RadiosityReport::default();
            return self.last;
        }
        let mut report = RadiosityReport::default();
        let same_geometry = self
            .state
            .as_ref()
            .is_some_and(|s| s.geometry == gathered.geometry);
        if same_geometry
            && self
                .state
                .as_ref()
                .is_some_and(|s| s.lights == gathered.lights)
        {
            self.last.outcome = Outcome::Reused;
            self.last.time = Duration::ZERO;
            self.last.shots = 0;
            self.last.rays = 0;
            return self.last;
        }
        // Geometry that moved since the solution, and since the last frame too: the stand-in
        // until it holds still.
        if !same_geometry
            && self.state.is_some()
            && self.settings.moving == WhileMoving::StandIn
            && self.moved.as_ref() != Some(&gathered.geometry)
        {
            self.moved = Some(gathered.geometry);
            self.pending = Some(Vec::new());
            self.last = RadiosityReport {
                outcome: Outcome::StandIn,
                time: start.elapsed(),
                ..RadiosityReport::default()
            };
            return self.last;
        }
        self.moved = None;
        // What blocks light: every surface with its own mesh, whatever was baked before.
        let meshed = meshed_surfaces(list);
        let (scene, _) =
            self.cache
                .build_from(meshed.as_ref().unwrap_or(list), assets, false, |_| true);
        let vis = SceneVisibility(&scene);
        let conv = self.settings.convergence;
        if same_geometry {
            let state = self.state.as_mut().expect("kept state");
            report.outcome = Outcome::Reshot;
            let lights = gathered.lights;
            let sky = scene.environment.as_deref();
            let direct = direct_light(&lights.lights, sky, &self.settings);
            report.rays += state.solver.relight(&direct, &vis, state.far);
            let emission: HashMap<u64, Vec3> = lights
                .emissions
                .iter()
                .map(|(e, c)| (*e, Vec3::from_array(c.map(f32::from_bits))))
                .collect();
            for s in &mut state.surfaces {
                s.emission = emission
                    .get(&s.entity.to_bits().get())
                    .copied()
                    .unwrap_or(Vec3::ZERO);
                let first = s.first_element as usize;
                for i in first..first + s.mesh.triangles.len() {
                    state.solver.set_emission(i, s.emission);
                }
            }
            let passes = 1;
            let stats = state.solver.converge(&conv, &vis, |shots| {
                progress(&Progress {
                    pass: 0,
                    passes,
                    shots: *shots,
                    tolerance: conv.tolerance,
                })
            });
            report.shots += stats.shots;
            report.rays += stats.rays;
            state.lights = lights;
        } else {
            let sky = scene.environment.as_deref();
            let state = self.solve(assets, gathered, (&vis, sky), &mut report, &mut progress);
            self.state = Some(state);
        }
        let state = self.state.as_ref().expect("a solution");
        report.surfaces = state.surfaces.iter().filter(|s| s.receives).count();
        report.emissive_surfaces = state
            .surfaces
            .iter()
            .filter(|s| s.receives && s.emission != Vec3::ZERO)
            .count();
        report.emitters = state.surfaces.len() - report.surfaces;
        report.patches = state.solver.patches.len();
        report.elements = state.solver.elements.len();
        report.unshot = state.solver.unshot_fraction();
        let baked = bake(state);
        report.memory_bytes = state.solver.memory_bytes()
            + baked
                .iter()
                .map(|(_, m)| m.positions.len() * 64 + m.indices.len() * 4)
                .sum::<usize>();
        self.pending = Some(baked);
        report.time = start.elapsed();
        self.last = report;
        report
    }

    /// Meshes, solves and refines from the start.
    fn solve(
        &self,
        assets: &impl RenderAssets,
        Gathered {
            inputs,
            geometry,
            lights,
        }: Gathered,
        (vis, sky): (&impl Visibility, Option<&TracedEnvironment>),
        report: &mut RadiosityReport,
        progress: &mut impl FnMut(&Progress),
    ) -> State {
        report.outcome = Outcome::Solved;
        let s = &self.settings;
        let mut lo = Vec3::splat(f32::INFINITY);
        let mut hi = Vec3::splat(f32::NEG_INFINITY);
        let mut surfaces: Vec<Surface> = Vec::new();
        for input in inputs {
            let Some(mesh) = assets
                .meshes()
                .get(input.mesh)
                .and_then(|m| SurfaceMesh::new(m, &input.to_world))
            else {
                continue;
            };
            for p in &mesh.world {
                lo = lo.min(*p);
                hi = hi.max(*p);
            }
            surfaces.push(Surface {
                entity: input.entity,
                mesh,
                to_world: input.to_world,
                patches: Vec::new(),
                first_patch: 0,
                first_element: 0,
                receives: input.receives,
                reflectance: input.reflectance,
                fraction: input.fraction,
                emission: input.emission,
            });
        }
        let diag = (hi - lo).length().max(1e-6);
        let cap = s.max_elements.max(1);
        let per_surface = (cap / surfaces.len().max(1)).max(1);
        for surface in &mut surfaces {
            surface.mesh.refine_to(s.patch_size * diag, per_surface / 4);
            surface.patches = (0..surface.mesh.triangles.len())
                .map(|t| {
                    (
                        surface.mesh.corners(t),
                        front_normal(&surface.mesh, t, &surface.to_world),
                    )
                })
                .collect();
            surface.mesh.patch = (0..surface.mesh.triangles.len() as u32).collect();
            surface.mesh.refine_to(s.element_size * diag, per_surface);
        }
        let far = diag * 4.0;
        let epsilon = diag * 1e-4;
        let passes = s.refine_passes + 1;
        let mut solver = Solver::default();
        for pass in 0..passes {
            solver = solver_of(&mut surfaces, epsilon);
            let direct = direct_light(&lights.lights, sky, s);
            report.rays += solver.shoot_direct(&direct, vis, far);
            // A pass before the last only says where to refine: it stops at 5 %.
            let mut convergence = s.convergence;
            if pass + 1 < passes {
                convergence.tolerance = convergence.tolerance.max(0.05);
            }
            let stats = solver.converge(&convergence, vis, |shots| {
                progress(&Progress {
                    pass,
                    passes,
                    shots: *shots,
                    tolerance: s.convergence.tolerance,
                })
            });
            report.shots += stats.shots;
            report.rays += stats.rays;
            if pass + 1 == passes || !refine(&mut surfaces, &solver, s, diag) {
                break;
            }
        }
        State {
            geometry,
            lights,
            surfaces,
            solver,
            far,
        }
    }

    /// Writes what the last [`update`](Self::update) baked: each radiosity entity's mesh
    /// into `meshes` (replacing its last one, so its handle stays), and a [`RadiosityMesh`]
    /// naming it into the entity. Entities that left radiosity lose theirs. Does nothing when
    /// the update reused the solution.
    pub fn install(&mut self, world: &mut World, meshes: &mut Assets<Mesh>) {
        let Some(baked) = self.pending.take() else {
            return;
        };
        let keep: HashSet<Entity> = baked.iter().map(|(e, _)| *e).collect();
        // A handle is this system's only while its entity still names it: the host may have
        // handed the system another world and store (entities and handles are numbered
        // from 0 in each), whose meshes must not be replaced or removed.
        let ours = |world: &World, entity: Entity, handle: Handle<Mesh>| {
            world
                .get::<&RadiosityMesh>(entity)
                .is_ok_and(|m| m.0 == handle)
        };
        for (entity, handle) in std::mem::take(&mut self.installed) {
            if !ours(world, entity, handle) {
                continue;
            }
            if keep.contains(&entity) {
                self.installed.insert(entity, handle);
            } else {
                meshes.remove(handle);
                let _ = world.remove_one::<RadiosityMesh>(entity);
            }
        }
        for (entity, mesh) in baked {
            if !world.contains(entity) {
                continue;
            }
            let handle = match self.installed.get(&entity) {
                Some(h) if meshes.contains(*h) => {
                    meshes.replace(*h, mesh);
                    *h
                }
                _ => meshes.insert(mesh),
            };
            self.installed.insert(entity, handle);
            let _ = world.insert_one(entity, RadiosityMesh(handle));
        }
    }
}

/// What [`gather`] found.
struct Gathered {
    inputs: Vec<SurfaceInput>,
    geometry: GeometryKey,
    lights: LightKey,
}

/// An entity that takes part, as gathered.
struct SurfaceInput {
    entity: Entity,
    /// Its mesh (read from the store only when solving).
    mesh: Handle<Mesh>,
    to_world: Affine3A,
    receives: bool,
    reflectance: Vec3,
    fraction: f32,
    emission: Vec3,
}

/// The surfaces of a frame's list that take part (radiosity entities, and emitters of other
/// passes), what the solution depends on, and the lights.
fn gather(list: &DrawList, assets: &impl RenderAssets, settings: &RadiositySettings) -> Gathered {
    let mut inputs = Vec::new();
    let mut entities = Vec::new();
    let mut emissions = Vec::new();
    for item in list.visible() {
        let Some(mesh_h) = item.mesh.filter(|h| assets.meshes().contains(*h)) else {
            continue;
        };
        let material = item.material;
        let to_world = item.transform.0;
        let radiosity = item.shading == Shading::Radiosity;
        let texture_mean = |slot: Option<radiant_scene::TextureSlot>| {
            slot.and_then(|s| assets.textures().get(s.texture))
                .map_or(Vec3::ONE, |t| Vec3::from_slice(&t.mean()[..3]))
        };
        let emission = material.emission * texture_mean(material.maps.emissive);
        let role = if radiosity {
            2
        } else if emission != Vec3::ZERO {
            1
        } else {
            0
        };
        let base_texture = material
            .maps
            .base_color
            .and_then(|s| Some((s.texture, assets.textures().generation(s.texture)?)));
        entities.push(EntityKey {
            entity: item.entity.to_bits().get(),
            transform: to_world.to_cols_array().map(f32::to_bits),
            mesh: mesh_h,
            generation: assets.meshes().generation(mesh_h).unwrap_or(0),
            role,
            // Neither the emission (shot again, not solved again) nor the lobe (radiosity
            // reflects the diffuse part alone) changes the solution.
            material: Material {
                emission: Vec3::ZERO,
                ..material.with_lobe(Lobe::default())
            },
            texture: base_texture,
            casts: item.casts,
        });
        if role == 0 {
            continue;
        }
        emissions.push((
            item.entity.to_bits().get(),
            emission.to_array().map(f32::to_bits),
        ));
        let fraction = material.diffuse_fraction().unwrap_or(0.0);
        inputs.push(SurfaceInput {
            entity: item.entity,
            mesh: mesh_h,
            to_world,
            receives: radiosity,
            reflectance: if radiosity {
                (material.kd * fraction * texture_mean(material.maps.base_color))
                    .clamp(Vec3::ZERO, Vec3::ONE)
            } else {
                Vec3::ZERO
            },
            fraction,
            emission,
        });
    }
    entities.sort_by_key(|e| e.entity);
    emissions.sort_by_key(|e| e.0);
    inputs.sort_by_key(|s| s.entity.to_bits());
    let geometry = GeometryKey {
        settings: *settings,
        entities,
    };
    let lights = LightKey {
        lights: list.lights.clone(),
        emissions,
        environment_image: list
            .lights
            .environment
            .and_then(|e| assets.textures().generation(e.map)),
    };
    Gathered {
        inputs,
        geometry,
        lights,
    }
}

/// `list` with the surfaces that take part (radiosity entities and emitters) seen as their
/// meshes where the tracers would see an exact sphere: they are meshed, lit and shot from
/// their mesh, which lies inside the sphere, so the sphere would hide each from the light;
/// `None` where no such surface is in the list.
fn meshed_surfaces(list: &DrawList) -> Option<DrawList> {
    let takes_part = |d: &radiant_scene::Drawn| {
        d.shading == Shading::Radiosity || d.material.emission != Vec3::ZERO
    };
    if !list.visible().any(|d| d.sphere.is_some() && takes_part(d)) {
        return None;
    }
    let mut meshed = list.clone();
    for d in meshed.items.iter_mut().filter(|d| takes_part(d)) {
        d.sphere = None;
    }
    Some(meshed)
}

/// The direct light of `lights`, with the environment image `sky` if the scene has one.
fn direct_light<'a>(
    lights: &'a LightSet,
    sky: Option<&'a TracedEnvironment>,
    settings: &RadiositySettings,
) -> DirectLight<'a> {
    DirectLight {
        lights,
        environment: sky.map(|environment| EnvironmentSource {
            environment,
            samples: settings.environment_samples,
        }),
    }
}

/// Triangle `t`'s front: the side its winding faces in the entity's own space (a mirroring
/// transform flips the world winding, not the front), as the path tracer's emitters see it.
fn front_normal(mesh: &SurfaceMesh, t: usize, to_world: &Affine3A) -> Vec3 {
    let n = mesh.normal(t);
    if Mat3::from(to_world.matrix3).determinant() < 0.0 {
        -n
    } else {
        n
    }
}

/// A fresh solver over the surfaces' patches and elements, nothing shot.
fn solver_of(surfaces: &mut [Surface], epsilon: f32) -> Solver {
    let mut solver = Solver::new(epsilon);
    for s in surfaces.iter_mut() {
        s.first_patch = solver.patches.len() as u32;
        for (corners, normal) in &s.patches {
            solver.add_patch(*corners, *normal, s.emission != Vec3::ZERO);
        }
    }
    for s in surfaces.iter_mut() {
        s.first_element = solver.elements.len() as u32;
        for t in 0..s.mesh.triangles.len() {
            let color = if s.mesh.colors.is_empty() {
                Vec3::ONE
            } else {
                s.mesh.triangles[t]
                    .iter()
                    .map(|&i| s.mesh.colors[i as usize].truncate())
                    .sum::<Vec3>()
                    / 3.0
            };
            solver.add_element(Element::new(
                s.first_patch + s.mesh.patch[t],
                s.mesh.corners(t),
                front_normal(&s.mesh, t, &s.to_world),
                (s.reflectance * color).clamp(Vec3::ZERO, Vec3::ONE),
                s.emission,
                s.receives,
            ));
        }
    }
    solver
}

/// Splits the elements whose reflected radiance differs from a neighbour's by more than the
/// contrast. Returns whether any was split.
fn refine(surfaces: &mut [Surface], solver: &Solver, s: &RadiositySettings, diag: f32) -> bool {
    let (mut sum, mut area) = (0.0, 0.0);
    for s in surfaces.iter().filter(|s| s.receives) {
        let sides = shown_sides(s, solver);
        for (e, side) in elements_of(s, solver).iter().zip(sides) {
            sum += luminance(e.reflectance * e.irradiance[side]) * e.area;
            area += e.area;
        }
    }
    if area <= 0.0 || sum <= 0.0 {
        return false;
    }
    let threshold = s.contrast * sum / area;
    let min = s.min_element * diag;
    let mut budget = s.max_elements.saturating_sub(solver.elements.len());
    let mut any = false;
    for surface in surfaces.iter_mut().filter(|x| x.receives) {
        let first = surface.first_element as usize;
        let sides = shown_sides(surface, solver);
        let y = |t: u32| {
            let e = &solver.elements[first + t as usize];
            luminance(e.reflectance * e.irradiance[sides[t as usize]])
        };
        let mut split: Vec<usize> = surface
            .mesh
            .neighbours()
            .into_iter()
            .filter(|&(a, b)| (y(a) - y(b)).abs() > threshold)
            .flat_map(|(a, b)| [a as usize, b as usize])
            .filter(|&t| surface.mesh.longest_edge(t) > min)
            .collect();
        split.sort_unstable();
        split.dedup();
        // Each split adds one to three triangles.
        split.truncate(budget / 3);
        if split.is_empty() {
            continue;
        }
        budget = budget.saturating_sub(split.len() * 3);
        surface.mesh.split_triangles(&split);
        any = true;
    }
    any
}

/// The elements of surface `s`.
fn elements_of<'a>(s: &Surface, solver: &'a Solver) -> &'a [Element] {
    let first = s.first_element as usize;
    &solver.elements[first..first + s.mesh.triangles.len()]
}

/// The side of each element of `s` that is shown: per smooth piece of the surface (elements
/// joined by edges, which creases split), the side that received more light. A vertex has
/// one colour, so a thin surface lit from both sides shows its brighter side from both; a
/// box whose faces are wound some in and some out shows each face's outside.
fn shown_sides(s: &Surface, solver: &Solver) -> Vec<usize> {
    let elements = elements_of(s, solver);
    let mut parent: Vec<u32> = (0..elements.len() as u32).collect();
    fn root(parent: &mut [u32], mut i: u32) -> u32 {
        while parent[i as usize] != i {
            parent[i as usize] = parent[parent[i as usize] as usize];
            i = parent[i as usize];
        }
        i
    }
    for (a, b) in s.mesh.neighbours() {
        let (ra, rb) = (root(&mut parent, a), root(&mut parent, b));
        parent[ra as usize] = rb;
    }
    let mut received = vec![[0.0f32; 2]; elements.len()];
    for (i, e) in elements.iter().enumerate() {
        let r = root(&mut parent, i as u32) as usize;
        for side in [FRONT, BACK] {
            received[r][side] += luminance(e.irradiance[side]) * e.area;
        }
    }
    (0..elements.len() as u32)
        .map(|i| {
            let r = received[root(&mut parent, i) as usize];
            if r[BACK] > r[FRONT] { BACK } else { FRONT }
        })
        .collect()
}

/// Each radiosity surface's mesh, with its vertices' irradiance / π (the area-weighted mean
/// of the elements around each, plus the ambient term) in the vertex colours.
fn bake(state: &State) -> Vec<(Entity, Mesh)> {
    let ambient = state.solver.ambient();
    state
        .surfaces
        .iter()
        .filter(|s| s.receives)
        .map(|s| {
            let n = s.mesh.local.len();
            let (mut sum, mut weight) = (vec![Vec3::ZERO; n], vec![0.0f32; n]);
            let sides = shown_sides(s, &state.solver);
            for (t, tri) in s.mesh.triangles.iter().enumerate() {
                let e = &state.solver.elements[s.first_element as usize + t];
                for &v in tri {
                    sum[v as usize] += e.irradiance[sides[t]] * e.area;
                    weight[v as usize] += e.area;
                }
            }
            let colors = (0..n)
                .map(|v| {
                    let h = if weight[v] > 0.0 {
                        sum[v] / weight[v]
                    } else {
                        Vec3::ZERO
                    } + ambient;
                    let own = s.mesh.colors.get(v).copied().unwrap_or(Vec4::ONE);
                    (h.max(Vec3::ZERO) * own.truncate() * s.fraction).extend(own.w)
                })
                .collect();
            (s.entity, s.mesh.to_mesh(colors))
        })
        .collect()
}

#[cfg(test)]
mod tests;
