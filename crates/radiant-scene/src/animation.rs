//! Animation clips (glTF 2.0 animations) and the systems that play them.
//!
//! A clip is a list of [`Channel`]s, each driving one property (translation, rotation, scale
//! or morph weights) of one glTF node through keyframes, with one of the specification's
//! three [`Interpolation`]s:
//!
//! - **STEP**: the value of the last key at or before `t`;
//! - **LINEAR**: `mix(vₖ, vₖ₊₁, s)` with `s = (t − tₖ)/(tₖ₊₁ − tₖ)`; rotations by slerp on the
//!   shortest arc;
//! - **CUBICSPLINE**: each key holds an in-tangent `aₖ`, a value `vₖ` and an out-tangent `bₖ`,
//!   and `p(s) = (2s³ − 3s² + 1)vₖ + (s³ − 2s² + s)·Δ·bₖ + (−2s³ + 3s²)vₖ₊₁ + (s³ − s²)·Δ·aₖ₊₁`
//!   with `Δ = tₖ₊₁ − tₖ` (the Hermite form scaled by the key interval); rotations are
//!   normalised after.
//!
//! Before the first key a channel holds the first value, after the last the last one.
//!
//! ## Playing
//!
//! A model with animations carries its clips ([`AnimationClips`]) and the map from its glTF
//! nodes to their entities ([`AnimationTargets`]) on its root; an [`AnimationPlayer`] there
//! says which clip plays, where and how fast. The systems run in this order, before the
//! renderer's [`propagate_transforms`](crate::propagate_transforms):
//!
//! 1. [`advance_animations`]: every player moves on by `dt × speed` (wrapping or holding at
//!    the end, and finishing a crossfade);
//! 2. [`sample_animations`]: each player's clip (mixed with the clip it fades from) is
//!    sampled into its nodes' [`Transform`]s and [`MorphWeights`].
//!
//! [`animate`] runs both. Animated nodes are ordinary entities: a property no playing clip
//! drives keeps whatever the application sets.
//!
//! ```
//! use glam::Vec3;
//! use radiant_scene::animation::{Channel, Interpolation, Property};
//!
//! // A node that moves from x = 0 to x = 2 over two seconds.
//! let ch = Channel::new(0, Property::Translation, Interpolation::Linear,
//!     vec![0.0, 2.0], vec![0.0, 0.0, 0.0, 2.0, 0.0, 0.0]).unwrap();
//! let mut v = [0.0; 3];
//! ch.sample(0.5, &mut v);
//! assert_eq!(Vec3::from(v), Vec3::new(0.5, 0.0, 0.0));
//! ```

use std::sync::Arc;

use glam::{Quat, Vec3};
use hecs::{Entity, World};
use thiserror::Error;

use crate::Transform;

/// How a channel's value between two keys is found (glTF's `sampler.interpolation`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Interpolation {
    /// The earlier key's value, held until the next key.
    Step,
    /// Linear between keys; slerp on the shortest arc for rotations.
    Linear,
    /// Cubic Hermite spline with a tangent on each side of every key.
    CubicSpline,
}

impl Interpolation {
    /// The name glTF gives it.
    pub fn name(self) -> &'static str {
        match self {
            Interpolation::Step => "STEP",
            Interpolation::Linear => "LINEAR",
            Interpolation::CubicSpline => "CUBICSPLINE",
        }
    }
}

/// The node property a channel drives (glTF's `target.path`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Property {
    /// `Transform::translation` (3 numbers).
    Translation,
    /// `Transform::rotation`, a unit quaternion `x, y, z, w` (4 numbers).
    Rotation,
    /// `Transform::scale` (3 numbers).
    Scale,
    /// The node's morph-target weights ([`MorphWeights`]), one number per target.
    Weights,
}

impl Property {
    /// The name glTF gives it.
    pub fn name(self) -> &'static str {
        match self {
            Property::Translation => "translation",
            Property::Rotation => "rotation",
            Property::Scale => "scale",
            Property::Weights => "weights",
        }
    }
}

/// Why a channel's keyframes are not usable. The loader names the file and the channel.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum AnimationError {
    /// A channel has no keys.
    #[error("the sampler has no keyframes")]
    NoKeys,
    /// A key time is NaN or infinite.
    #[error("key {key}'s time is not finite ({time})")]
    TimeNotFinite {
        /// The key's index.
        key: usize,
        /// Its time.
        time: f32,
    },
    /// Key times do not increase.
    #[error("key {key}'s time {time} s does not follow key {}'s {previous} s (times must increase)", key - 1)]
    KeysOutOfOrder {
        /// The key's index.
        key: usize,
        /// Its time.
        time: f32,
        /// The time of the key before it.
        previous: f32,
    },
    /// The sampler's output does not hold one value (three for CUBICSPLINE) per key.
    #[error(
        "the sampler has {keys} key times but {values} output numbers (expected {expected}: {per_key} per key)"
    )]
    CountMismatch {
        /// Key times.
        keys: usize,
        /// Output numbers.
        values: usize,
        /// The output numbers expected.
        expected: usize,
        /// Output numbers per key.
        per_key: usize,
    },
    /// An output number is NaN or infinite.
    #[error("output number {index} is not finite ({value})")]
    ValueNotFinite {
        /// Its index.
        index: usize,
        /// Its value.
        value: f32,
    },
    /// A rotation key is not a usable quaternion (zero length).
    #[error("rotation key {key} has zero length")]
    ZeroRotation {
        /// The key's index (of the values, counting tangents for CUBICSPLINE).
        key: usize,
    },
    /// A weights channel has no targets to weigh.
    #[error("a weights channel needs at least one morph target")]
    NoWeights,
}

/// One animated property of one node: keyframe times and values. See the
/// [module docs](self).
#[derive(Clone, Debug, PartialEq)]
pub struct Channel {
    /// The target node's index in the glTF file's `nodes` array
    /// ([`GltfNode`](crate::GltfNode)).
    pub node: u32,
    /// The property it drives.
    pub property: Property,
    /// How values between keys are found.
    pub interpolation: Interpolation,
    times: Vec<f32>,
    /// `width` numbers per element; CUBICSPLINE has three elements per key (in-tangent,
    /// value, out-tangent).
    values: Vec<f32>,
    width: usize,
}

impl Channel {
    /// A channel from its key times and output numbers (flattened, as glTF stores them: three
    /// per translation or scale, four per rotation, one per morph target for weights, and for
    /// CUBICSPLINE three such elements per key), checked: times finite and increasing, one
    /// output per key, every number finite, no zero-length rotation. The number of weights is
    /// the outputs per key.
    pub fn new(
        node: u32,
        property: Property,
        interpolation: Interpolation,
        times: Vec<f32>,
        values: Vec<f32>,
    ) -> Result<Self, AnimationError> {
        if times.is_empty() {
            return Err(AnimationError::NoKeys);
        }
        for (key, &time) in times.iter().enumerate() {
            if !time.is_finite() {
                return Err(AnimationError::TimeNotFinite { key, time });
            }
            if key > 0 && time <= times[key - 1] {
                return Err(AnimationError::KeysOutOfOrder {
                    key,
                    time,
                    previous: times[key - 1],
                });
            }
        }
        let elements = match interpolation {
            Interpolation::CubicSpline => 3,
            Interpolation::Step | Interpolation::Linear => 1,
        };
        let width = match property {
            Property::Translation | Property::Scale => 3,
            Property::Rotation => 4,
            Property::Weights => {
                let per_key = values.len() / (times.len() * elements);
                if per_key == 0 {
                    return Err(AnimationError::NoWeights);
                }
                per_key
            }
        };
        let expected = times.len() * elements * width;
        if values.len() != expected {
            return Err(AnimationError::CountMismatch {
                keys: times.len(),
                values: values.len(),
                expected,
                per_key: elements * width,
            });
        }
        if let Some((index, &value)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(AnimationError::ValueNotFinite { index, value });
        }
        if property == Property::Rotation {
            // Tangents may be zero; values may not.
            for key in 0..times.len() {
                let at = (key * elements + elements / 2) * 4;
                if Quat::from_slice(&values[at..at + 4]).length_squared() == 0.0 {
                    return Err(AnimationError::ZeroRotation { key });
                }
            }
        }
        Ok(Self {
            node,
            property,
            interpolation,
            times,
            values,
            width,
        })
    }

    /// The key times, in seconds.
    pub fn times(&self) -> &[f32] {
        &self.times
    }

    /// Numbers per value: 3, 4, or the number of morph targets.
    pub fn width(&self) -> usize {
        self.width
    }

    /// The time of the last key.
    pub fn end(&self) -> f32 {
        self.times[self.times.len() - 1]
    }

    /// Element `e` of key `k` (for CUBICSPLINE `e` 0 is the in-tangent, 1 the value, 2 the
    /// out-tangent; otherwise `e` is 0).
    fn element(&self, k: usize, e: usize) -> &[f32] {
        let per_key = match self.interpolation {
            Interpolation::CubicSpline => 3,
            Interpolation::Step | Interpolation::Linear => 1,
        };
        let at = (k * per_key + e) * self.width;
        &self.values[at..at + self.width]
    }

    /// The value of key `k`.
    fn value(&self, k: usize) -> &[f32] {
        match self.interpolation {
            Interpolation::CubicSpline => self.element(k, 1),
            Interpolation::Step | Interpolation::Linear => self.element(k, 0),
        }
    }

    /// The channel's value at time `t` (seconds), into `out` (`width` numbers; a rotation
    /// `x, y, z, w`, unit).
    pub fn sample(&self, t: f32, out: &mut [f32]) {
        let out = &mut out[..self.width];
        let n = self.times.len();
        // The last key at or before t, clamped to the ends.
        let k = self.times.partition_point(|&k| k <= t);
        if k == 0 || n == 1 {
            out.copy_from_slice(self.value(0));
            return self.finish(out);
        }
        if k >= n {
            out.copy_from_slice(self.value(n - 1));
            return self.finish(out);
        }
        let k = k - 1;
        let (t0, t1) = (self.times[k], self.times[k + 1]);
        let dt = t1 - t0;
        let s = ((t - t0) / dt).clamp(0.0, 1.0);
        match self.interpolation {
            Interpolation::Step => out.copy_from_slice(self.value(k)),
            Interpolation::Linear if self.property == Property::Rotation => {
                let a = Quat::from_slice(self.value(k)).normalize();
                let b = Quat::from_slice(self.value(k + 1)).normalize();
                slerp(a, b, s).write_to_slice(out);
            }
            Interpolation::Linear => {
                let (a, b) = (self.value(k), self.value(k + 1));
                for i in 0..self.width {
                    out[i] = a[i] + (b[i] - a[i]) * s;
                }
            }
            Interpolation::CubicSpline => {
                let (v0, b0) = (self.element(k, 1), self.element(k, 2));
                let (a1, v1) = (self.element(k + 1, 0), self.element(k + 1, 1));
                let (s2, s3) = (s * s, s * s * s);
                let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
                let h10 = s3 - 2.0 * s2 + s;
                let h01 = -2.0 * s3 + 3.0 * s2;
                let h11 = s3 - s2;
                for i in 0..self.width {
                    out[i] = h00 * v0[i] + h10 * dt * b0[i] + h01 * v1[i] + h11 * dt * a1[i];
                }
            }
        }
        self.finish(out);
    }

    /// A rotation is made unit (a spline's, or a key the file did not normalise).
    fn finish(&self, out: &mut [f32]) {
        if self.property == Property::Rotation {
            let q = Quat::from_slice(out);
            let q = if q.length_squared() > 0.0 {
                q.normalize()
            } else {
                Quat::IDENTITY
            };
            q.write_to_slice(out);
        }
    }
}

/// Slerp on the shortest arc: `b` is negated when it is the long way round; nlerp where the
/// two are so close that the sine would lose its precision.
pub fn slerp(a: Quat, b: Quat, s: f32) -> Quat {
    let mut b = b;
    let mut d = a.dot(b);
    if d < 0.0 {
        b = -b;
        d = -d;
    }
    if d > 0.9995 {
        return (a + (b - a) * s).normalize();
    }
    let theta = d.min(1.0).acos();
    let sin = theta.sin();
    let wa = ((1.0 - s) * theta).sin() / sin;
    let wb = (s * theta).sin() / sin;
    (a * wa + b * wb).normalize()
}

/// One glTF animation: channels that play together.
#[derive(Clone, Debug, PartialEq)]
pub struct AnimationClip {
    /// Its name in the file.
    pub name: Option<String>,
    /// Its channels.
    pub channels: Vec<Channel>,
}

impl AnimationClip {
    /// The time of its last key, in seconds (0 for a clip without channels).
    pub fn duration(&self) -> f32 {
        self.channels.iter().map(Channel::end).fold(0.0, f32::max)
    }
}

/// On a model's root: the model's clips, shared by every instance of the file.
#[derive(Clone, Debug, PartialEq)]
pub struct AnimationClips(pub Arc<[AnimationClip]>);

impl AnimationClips {
    /// The index of the clip named `name`, or of the clip `name` parses to as an index.
    pub fn find(&self, name: &str) -> Option<usize> {
        self.0
            .iter()
            .position(|c| c.name.as_deref() == Some(name))
            .or_else(|| name.parse::<usize>().ok().filter(|&i| i < self.0.len()))
    }
}

/// On a model's root: the entity of each glTF node (by its index in the file's `nodes`
/// array; `None` for a node outside the spawned scene) and its transform as the file gives it,
/// which a crossfade falls back to for a property only one of its clips drives.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct AnimationTargets(pub Vec<Option<(Entity, Transform)>>);

/// On a node with morph targets: their weights, as the mesh or node gives them and as a
/// weights channel drives them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MorphWeights(pub Vec<f32>);

/// A crossfade in progress: the clip faded from, still advancing, and how far the fade is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Crossfade {
    /// The clip faded from.
    pub from: usize,
    /// Its time.
    pub from_time: f32,
    /// The fade's length, in seconds.
    pub duration: f32,
    /// How long it has run.
    pub elapsed: f32,
}

impl Crossfade {
    /// The weight of the clip faded to, from 0 to 1.
    pub fn weight(&self) -> f32 {
        if self.duration <= 0.0 {
            1.0
        } else {
            (self.elapsed / self.duration).clamp(0.0, 1.0)
        }
    }
}

/// On a model's root: which of its [`AnimationClips`] plays, at what time and speed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AnimationPlayer {
    /// The clip's index.
    pub clip: usize,
    /// The time in the clip, in seconds.
    pub time: f32,
    /// How fast time runs (1 is real time; negative plays backwards).
    pub speed: f32,
    /// Whether the clip starts again after its end (else it holds its last pose).
    pub looping: bool,
    /// Whether time stands still.
    pub paused: bool,
    /// A crossfade from another clip, while it runs.
    pub fade: Option<Crossfade>,
}

impl AnimationPlayer {
    /// Plays clip `clip` from its start, looping, at real time.
    pub fn new(clip: usize) -> Self {
        Self {
            clip,
            time: 0.0,
            speed: 1.0,
            looping: true,
            paused: false,
            fade: None,
        }
    }

    /// Switches to clip `clip` at its start, at once.
    pub fn play(&mut self, clip: usize) {
        self.clip = clip;
        self.time = 0.0;
        self.fade = None;
    }

    /// Fades from the clip playing now (which keeps advancing) to `clip`, from its start,
    /// over `duration` seconds.
    pub fn crossfade_to(&mut self, clip: usize, duration: f32) {
        self.fade = Some(Crossfade {
            from: self.clip,
            from_time: self.time,
            duration: duration.max(0.0),
            elapsed: 0.0,
        });
        self.clip = clip;
        self.time = 0.0;
    }

    /// Moves the clip's time to `time` seconds.
    pub fn seek(&mut self, time: f32) {
        self.time = time;
    }

    /// Moves time on by `dt` seconds (times the speed), wrapping into the clip or holding at
    /// its ends, and ends a crossfade that has run its length.
    pub fn advance(&mut self, dt: f32, clips: &[AnimationClip]) {
        if self.paused || !dt.is_finite() {
            return;
        }
        let step = dt * self.speed;
        let duration = |c: usize| clips.get(c).map_or(0.0, AnimationClip::duration);
        self.time = wrap(self.time + step, duration(self.clip), self.looping);
        if let Some(f) = &mut self.fade {
            f.from_time = wrap(f.from_time + step, duration(f.from), self.looping);
            f.elapsed += dt.abs();
            if f.elapsed >= f.duration {
                self.fade = None;
            }
        }
    }
}

/// `t` brought into `[0, duration]`: wrapped when looping, clamped otherwise.
fn wrap(t: f32, duration: f32, looping: bool) -> f32 {
    if duration <= 0.0 || !t.is_finite() {
        return 0.0;
    }
    if looping {
        t.rem_euclid(duration)
    } else {
        t.clamp(0.0, duration)
    }
}

/// Moves every [`AnimationPlayer`] on by `dt` seconds (see [`AnimationPlayer::advance`]).
pub fn advance_animations(world: &mut World, dt: f32) {
    for (player, clips) in world.query_mut::<(&mut AnimationPlayer, &AnimationClips)>() {
        player.advance(dt, &clips.0);
    }
}

/// One node's sampled properties: `None` where no channel of the clip drives it.
#[derive(Clone, Debug, Default, PartialEq)]
struct Pose {
    translation: Option<Vec3>,
    rotation: Option<Quat>,
    scale: Option<Vec3>,
    weights: Option<Vec<f32>>,
}

/// Clip `clip` at time `t`, one [`Pose`] per node index.
fn sample_clip(clip: &AnimationClip, t: f32, nodes: usize) -> Vec<Pose> {
    let mut poses = vec![Pose::default(); nodes];
    let mut buf = Vec::new();
    for ch in &clip.channels {
        let Some(pose) = poses.get_mut(ch.node as usize) else {
            continue;
        };
        buf.resize(ch.width(), 0.0);
        ch.sample(t, &mut buf);
        match ch.property {
            Property::Translation => pose.translation = Some(Vec3::from_slice(&buf)),
            Property::Rotation => pose.rotation = Some(Quat::from_slice(&buf)),
            Property::Scale => pose.scale = Some(Vec3::from_slice(&buf)),
            Property::Weights => pose.weights = Some(buf.clone()),
        }
    }
    poses
}

/// Samples every player's clip into its nodes' [`Transform`]s and [`MorphWeights`]: a
/// property the clip drives is set; one it does not keeps its value. During a crossfade both
/// clips are sampled and mixed by the fade's weight (translations, scales and weights
/// linearly, rotations by slerp), a property only one of them drives being mixed with the
/// node's transform in the file.
pub fn sample_animations(world: &mut World) {
    let players: Vec<(AnimationPlayer, AnimationClips, AnimationTargets)> = world
        .query::<(&AnimationPlayer, &AnimationClips, &AnimationTargets)>()
        .iter()
        .map(|(p, c, t)| (*p, c.clone(), t.clone()))
        .collect();
    for (player, clips, targets) in players {
        let Some(clip) = clips.0.get(player.clip) else {
            continue;
        };
        let nodes = targets.0.len();
        let to = sample_clip(clip, player.time, nodes);
        let from = player.fade.and_then(|f| {
            let c = clips.0.get(f.from)?;
            Some((sample_clip(c, f.from_time, nodes), f.weight()))
        });
        for (i, target) in targets.0.iter().enumerate() {
            let Some((entity, rest)) = *target else {
                continue;
            };
            let pose = match &from {
                None => to[i].clone(),
                Some((from, w)) => mix(&from[i], &to[i], *w, &rest),
            };
            apply(world, entity, pose);
        }
    }
}

/// `from` and `to` mixed by `w` (0 is `from`), a property only one drives being mixed with
/// `rest`.
fn mix(from: &Pose, to: &Pose, w: f32, rest: &Transform) -> Pose {
    fn either<T: Copy>(a: Option<T>, b: Option<T>, rest: T, f: impl Fn(T, T) -> T) -> Option<T> {
        match (a, b) {
            (None, None) => None,
            (a, b) => Some(f(a.unwrap_or(rest), b.unwrap_or(rest))),
        }
    }
    let weights = match (&from.weights, &to.weights) {
        (Some(a), Some(b)) if a.len() == b.len() => Some(
            a.iter()
                .zip(b)
                .map(|(a, b)| a + (b - a) * w)
                .collect::<Vec<_>>(),
        ),
        (_, Some(b)) => Some(b.clone()),
        (a, None) => a.clone(),
    };
    Pose {
        translation: either(
            from.translation,
            to.translation,
            rest.translation,
            |a, b| a.lerp(b, w),
        ),
        rotation: either(from.rotation, to.rotation, rest.rotation, |a, b| {
            slerp(a, b, w)
        }),
        scale: either(from.scale, to.scale, rest.scale, |a, b| a.lerp(b, w)),
        weights,
    }
}

/// Writes a pose's driven properties onto `entity`.
fn apply(world: &mut World, entity: Entity, pose: Pose) {
    if let Ok(mut t) = world.get::<&mut Transform>(entity) {
        if let Some(v) = pose.translation {
            t.translation = v;
        }
        if let Some(q) = pose.rotation {
            t.rotation = q;
        }
        if let Some(s) = pose.scale {
            t.scale = s;
        }
    }
    if let Some(w) = pose.weights {
        let _ = world.insert_one(entity, MorphWeights(w));
    }
}

/// [`advance_animations`] then [`sample_animations`]: the animation systems of one frame.
pub fn animate(world: &mut World, dt: f32) {
    advance_animations(world, dt);
    sample_animations(world);
}

/// Gives every model root with clips and no player a looping [`AnimationPlayer`] of its first
/// clip, and returns how many clips the world's models have in all: what a viewer does so that
/// a model moves.
pub fn play_all(world: &mut World) -> usize {
    let idle: Vec<Entity> = world
        .query::<(Entity, &AnimationClips, Option<&AnimationPlayer>)>()
        .iter()
        .filter(|(_, c, p)| p.is_none() && !c.0.is_empty())
        .map(|(e, _, _)| e)
        .collect();
    for e in idle {
        let _ = world.insert_one(e, AnimationPlayer::new(0));
    }
    world
        .query::<&AnimationClips>()
        .iter()
        .map(|c| c.0.len())
        .sum()
}

/// A clip asked for by name or index that a model does not have.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
#[error("no animation {asked:?}; the model has {}", if .names.is_empty() { "none".to_string() } else { .names.join(", ") })]
pub struct NoSuchClip {
    /// What was asked for.
    pub asked: String,
    /// The clips there are, as `index "name"`.
    pub names: Vec<String>,
}

/// Poses every model root that has clips at `time` seconds of clip `clip` (a name or an
/// index; the first clip by default), with a paused player, and samples the pose: a still of
/// the animation. The time is wrapped into the clip, as a looping player would play it.
/// Returns how many roots were posed.
pub fn pose_at(world: &mut World, clip: Option<&str>, time: f32) -> Result<usize, NoSuchClip> {
    let roots: Vec<(Entity, AnimationClips)> = world
        .query::<(Entity, &AnimationClips)>()
        .iter()
        .map(|(e, c)| (e, c.clone()))
        .collect();
    for (root, clips) in &roots {
        let index = match clip {
            None => 0,
            Some(name) => clips.find(name).ok_or_else(|| NoSuchClip {
                asked: name.to_string(),
                names: clips
                    .0
                    .iter()
                    .enumerate()
                    .map(|(i, c)| match &c.name {
                        Some(n) => format!("{i} {n:?}"),
                        None => i.to_string(),
                    })
                    .collect(),
            })?,
        };
        let mut player = AnimationPlayer::new(index);
        player.seek(wrap(time, clips.0[index].duration(), true));
        player.paused = true;
        let _ = world.insert_one(*root, player);
    }
    sample_animations(world);
    Ok(roots.len())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ch(prop: Property, interp: Interpolation, times: &[f32], values: &[f32]) -> Channel {
        Channel::new(0, prop, interp, times.to_vec(), values.to_vec()).unwrap()
    }

    fn at(c: &Channel, t: f32) -> Vec<f32> {
        let mut v = vec![0.0; c.width()];
        c.sample(t, &mut v);
        v
    }

    #[test]
    fn step_holds_the_earlier_key_and_the_ends_clamp() {
        let c = ch(
            Property::Translation,
            Interpolation::Step,
            &[1.0, 2.0],
            &[1.0, 0.0, 0.0, 5.0, 0.0, 0.0],
        );
        assert_eq!(at(&c, 0.0)[0], 1.0, "before the first key");
        assert_eq!(at(&c, 1.99)[0], 1.0);
        assert_eq!(at(&c, 2.0)[0], 5.0, "at a key, that key");
        assert_eq!(at(&c, 9.0)[0], 5.0, "after the last key");
    }

    #[test]
    fn linear_rotation_takes_the_shortest_arc() {
        // 170° about y, then −170° written as a quaternion on the far side: the short way is
        // through 180°, 20° in all, not 340° back through 0°.
        let a = Quat::from_rotation_y(170f32.to_radians());
        let b = -Quat::from_rotation_y(-170f32.to_radians());
        let mut v = a.to_array().to_vec();
        v.extend(b.to_array());
        let c = ch(Property::Rotation, Interpolation::Linear, &[0.0, 1.0], &v);
        let q = Quat::from_slice(&at(&c, 0.5));
        let want = Quat::from_rotation_y(180f32.to_radians());
        assert!(q.dot(want).abs() > 1.0 - 1e-6, "{q} against {want}");
        assert!((q.length() - 1.0).abs() < 1e-6);
    }

    #[test]
    fn cubic_spline_is_the_hermite_form_scaled_by_the_interval() {
        // Keys at t = 1 and t = 3 (Δ = 2), values 0 and 1, out-tangent 0.5 at the first,
        // in-tangent −1 at the second: p(s) by the formula, in f64.
        let values = [
            9.0, 9.0, 9.0, 0.0, 0.0, 0.0, 0.5, 0.0, 0.0, // key 0: a (unused), v, b
            -1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 9.0, 9.0, 9.0, // key 1: a, v, b (unused)
        ];
        let c = ch(
            Property::Translation,
            Interpolation::CubicSpline,
            &[1.0, 3.0],
            &values,
        );
        let (b0, a1) = (0.5f64, -1.0f64);
        for t in [1.0f32, 1.5, 2.0, 2.7, 3.0] {
            let s = ((t - 1.0) / 2.0) as f64;
            let want = (s.powi(3) - 2.0 * s * s + s) * 2.0 * b0
                + (-2.0 * s.powi(3) + 3.0 * s * s) * 1.0
                + (s.powi(3) - s * s) * 2.0 * a1;
            let got = at(&c, t)[0] as f64;
            assert!((got - want).abs() < 1e-6, "t {t}: {got} against {want}");
        }
    }

    #[test]
    fn bad_keys_are_refused_with_their_cause() {
        let new = |times: &[f32], values: &[f32]| {
            Channel::new(
                0,
                Property::Translation,
                Interpolation::Linear,
                times.to_vec(),
                values.to_vec(),
            )
        };
        assert_eq!(new(&[], &[]), Err(AnimationError::NoKeys));
        assert!(matches!(
            new(&[0.0, 0.0], &[0.0; 6]),
            Err(AnimationError::KeysOutOfOrder { key: 1, .. })
        ));
        assert!(matches!(
            new(&[0.0, f32::NAN], &[0.0; 6]),
            Err(AnimationError::TimeNotFinite { key: 1, .. })
        ));
        assert!(matches!(
            new(&[0.0, 1.0], &[0.0; 5]),
            Err(AnimationError::CountMismatch { expected: 6, .. })
        ));
        assert!(matches!(
            new(&[0.0, 1.0], &[0.0, 0.0, f32::INFINITY, 0.0, 0.0, 0.0]),
            Err(AnimationError::ValueNotFinite { index: 2, .. })
        ));
        assert!(matches!(
            Channel::new(
                0,
                Property::Rotation,
                Interpolation::Step,
                vec![0.0],
                vec![0.0; 4]
            ),
            Err(AnimationError::ZeroRotation { key: 0 })
        ));
        let msg = new(&[0.0, 2.0, 1.0], &[0.0; 9]).unwrap_err().to_string();
        assert_eq!(
            msg,
            "key 2's time 1 s does not follow key 1's 2 s (times must increase)"
        );
    }

    #[test]
    fn players_wrap_hold_and_crossfade() {
        let clip = |end: f32| AnimationClip {
            name: None,
            channels: vec![ch(
                Property::Translation,
                Interpolation::Linear,
                &[0.0, end],
                &[0.0, 0.0, 0.0, end, 0.0, 0.0],
            )],
        };
        let clips = [clip(2.0), clip(4.0)];
        let mut p = AnimationPlayer::new(0);
        p.advance(2.5, &clips);
        assert!((p.time - 0.5).abs() < 1e-6, "looping wraps: {}", p.time);
        p.looping = false;
        p.advance(10.0, &clips);
        assert_eq!(p.time, 2.0, "holds at the end");
        p.paused = true;
        p.advance(1.0, &clips);
        assert_eq!(p.time, 2.0, "paused");
        p.paused = false;
        p.crossfade_to(1, 1.0);
        p.advance(0.25, &clips);
        assert_eq!(p.fade.map(|f| f.weight()), Some(0.25));
        p.advance(1.0, &clips);
        assert_eq!(p.fade, None, "the fade ends");
        assert_eq!(p.clip, 1);
    }

    #[test]
    fn sampling_sets_what_the_clip_drives_and_mixes_a_crossfade() {
        let mut world = World::new();
        let node = world.spawn((Transform::from_translation(Vec3::new(0.0, 7.0, 0.0)),));
        let clip = |x: f32| AnimationClip {
            name: Some(format!("x{x}")),
            channels: vec![ch(
                Property::Translation,
                Interpolation::Step,
                &[0.0],
                &[x, 0.0, 0.0],
            )],
        };
        let clips = AnimationClips(Arc::from(vec![clip(1.0), clip(3.0)]));
        assert_eq!(clips.find("x3"), Some(1));
        assert_eq!(clips.find("0"), Some(0));
        assert_eq!(clips.find("x9"), None);
        let targets = AnimationTargets(vec![Some((node, Transform::IDENTITY))]);
        let mut player = AnimationPlayer::new(0);
        let root = world.spawn((player, clips, targets));
        sample_animations(&mut world);
        let t = *world.get::<&Transform>(node).unwrap();
        assert_eq!(t.translation, Vec3::new(1.0, 0.0, 0.0), "the clip's value");
        player.crossfade_to(1, 2.0);
        player.fade.as_mut().unwrap().elapsed = 0.5;
        *world.get::<&mut AnimationPlayer>(root).unwrap() = player;
        sample_animations(&mut world);
        let t = *world.get::<&Transform>(node).unwrap();
        assert!(
            (t.translation.x - 1.5).abs() < 1e-6,
            "a quarter of the way: {t:?}"
        );
    }
}
