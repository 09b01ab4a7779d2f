//! The hair pass: Kajiya-Kay's WGSL twin against the Rust case by case on the GPU, what a
//! frame uploads and skips for hair (`FrameStats::hair`), and a strand's ribbon where the
//! strand is.

mod support;

use glam::Vec3;
use radiant_raster::{RenderSettings, SkipReason};
use radiant_scene::{
    Camera, Fibre, Hair, Material, Mesh, PointLight, Shading, Strands, Transform, Visible,
};
use radiant_shading::{KajiyaKay, WGSL, kajiya_kay_normalization};
use support::*;

const HARNESS: &str = r#"
struct Case {
    t: vec4<f32>,
    l: vec4<f32>,
    v: vec4<f32>,
    // rgb: irradiance; w: exponent.
    e: vec4<f32>,
    kd: vec4<f32>,
    // rgb: specular; w: normalisation.
    ks: vec4<f32>,
}
@group(0) @binding(0) var<storage, read> cases: array<Case>;
@group(0) @binding(1) var<storage, read_write> out: array<vec4<f32>>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if (i >= arrayLength(&cases)) {
        return;
    }
    let c = cases[i];
    out[i] = vec4<f32>(rd_kajiya_kay(c.t.xyz, c.l.xyz, c.v.xyz, c.e.xyz, c.kd.xyz, c.ks.xyz, c.e.w, c.ks.w), 0.0);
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

#[test]
fn the_wgsl_kajiya_kay_matches_the_rust_case_by_case() {
    let Some(r) = renderer_or_skip("the_wgsl_kajiya_kay_matches_the_rust_case_by_case") else {
        return;
    };
    let ctx = r.context();
    let device = &ctx.device;
    let mut rng = Lcg(29);
    let mut cases = Vec::new();
    let mut words: Vec<f32> = Vec::new();
    for i in 0..4096 {
        let t = rng.unit();
        let l = rng.unit();
        // Every fourth view on the mirror cone, where the specular lobe peaks.
        let v = if i % 4 == 0 {
            let along = -t * t.dot(l);
            (along
                + (l - t * t.dot(l)).cross(t).normalize_or_zero()
                    * (1.0 - along.length_squared()).max(0.0).sqrt())
            .normalize_or(rng.unit())
        } else {
            rng.unit()
        };
        let exponent = [0.0, 1.0, 8.0, 60.0, 500.0][i % 5];
        let kk = KajiyaKay {
            diffuse: Vec3::new(rng.f32(), rng.f32(), rng.f32()),
            specular: Vec3::new(rng.f32(), rng.f32(), rng.f32()),
            exponent,
            normalization: kajiya_kay_normalization(exponent),
        };
        let e = Vec3::new(rng.f32(), rng.f32(), rng.f32()) * 4.0;
        for (a, w) in [
            (t, 0.0),
            (l, 0.0),
            (v, 0.0),
            (e, exponent),
            (kk.diffuse, 0.0),
            (kk.specular, kk.normalization),
        ] {
            words.extend_from_slice(&a.extend(w).to_array());
        }
        cases.push((kk, t, l, v, e));
    }
    let storage = |label, bytes: &[u8], usage| {
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: bytes.len() as u64,
            usage,
            mapped_at_creation: false,
        });
        ctx.queue.write_buffer(&buffer, 0, bytes);
        buffer
    };
    let input = storage(
        "cases",
        bytemuck::cast_slice(&words),
        wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
    );
    let out_bytes = (cases.len() * 16) as u64;
    let out = storage(
        "out",
        &vec![0u8; out_bytes as usize],
        wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST,
    );
    let readback = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size: out_bytes,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("kajiya-kay twin"),
        source: wgpu::ShaderSource::Wgsl(format!("{WGSL}\n{HARNESS}").into()),
    });
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("kajiya-kay twin"),
        layout: None,
        module: &module,
        entry_point: Some("main"),
        compilation_options: Default::default(),
        cache: None,
    });
    let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("kajiya-kay twin"),
        layout: &pipeline.get_bind_group_layout(0),
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: input.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: out.as_entire_binding(),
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
    let (mut worst, mut peaks) = (0.0f32, 0);
    for (i, (kk, t, l, v, e)) in cases.iter().enumerate() {
        let want = kk.reflected(*t, *l, *v, *e);
        let got = Vec3::from_slice(&gpu[i * 4..i * 4 + 3]);
        // Relative to the value, with a floor: high exponents amplify pow's last-bit
        // differences.
        let err = ((got - want).abs() / (want.abs() + Vec3::splat(1e-3))).max_element();
        worst = worst.max(err);
        assert!(err <= 2e-3, "case {i}: {got} on the GPU, {want} on the CPU");
        if kk.exponent > 0.0 && (kk.specular * kk.normalization * *e).max_element() > 0.5 {
            peaks += 1;
        }
    }
    println!(
        "{} cases: worst relative error {worst:.2e}; {peaks} with a strong specular term",
        cases.len()
    );
}

fn setup() -> Setup {
    let mut s = Setup::new(
        Camera::perspective(40f32.to_radians(), 0.1, 100.0),
        Transform::looking_at(Vec3::new(0.0, 0.0, 4.0), Vec3::ZERO, Vec3::Y),
        64,
        48,
    );
    s.world.spawn((
        PointLight::new(20.0),
        Transform::from_translation(Vec3::new(1.0, 2.0, 4.0)),
    ));
    s
}

#[test]
fn hair_is_uploaded_once_and_skipped_where_there_is_none() {
    let Some(mut r) = renderer_or_skip("hair_is_uploaded_once_and_skipped_where_there_is_none")
    else {
        return;
    };
    let mut s = setup();
    let ball = s.store.meshes.insert(Mesh::icosphere(0.5, 2));
    let grey = s
        .store
        .materials
        .insert(Material::diffuse(Vec3::splat(0.5)));
    s.world
        .spawn((Transform::IDENTITY, ball, grey, Shading::Phong));
    let settings = RenderSettings::default();
    // No hair: no pass, no bytes.
    let (_, bald) = s.render(&mut r, &settings);
    assert_eq!(bald.hair.skipped, Some(SkipReason::NoEntities));
    assert_eq!(bald.uploads.strand_bytes, 0);

    // A strand across the view: uploaded on its first frame only, drawn on both.
    let strand = Strands::new(
        vec![vec![
            Vec3::new(-1.2, -0.8, 0.6),
            Vec3::new(0.0, -0.7, 0.6),
            Vec3::new(1.2, -0.8, 0.6),
        ]],
        0.03,
        0.03,
    )
    .unwrap();
    let strands = s.store.strands.insert(strand);
    let fibre = Fibre {
        color: Vec3::new(0.9, 0.5, 0.1),
        ..Fibre::default()
    };
    let hairy = s
        .world
        .spawn((Transform::IDENTITY, Hair { strands, fibre }));
    let (img, first) = s.render(&mut r, &settings);
    println!("{first}");
    assert_eq!(first.hair.skipped, None);
    assert_eq!((first.hair.entities, first.hair.strands), (1, 1));
    assert_eq!(first.hair.segments, 2);
    assert_eq!(first.hair.uploaded, 1);
    assert_eq!(first.uploads.strand_bytes, 2 * 48);
    let (_, second) = s.render(&mut r, &settings);
    assert_eq!((second.hair.uploaded, second.uploads.strand_bytes), (0, 0));
    assert_eq!(second.hair.strands, 1);

    // The ribbon is where the strand is: orange on the strand's row, the ball's grey above.
    let row = |y: u32| (0..s.width).map(|x| rgb(&img, x, y)).collect::<Vec<_>>();
    let strand_row = (0..s.height)
        .find(|&y| {
            row(y)
                .iter()
                .any(|c| c.x > 1.5 * c.z.max(1e-4) && c.x > 0.02)
        })
        .expect("an orange row");
    // Projected, the strand sits about 0.7 / (4 tan 20°) of the half-height below the centre.
    let expected = s.height as f32 / 2.0 * (1.0 + 0.7 / (3.4 * 20f32.to_radians().tan()));
    assert!(
        (strand_row as f32 - expected).abs() < 4.0,
        "strand at row {strand_row}, expected near {expected}"
    );

    // Hidden: skipped, and said why.
    s.world.insert_one(hairy, Visible(false)).unwrap();
    let (_, hidden) = s.render(&mut r, &settings);
    assert_eq!(hidden.hair.skipped, Some(SkipReason::AllHidden));
}
