//! glTF animations imported into [`AnimationClip`]s.
//!
//! Each `animations[i]` becomes a clip, each of its channels a [`Channel`] keyed by the target
//! node's index in the file. Key times must be SCALAR floats; translations and scales VEC3
//! floats; rotations VEC4 floats or normalised integers; weights SCALAR floats or normalised
//! integers (the specification's accessor types). A channel whose data breaks these rules, or
//! whose keys [`Channel::new`] refuses (out of order, counts that do not match, NaN), fails the
//! load with the file and the channel named: the file is not valid glTF, a pose sampled from
//! it would be wrong, and a bad save of a watched file keeps the last good model. A channel
//! whose accessors have no buffer view (zeros by the specification: no keyframes to play) is
//! skipped with a warning.

use gltf::accessor::{DataType, Dimensions};
use gltf::animation::{Interpolation as GltfInterpolation, Property as GltfProperty};
use radiant_scene::animation::{AnimationClip, Channel, Interpolation, Property};

use crate::gltf::{GltfError, GltfFile, describe, read_floats, read_scalars};

impl GltfFile {
    /// The file's animations, in file order; what was skipped is noted in `warnings`.
    pub fn read_animations(
        &self,
        warnings: &mut Vec<String>,
    ) -> Result<Vec<AnimationClip>, GltfError> {
        let mut clips = Vec::new();
        for anim in self.document.animations() {
            let mut channels = Vec::new();
            for (j, ch) in anim.channels().enumerate() {
                let jp = format!("animations[{}].channels[{j}]", anim.index());
                let json = &self.document.as_json().animations[anim.index()].channels[j];
                if json.target.node.value() >= self.document.as_json().nodes.len() {
                    return Err(self.err(jp.to_string(), "its target node does not exist"));
                }
                let samplers = &self.document.as_json().animations[anim.index()].samplers;
                let Some(sampler) = samplers.get(json.sampler.value()) else {
                    return Err(self.err(jp.to_string(), "its sampler does not exist"));
                };
                let accessors = self.document.as_json().accessors.len();
                if sampler.input.value() >= accessors || sampler.output.value() >= accessors {
                    return Err(self.err(jp.to_string(), "its sampler's accessor does not exist"));
                }
                if let Some(ch) = self.read_channel(&ch, &jp, warnings)? {
                    channels.push(ch);
                }
            }
            clips.push(AnimationClip {
                name: anim.name().map(str::to_string),
                channels,
            });
        }
        Ok(clips)
    }

    /// One channel; `None` (with a warning) for one whose sampler has no data at all.
    fn read_channel(
        &self,
        ch: &gltf::animation::Channel<'_>,
        jp: &str,
        warnings: &mut Vec<String>,
    ) -> Result<Option<Channel>, GltfError> {
        use gltf::json::validation::Checked;
        let sampler = ch.sampler();
        let input = sampler.input();
        let output = sampler.output();
        // Read from the JSON: the `gltf` crate's accessors for these panic on a value glTF
        // does not define.
        let json_channel =
            &self.document.as_json().animations[ch.animation().index()].channels[ch.index()];
        let property = match json_channel.target.path {
            Checked::Valid(GltfProperty::Translation) => Property::Translation,
            Checked::Valid(GltfProperty::Rotation) => Property::Rotation,
            Checked::Valid(GltfProperty::Scale) => Property::Scale,
            Checked::Valid(GltfProperty::MorphTargetWeights) => Property::Weights,
            Checked::Invalid => {
                return Err(self.err(
                    jp.to_string(),
                    "its target path is not translation, rotation, scale or weights",
                ));
            }
        };
        let json_sampler = &self.document.as_json().animations[ch.animation().index()].samplers
            [json_channel.sampler.value()];
        let interpolation = match json_sampler.interpolation {
            Checked::Valid(GltfInterpolation::Step) => Interpolation::Step,
            Checked::Valid(GltfInterpolation::Linear) => Interpolation::Linear,
            Checked::Valid(GltfInterpolation::CubicSpline) => Interpolation::CubicSpline,
            Checked::Invalid => {
                return Err(self.err(
                    jp.to_string(),
                    "its sampler's interpolation is not STEP, LINEAR or CUBICSPLINE",
                ));
            }
        };
        // An accessor without a buffer view holds zeros, which are no keyframes (all at 0 s):
        // valid glTF, for a file that only declares the animation.
        let viewless = |a: &gltf::Accessor<'_>| a.view().is_none() && a.sparse().is_none();
        if viewless(&input) || viewless(&output) {
            warnings.push(format!(
                "{jp}: its sampler's accessors have no data (no buffer view); the channel is skipped"
            ));
            return Ok(None);
        }
        self.check_accessor(&input, jp)?;
        self.check_accessor(&output, jp)?;
        if input.data_type() != DataType::F32 || input.dimensions() != Dimensions::Scalar {
            return Err(self.err(
                jp.to_string(),
                format!(
                    "its key times are {}, not SCALAR of float",
                    describe(&input)
                ),
            ));
        }
        let times = read_scalars(&input, &self.buffers)
            .ok_or_else(|| self.err(jp.to_string(), "its key times cannot be read"))?;
        let normalized_ok = output.data_type() == DataType::F32 || output.normalized();
        let values: Option<Vec<f32>> = match (property, output.dimensions()) {
            (Property::Translation | Property::Scale, Dimensions::Vec3)
                if output.data_type() == DataType::F32 =>
            {
                read_floats::<3>(&output, &self.buffers).map(|v| v.concat())
            }
            (Property::Rotation, Dimensions::Vec4) if normalized_ok => {
                read_floats::<4>(&output, &self.buffers).map(|v| v.concat())
            }
            (Property::Weights, Dimensions::Scalar) if normalized_ok => {
                read_scalars(&output, &self.buffers)
            }
            _ => {
                return Err(self.err(
                    jp.to_string(),
                    format!(
                        "its {} values are {}, which glTF does not allow",
                        property.name(),
                        describe(&output)
                    ),
                ));
            }
        };
        let values =
            values.ok_or_else(|| self.err(jp.to_string(), "its output values cannot be read"))?;
        let node = ch.target().node().index() as u32;
        Channel::new(node, property, interpolation, times, values)
            .map(Some)
            .map_err(|e| {
                self.err(
                    jp.to_string(),
                    format!("{} ({} interpolation)", e, interpolation.name()),
                )
            })
    }
}
