//! The WGSL twin of the BSDF (`rd_frame_from_normal_tangent`, `rd_bsdf_f`) against the Rust
//! (`ShadingFrame::from_normal_tangent`, `Bsdf::f`), case by case on the GPU: random
//! materials, normals, tangents and directions, including directions below the surface and
//! tangents along the normal; empirical, metallic-roughness and measured materials (the
//! shipped table, read by the WGSL from `rd_tables`). Also `rd_reflected` against
//! `reflected` (the per-vertex passes' form, which lights views from below the surface) and
//! the measured albedo, and the ambient split (`rd_ambient_split` against `ambient_split`, the
//! glTF materials' through the ambient table at the start of `rd_tables`).

use glam::{Vec3, Vec4};
use radiant_raster::testing::renderer_or_skip;
use radiant_scene::{Assets, Brdf, Empirical, Handle, Lobe, Material, MeasuredBrdf};
use radiant_shading::{
    AmbientTable, Bsdf, MATERIAL_WORDS, ResolvedMaterial, ShadingFrame, WGSL, measured,
    pack_material_with_table,
};

/// `vec4`s the harness writes per case.
const OUT: usize = 6;

const HARNESS: &str = r#"
const OUT: u32 = 6u;
struct Case {
    n: vec4<f32>,
    tangent: vec4<f32>,
    wo: vec4<f32>,
    wi: vec4<f32>,
}
@group(0) @binding(0) var<storage, read> materials: array<RdMaterial>;
@group(0) @binding(1) var<storage, read> cases: array<Case>;
@group(0) @binding(2) var<storage, read_write> out: array<vec4<f32>>;
// rd_tables, the ambient table and then the shipped table's gpu_words, is shading.wgsl's
// binding 3.

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if (i >= arrayLength(&cases)) {
        return;
    }
    let c = cases[i];
    let m = materials[i];
    let frame = rd_frame_from_normal_tangent(c.n.xyz, c.tangent);
    out[OUT * i] = vec4<f32>(rd_bsdf_f(m, m.brdf, m.lobe, frame, c.wo.xyz, c.wi.xyz), 0.0);
    out[OUT * i + 1u] = vec4<f32>(frame.t, 0.0);
    out[OUT * i + 2u] = vec4<f32>(frame.b, 0.0);
    out[OUT * i + 3u] = vec4<f32>(rd_reflected(m, m.brdf, m.lobe, c.n.xyz, c.wi.xyz, c.wo.xyz, vec3<f32>(1.0)), 0.0);
    out[OUT * i + 4u] = vec4<f32>(rd_measured_albedo(m.table, clamp(dot(c.n.xyz, c.wo.xyz), 0.0, 1.0)), 0.0);
    out[OUT * i + 5u] = vec4<f32>(rd_split_at(rd_ambient_split(m, m.brdf, c.n.xyz, c.wo.xyz), m.kd), 0.0);
}
"#;

/// A small deterministic generator for the cases.
struct Lcg(u64);

impl Lcg {
    fn f32(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }

    fn unit(&mut self) -> Vec3 {
        loop {
            let v = Vec3::new(self.f32(), self.f32(), self.f32()) * 2.0 - 1.0;
            if v.length_squared() > 1e-4 && v.length_squared() <= 1.0 {
                return v.normalize();
            }
        }
    }
}

struct Case {
    material: Material,
    n: Vec3,
    tangent: Vec4,
    wo: Vec3,
    wi: Vec3,
}

fn cases(count: usize, measured: Handle<MeasuredBrdf>) -> Vec<Case> {
    let mut r = Lcg(17);
    (0..count)
        .map(|i| {
            let n = r.unit();
            let tangent = match i % 5 {
                // Along the normal: the frame falls back to the normal's own.
                0 => n.extend(1.0),
                _ => r.unit().extend(if r.f32() < 0.5 { -1.0 } else { 1.0 }),
            };
            // Mostly above the surface, some below.
            let above = |v: Vec3| if v.dot(n) < 0.0 { -v } else { v };
            let wo = if i % 7 == 0 {
                r.unit()
            } else {
                above(r.unit())
            };
            let wi = if i % 11 == 0 {
                r.unit()
            } else {
                above(r.unit())
            };
            // Every seventh a measured one, tinted.
            if i % 7 == 4 {
                let material = Material {
                    kd: Vec3::new(r.f32(), r.f32(), r.f32()) * 1.5,
                    ..Material::measured(measured)
                };
                return Case {
                    material,
                    n,
                    tangent,
                    wo,
                    wi,
                };
            }
            // Every third case is a metallic-roughness material, roughness from the clamp
            // floor to 1, some with KHR_materials_specular and another index.
            if i % 3 == 2 {
                let base = Vec3::new(r.f32(), r.f32(), r.f32());
                let mut material =
                    Material::metallic_roughness(base, [0.0, 1.0, r.f32()][i % 4 % 3], r.f32());
                if let Brdf::Gltf(p) = &mut material.brdf
                    && i % 5 == 0
                {
                    p.specular = r.f32();
                    p.specular_color = Vec3::new(r.f32(), r.f32(), r.f32()) * 2.0;
                    material.ior = 1.0 + 2.0 * r.f32();
                }
                return Case {
                    material,
                    n,
                    tangent,
                    wo,
                    wi,
                };
            }
            let kd = Vec3::new(r.f32(), r.f32(), r.f32());
            let lobe = Empirical {
                ks: if i % 4 == 0 {
                    Vec3::ZERO
                } else {
                    Vec3::new(r.f32(), r.f32(), r.f32())
                },
                shininess: [0.0, 1.0, 10.0, 100.0, 1000.0][i % 5] * (0.5 + r.f32()),
                lobe: if i % 2 == 0 {
                    Lobe::Phong
                } else {
                    Lobe::BlinnPhong
                },
                ..Empirical::default()
            };
            let material = Material {
                // Some with an ambient reflectance, tinted by kd in the ambient split.
                ka: if i % 2 == 1 {
                    Vec3::new(0.3, 0.2, 0.1)
                } else {
                    Vec3::ZERO
                },
                ..Material::empirical(kd, lobe)
            };
            Case {
                material,
                n,
                tangent,
                wo,
                wi,
            }
        })
        .collect()
}

#[test]
fn the_wgsl_bsdf_matches_the_rust_case_by_case() {
    let Some(r) = renderer_or_skip("the_wgsl_bsdf_matches_the_rust_case_by_case") else {
        return;
    };
    let ctx = r.context();
    let device = &ctx.device;
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/brdfs/gltf-gold-roughness-0.5.binary"
    );
    let table = MeasuredBrdf::from_merl(&std::fs::read(path).expect(path)).expect(path);
    let mut tables = Assets::new();
    let cases = cases(4096, tables.insert(table.clone()));
    let mut material_words: Vec<f32> = Vec::with_capacity(cases.len() * MATERIAL_WORDS);
    let mut case_words: Vec<f32> = Vec::with_capacity(cases.len() * 16);
    // The ambient table first, as the raster passes bind it, then the measured table.
    let mut table_words = AmbientTable::get().words().to_vec();
    let table_at = table_words.len() as u32;
    table_words.extend(measured::gpu_words(&table));
    for c in &cases {
        material_words.extend_from_slice(&pack_material_with_table(&c.material, table_at));
        case_words.extend_from_slice(&c.n.extend(0.0).to_array());
        case_words.extend_from_slice(&c.tangent.to_array());
        case_words.extend_from_slice(&c.wo.extend(0.0).to_array());
        case_words.extend_from_slice(&c.wi.extend(0.0).to_array());
    }
    let storage = |label, words: &[f32]| {
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: (words.len() * 4) as u64,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        ctx.queue
            .write_buffer(&buffer, 0, bytemuck::cast_slice(words));
        buffer
    };
    let materials = storage("materials", &material_words);
    let inputs = storage("cases", &case_words);
    let table_buffer = storage("tables", &table_words);
    let out_bytes = (cases.len() * OUT * 16) as u64;
    let out = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("out"),
        size: out_bytes,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let readback = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size: out_bytes,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let source = format!("{WGSL}\n{HARNESS}");
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("bsdf twin"),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    });
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("bsdf twin"),
        layout: None,
        module: &module,
        entry_point: Some("main"),
        compilation_options: Default::default(),
        cache: None,
    });
    let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("bsdf twin"),
        layout: &pipeline.get_bind_group_layout(0),
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: materials.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: inputs.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 2,
                resource: out.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 3,
                resource: table_buffer.as_entire_binding(),
            },
        ],
    });
    let mut encoder = device.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &group, &[]);
        pass.dispatch_workgroups((cases.len() as u32).div_ceil(64), 1, 1);
    }
    encoder.copy_buffer_to_buffer(&out, 0, &readback, 0, out_bytes);
    ctx.queue.submit([encoder.finish()]);
    let slice = readback.slice(..);
    let (tx, rx) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |r| {
        let _ = tx.send(r);
    });
    device
        .poll(wgpu::PollType::wait_indefinitely())
        .expect("wait for the GPU");
    rx.recv().expect("map callback").expect("map");
    let gpu: Vec<f32> = bytemuck::cast_slice(&slice.get_mapped_range().expect("mapped")).to_vec();

    let (mut worst_f, mut worst_frame, mut zeros) = (0.0f32, 0.0f32, 0);
    let (mut worst_reflected, mut measured_cases) = (0.0f32, 0);
    let (mut worst_ambient, mut ambient_cases) = (0.0f32, 0);
    // Relative to the value, with a floor: high exponents amplify pow's last-bit
    // differences.
    let relative = |got: Vec3, want: Vec3| {
        ((got - want).abs() / (want.abs() + Vec3::splat(1e-3))).max_element()
    };
    for (i, c) in cases.iter().enumerate() {
        let frame = ShadingFrame::from_normal_tangent(c.n, c.tangent);
        let resolved = ResolvedMaterial::new(&c.material, Some(&table));
        let want = Bsdf::new(resolved, frame, c.n, true).f(c.wo, c.wi);
        let at = |k: usize| Vec3::from_slice(&gpu[(OUT * i + k) * 4..(OUT * i + k) * 4 + 3]);
        let reflected = radiant_shading::reflected(resolved, c.n, c.wi, c.wo, Vec3::ONE);
        let err = relative(at(3), reflected);
        worst_reflected = worst_reflected.max(err);
        assert!(
            err <= 2e-3,
            "case {i} ({:?}): reflected {} on the GPU, {reflected} on the CPU ({err:.2e})",
            c.material.brdf,
            at(3)
        );
        if resolved.table().is_some() {
            measured_cases += 1;
            let albedo = measured::albedo(&table, c.n.dot(c.wo).clamp(0.0, 1.0));
            let err = relative(at(4), albedo);
            assert!(
                err <= 1e-4,
                "case {i}: albedo {} on the GPU, {albedo} on the CPU",
                at(4)
            );
        }
        let ambient = radiant_shading::ambient_response(resolved, c.n, c.wo);
        let err = relative(at(5), ambient);
        worst_ambient = worst_ambient.max(err);
        ambient_cases += (ambient.max_element() > 0.0) as usize;
        assert!(
            err <= 2e-3,
            "case {i} ({:?}): ambient {} on the GPU, {ambient} on the CPU ({err:.2e})",
            c.material.brdf,
            at(5)
        );
        let frame_err = (at(1) - frame.t).length().max((at(2) - frame.b).length());
        worst_frame = worst_frame.max(frame_err);
        assert!(
            frame_err <= 1e-5,
            "case {i}: frame differs by {frame_err:.2e}"
        );
        let got = at(0);
        if want == Vec3::ZERO {
            zeros += 1;
            assert_eq!(
                got,
                Vec3::ZERO,
                "case {i}: zero on the CPU, {got} on the GPU"
            );
            continue;
        }
        let err = relative(got, want);
        worst_f = worst_f.max(err);
        assert!(
            err <= 2e-3,
            "case {i}: f {got} on the GPU, {want} on the CPU ({err:.2e})"
        );
    }
    println!(
        "{} cases ({zeros} zero on both sides, {measured_cases} measured): worst relative error of f {worst_f:.2e}, of reflected {worst_reflected:.2e}, of the ambient split {worst_ambient:.2e}, of the frame {worst_frame:.2e}",
        cases.len()
    );
    assert!(measured_cases > 500, "the cases cover measured materials");
    assert!(
        ambient_cases > cases.len() / 2,
        "the cases cover ambient responses: {ambient_cases}"
    );
    assert!(
        zeros > 100 && zeros < cases.len() / 2,
        "the cases cover both sides"
    );
}
