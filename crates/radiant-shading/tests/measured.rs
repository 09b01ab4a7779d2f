//! The measured BRDF shipped in `assets/brdfs`: a tabulation of the glTF metallic-roughness
//! BRDF made here, checked to be what the tabulation gives, and compared with the analytic
//! BRDF it was made from. It is made again, and written, with `RADIANT_BLESS=1`.

use std::f32::consts::PI;
use std::path::PathBuf;

use glam::Vec3;
use radiant_scene::{Material, MeasuredBrdf};
use radiant_shading::{GltfBrdf, measured};

/// The shipped table's grid: 32 × 32 × 16 cells, 384 KB.
const DIMS: [u32; 3] = [32, 32, 16];

fn shipped_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets/brdfs/gltf-gold-roughness-0.5.binary")
}

/// Gold (the glTF sample's base colour) of roughness 0.5.
fn gold() -> GltfBrdf {
    let m = Material::metallic_roughness(Vec3::new(1.0, 0.71, 0.29), 1.0, 0.5);
    GltfBrdf::of(&m).unwrap()
}

fn tabulated() -> MeasuredBrdf {
    let g = gold();
    measured::tabulate(DIMS, |n, wi, wo| g.f(n, wi, wo)).unwrap()
}

fn shipped() -> MeasuredBrdf {
    let path = shipped_path();
    match std::fs::read(&path) {
        Ok(bytes) => MeasuredBrdf::from_merl(&bytes).unwrap(),
        Err(e) if std::env::var("RADIANT_BLESS").as_deref() == Ok("1") => {
            eprintln!("{}: {e}; writing it", path.display());
            let t = tabulated();
            std::fs::write(&path, t.to_merl()).unwrap();
            t
        }
        Err(e) => panic!("{}: {e} (RADIANT_BLESS=1 writes it)", path.display()),
    }
}

#[test]
fn the_shipped_table_is_the_tabulated_gltf_brdf() {
    let (file, made) = (shipped(), tabulated());
    assert_eq!(file.dims(), DIMS);
    // The math library's last bits may differ between machines; nothing more may.
    for (i, (a, b)) in file.values().iter().zip(made.values()).enumerate() {
        for c in 0..3 {
            assert!(
                (a[c] - b[c]).abs() <= 1e-5 * b[c].abs().max(1e-3),
                "cell {i} channel {c}: file {}, tabulation {}",
                a[c],
                b[c]
            );
        }
    }
}

/// The table against the BRDF it samples, over a grid of direction pairs: the mean error
/// weighted by `cos θi` (what reflected light sees), and the albedo.
#[test]
fn the_shipped_table_matches_the_analytic_brdf() {
    let (table, g) = (shipped(), gold());
    let k = 24;
    let (mut err, mut total) = (0.0f64, 0.0f64);
    for a in 0..k {
        for b in 0..k {
            for c in 0..k {
                let mu_i = (a as f32 + 0.5) / k as f32;
                let mu_o = (b as f32 + 0.5) / k as f32;
                let phi = (c as f32 + 0.5) / k as f32 * 2.0 * PI;
                let (si, so) = ((1.0 - mu_i * mu_i).sqrt(), (1.0 - mu_o * mu_o).sqrt());
                let wi = Vec3::new(si, 0.0, mu_i);
                let wo = Vec3::new(so * phi.cos(), so * phi.sin(), mu_o);
                let want = g.f(Vec3::Z, wi, wo);
                let got = measured::evaluate(&table, Vec3::Z, wi, wo);
                err += ((got - want).abs().element_sum() * mu_i) as f64;
                total += (want.element_sum() * mu_i) as f64;
            }
        }
    }
    let mean = err / total;
    println!(
        "shipped table vs the glTF BRDF: mean relative error {:.3} %",
        100.0 * mean
    );
    assert!(mean < 0.015, "mean relative error {mean}");

    // The albedo, which the ambient environment sees, against a fine quadrature of the
    // analytic BRDF (cosine-weighted, 512² stratified samples).
    for mu in [0.1f32, 0.3, 0.6, 0.9, 1.0] {
        let wo = Vec3::new((1.0 - mu * mu).sqrt(), 0.0, mu);
        let n = 512;
        let mut want = Vec3::ZERO;
        for i in 0..n {
            for j in 0..n {
                let u = ((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
                let (r, phi) = (u.0.sqrt(), 2.0 * PI * u.1);
                let wi = Vec3::new(r * phi.cos(), r * phi.sin(), (1.0 - u.0).max(0.0).sqrt());
                want += g.f(Vec3::Z, wi, wo) * PI;
            }
        }
        let want = want / (n * n) as f32;
        let got = measured::albedo(&table, mu);
        let rel = ((got - want).abs() / want).max_element();
        println!(
            "albedo at cos θo = {mu}: table {got}, analytic {want} ({:.2} %)",
            100.0 * rel
        );
        assert!(rel < 0.04, "μ {mu}: table {got}, analytic {want}");
    }
}
