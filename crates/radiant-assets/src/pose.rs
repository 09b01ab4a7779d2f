//! What poses a glTF mesh: each primitive's morph targets and `JOINTS_n` / `WEIGHTS_n` sets,
//! and each skin's joints and inverse bind matrices.
//!
//! Morph targets' POSITION, NORMAL and TANGENT deltas are VEC3 of float; a target must give
//! one delta per vertex. The weights a node starts with are the node's `weights`, else its
//! mesh's, else zeros.
//!
//! Joints may be unsigned bytes or shorts, weights floats or normalised unsigned bytes or
//! shorts (the specification's types); every set is read, so a vertex may have more than four
//! influences. Weights that do not sum to 1 are normalised, with one warning per primitive.
//! A skin without `inverseBindMatrices` has identity ones; one with fewer matrices than joints,
//! or matrices that are not MAT4 of float, is an error. A joint index past its skin is an
//! error too (checked where a node binds the mesh to a skin, in [`Model::load_in`]).
//!
//! [`Model::load_in`]: crate::Model::load_in

use glam::Mat4;
use glam::Vec3;
use gltf::accessor::{DataType, Dimensions};
use radiant_scene::pose::{Influences, MorphTargets};

use crate::gltf::{GltfError, GltfFile, describe, read_floats};

/// One skin: the nodes that are its joints (by their index in the file) and their inverse
/// bind matrices.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelSkin {
    /// Its name in the file.
    pub name: Option<String>,
    /// The joints' node indices, in the skin's order.
    pub joints: Vec<usize>,
    /// One per joint.
    pub inverse_bind: Vec<Mat4>,
}

impl GltfFile {
    /// The file's skins, in file order.
    pub fn read_skins(&self) -> Result<Vec<ModelSkin>, GltfError> {
        let json = self.document.as_json();
        let mut out = Vec::new();
        for (i, skin) in json.skins.iter().enumerate() {
            let jp = format!("skins[{i}]");
            let mut joints = Vec::with_capacity(skin.joints.len());
            for j in &skin.joints {
                if j.value() >= json.nodes.len() {
                    return Err(self.err(
                        jp.to_string(),
                        format!("joint node {} does not exist", j.value()),
                    ));
                }
                joints.push(j.value());
            }
            let inverse_bind = match skin.inverse_bind_matrices {
                None => vec![Mat4::IDENTITY; joints.len()],
                Some(a) => {
                    let Some(acc) = self.document.accessors().nth(a.value()) else {
                        return Err(self.err(
                            jp.to_string(),
                            "its inverseBindMatrices accessor does not exist",
                        ));
                    };
                    self.check_accessor(&acc, &jp)?;
                    if acc.data_type() != DataType::F32 || acc.dimensions() != Dimensions::Mat4 {
                        return Err(self.err(
                            jp.to_string(),
                            format!(
                                "its inverseBindMatrices are {}, not MAT4 of float",
                                describe(&acc)
                            ),
                        ));
                    }
                    let m: Vec<Mat4> = if acc.view().is_none() && acc.sparse().is_none() {
                        vec![Mat4::ZERO; acc.count()]
                    } else {
                        let buffers = &self.buffers;
                        let skin = self.document.skins().nth(i).expect("the JSON's skin");
                        let read = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                            skin.reader(|b| buffers.get(b.index()).map(|d| d.as_slice()))
                                .read_inverse_bind_matrices()
                                .map(|it| it.map(|c| Mat4::from_cols_array_2d(&c)).collect())
                        }));
                        match read {
                            Ok(Some(m)) => m,
                            _ => {
                                return Err(self.err(
                                    jp.to_string(),
                                    "its inverseBindMatrices cannot be read",
                                ));
                            }
                        }
                    };
                    if m.len() < joints.len() {
                        return Err(self.err(
                            jp.to_string(),
                            format!(
                                "has {} joints but {} inverse bind matrices",
                                joints.len(),
                                m.len()
                            ),
                        ));
                    }
                    if let Some(k) = m.iter().position(|m| !m.is_finite()) {
                        return Err(self.err(
                            jp.to_string(),
                            format!("inverse bind matrix {k} is not finite"),
                        ));
                    }
                    m
                }
            };
            out.push(ModelSkin {
                name: skin.name.clone(),
                joints,
                inverse_bind,
            });
        }
        Ok(out)
    }

    /// Primitive `prim` of mesh `mesh`'s influences, for `vertices` vertices: every
    /// `JOINTS_n` / `WEIGHTS_n` pair it has (`None` without `JOINTS_0`), weights normalised.
    pub fn read_influences(
        &mut self,
        mesh: usize,
        prim: usize,
        vertices: usize,
    ) -> Result<Option<Influences>, GltfError> {
        let jp = format!("meshes[{mesh}].primitives[{prim}]");
        let document = self.document.clone();
        let Some(p) = document
            .meshes()
            .nth(mesh)
            .and_then(|m| m.primitives().nth(prim))
        else {
            return Ok(None);
        };
        let mut sets = 0;
        while p.get(&gltf::Semantic::Joints(sets)).is_some() {
            sets += 1;
        }
        if sets == 0 {
            return Ok(None);
        }
        let mut joints = vec![0u16; vertices * 4 * sets as usize];
        let mut weights = vec![0f32; vertices * 4 * sets as usize];
        let per_vertex = 4 * sets as usize;
        for set in 0..sets {
            let (Some(ja), Some(wa)) = (
                p.get(&gltf::Semantic::Joints(set)),
                p.get(&gltf::Semantic::Weights(set)),
            ) else {
                return Err(self.err(
                    jp.to_string(),
                    format!("has JOINTS_{set} but no WEIGHTS_{set}"),
                ));
            };
            for a in [&ja, &wa] {
                self.check_accessor(a, &format!("{jp} (accessors[{}])", a.index()))?;
                if a.count() != vertices {
                    return Err(self.err(
                        jp.to_string(),
                        format!(
                            "accessors[{}] has {} elements for {vertices} vertices",
                            a.index(),
                            a.count()
                        ),
                    ));
                }
            }
            if ja.dimensions() != Dimensions::Vec4
                || !matches!(ja.data_type(), DataType::U8 | DataType::U16)
                || ja.normalized()
            {
                return Err(self.err(
                    jp.to_string(),
                    format!(
                        "JOINTS_{set} is {}, not VEC4 of unsigned byte or short",
                        describe(&ja)
                    ),
                ));
            }
            let weights_ok = wa.dimensions() == Dimensions::Vec4
                && match wa.data_type() {
                    DataType::F32 => true,
                    DataType::U8 | DataType::U16 => wa.normalized(),
                    _ => false,
                };
            if !weights_ok {
                return Err(self.err(jp.to_string(),
                    format!(
                        "WEIGHTS_{set} is {}, not VEC4 of float or normalised unsigned byte or short",
                        describe(&wa)
                    ),
                ));
            }
            // An accessor without a buffer view holds zeros: no weight, the bind pose.
            let viewless = |a: &gltf::Accessor<'_>| a.view().is_none() && a.sparse().is_none();
            if viewless(&ja) || viewless(&wa) {
                continue;
            }
            let buffers = &self.buffers;
            let read = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                let reader = p.reader(|b| buffers.get(b.index()).map(|d| d.as_slice()));
                let j: Option<Vec<[u16; 4]>> =
                    reader.read_joints(set).map(|r| r.into_u16().collect());
                let w = read_floats::<4>(&wa, buffers);
                (j, w)
            }))
            .map_err(|_| self.err(jp.to_string(), "its joint data is malformed"))?;
            let (Some(j), Some(w)) = read else {
                return Err(self.err(
                    jp.to_string(),
                    format!("JOINTS_{set} or WEIGHTS_{set} cannot be read"),
                ));
            };
            for v in 0..vertices {
                for k in 0..4 {
                    let at = v * per_vertex + 4 * set as usize + k;
                    joints[at] = j[v][k];
                    weights[at] = w[v][k];
                }
            }
        }
        if let Some(k) = weights.iter().position(|w| !w.is_finite()) {
            return Err(self.err(jp.to_string(), format!("weight {k} is not finite")));
        }
        let mut influences = Influences {
            per_vertex,
            joints,
            weights,
        };
        let fixed = influences.normalize();
        if fixed > 0 {
            self.warnings.push(format!(
                "{jp}: the weights of {fixed} vertices do not sum to 1; normalised"
            ));
        }
        Ok(Some(influences))
    }

    /// Primitive `prim` of mesh `mesh`'s morph targets, for `vertices` vertices (`None`
    /// without any).
    pub fn read_morph_targets(
        &self,
        mesh: usize,
        prim: usize,
        vertices: usize,
    ) -> Result<Option<MorphTargets>, GltfError> {
        let jp = format!("meshes[{mesh}].primitives[{prim}]");
        let json = self.document.as_json();
        let Some(targets) = json
            .meshes
            .get(mesh)
            .and_then(|m| m.primitives.get(prim))
            .and_then(|p| p.targets.as_ref())
            .filter(|t| !t.is_empty())
        else {
            return Ok(None);
        };
        let mut out = MorphTargets::default();
        for (t, target) in targets.iter().enumerate() {
            let read = |a: Option<gltf::json::Index<gltf::json::Accessor>>,
                        what: &str|
             -> Result<Vec<Vec3>, GltfError> {
                let Some(a) = a else {
                    return Ok(Vec::new());
                };
                let at = format!("{jp}.targets[{t}].{what}");
                let Some(acc) = self.document.accessors().nth(a.value()) else {
                    return Err(self.err(at, "its accessor does not exist"));
                };
                self.check_accessor(&acc, &at)?;
                if acc.dimensions() != Dimensions::Vec3 || acc.data_type() != DataType::F32 {
                    return Err(self.err(at, format!("is {}, not VEC3 of float", describe(&acc))));
                }
                if acc.count() != vertices {
                    return Err(self.err(
                        at,
                        format!("has {} deltas for {vertices} vertices", acc.count()),
                    ));
                }
                if acc.view().is_none() && acc.sparse().is_none() {
                    return Ok(vec![Vec3::ZERO; vertices]);
                }
                let d = read_floats::<3>(&acc, &self.buffers)
                    .ok_or_else(|| self.err(at.clone(), "cannot be read"))?;
                if d.iter().flatten().any(|v| !v.is_finite()) {
                    return Err(self.err(at, "has a delta that is not finite"));
                }
                Ok(d.into_iter().map(Vec3::from).collect())
            };
            out.positions.push(read(target.positions, "POSITION")?);
            out.normals.push(read(target.normals, "NORMAL")?);
            out.tangents.push(read(target.tangents, "TANGENT")?);
        }
        Ok(Some(out))
    }
}
