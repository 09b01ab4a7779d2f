//! The WGSL twin parses and validates (with naga, the compiler inside wgpu), and its structs
//! have the sizes `pack_light` and `pack_material` fill. Whether it computes the same numbers
//! as the Rust is checked on a GPU by radiant-raster's tests.

use radiant_shading::{LIGHT_WORDS, MATERIAL_LAYOUT, MATERIAL_WORDS, WGSL, measured};

/// A compute entry point that calls every function, so the validator checks them all.
const HARNESS: &str = r#"
@group(0) @binding(0) var<storage, read> lights: array<RdLight>;
@group(0) @binding(1) var<storage, read> materials: array<RdMaterial>;
@group(0) @binding(2) var<storage, read_write> out: array<vec4<f32>>;

@compute @workgroup_size(1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let m = materials[0];
    let p = vec3<f32>(f32(id.x), 0.0, 0.0);
    let n = vec3<f32>(0.0, 1.0, 0.0);
    let v = rd_normalize_or_zero(vec3<f32>(0.0, 1.0, 1.0));
    var c = rd_shade_base(m, vec3<f32>(0.1));
    for (var i = 0u; i < arrayLength(&lights); i++) {
        c += rd_shade_light(m, RD_BRDF_EMPIRICAL, RD_LOBE_PHONG, lights[i], p, n, v);
        c += rd_shade_light(m, RD_BRDF_EMPIRICAL, RD_LOBE_BLINN, lights[i], p, n, v);
        c += rd_shade_light(m, RD_BRDF_GLTF, RD_LOBE_PHONG, lights[i], p, n, v);
        c += rd_shade_light(m, RD_BRDF_MEASURED, RD_LOBE_PHONG, lights[i], p, n, v);
    }
    c += rd_measured_albedo(m.table, 0.5);
    let frame = rd_frame_from_normal_tangent(n, vec4<f32>(1.0, 0.0, 0.0, -1.0));
    c += rd_bsdf_f(m, m.brdf, RD_LOBE_BLINN, frame, v, n) + rd_frame_from_normal(n).t;
    let tap = rd_ambient_tap(0.5);
    c += rd_gltf_albedo_from(m, f32(tap.i0), tap.t, 0.5);
    out[id.x] = vec4<f32>(rd_finish(c), 1.0);
}
"#;

#[test]
fn wgsl_twin_validates_and_matches_the_packed_layout() {
    let source = format!("{WGSL}\n{HARNESS}");
    let module = naga::front::wgsl::parse_str(&source)
        .unwrap_or_else(|e| panic!("{}", e.emit_to_string(&source)));
    let mut validator = naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::empty(),
    );
    validator
        .validate(&module)
        .unwrap_or_else(|e| panic!("{}", e.emit_to_string(&source)));

    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).unwrap();
    let size_of = |name: &str| {
        let (handle, _) = module
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some(name))
            .unwrap_or_else(|| panic!("no struct {name} in the WGSL"));
        layouter[handle].size as usize
    };
    assert_eq!(
        size_of("RdLight"),
        LIGHT_WORDS * 4,
        "RdLight size vs pack_light"
    );
    assert_eq!(
        size_of("RdMaterial"),
        MATERIAL_WORDS * 4,
        "RdMaterial size vs pack_material"
    );
    // And each member where pack_material writes it.
    let (_, material) = module
        .types
        .iter()
        .find(|(_, t)| t.name.as_deref() == Some("RdMaterial"))
        .unwrap();
    let naga::TypeInner::Struct { members, .. } = &material.inner else {
        panic!("RdMaterial is not a struct");
    };
    let wgsl: Vec<(String, usize)> = members
        .iter()
        .map(|m| (m.name.clone().unwrap_or_default(), m.offset as usize / 4))
        .collect();
    let rust: Vec<(String, usize)> = MATERIAL_LAYOUT
        .iter()
        .map(|(n, w)| (n.to_string(), *w))
        .collect();
    assert_eq!(
        wgsl, rust,
        "RdMaterial members (name, word) vs pack_material"
    );

    // The measured tables' layout constants are gpu_words'.
    let constant = |name: &str| {
        let (_, c) = module
            .constants
            .iter()
            .find(|(_, c)| c.name.as_deref() == Some(name))
            .unwrap_or_else(|| panic!("no constant {name} in the WGSL"));
        match module.global_expressions[c.init] {
            naga::Expression::Literal(naga::Literal::U32(v)) => v as usize,
            ref e => panic!("{name} is {e:?}"),
        }
    };
    assert_eq!(constant("RD_MEASURED_HEADER"), measured::GPU_HEADER_WORDS);
    assert_eq!(constant("RD_MEASURED_ALBEDO_N"), measured::ALBEDO_SIZE);
}
