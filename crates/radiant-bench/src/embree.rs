//! Embree 4 beside `radiant trace-bench`: the shared `embree-bench` harness run on exactly the
//! same triangles and rays, alternately with radiant, and the two compared hit for hit.
//!
//! `embree-bench MODEL RAYS THREADS HITS` builds Embree's scene from a glTF file and prints one
//! JSON line with `closest_mrays_s` and `any_mrays_s` (each the best of three timed runs after
//! a warm-up), and writes each ray's closest-hit distance to `HITS`. trace-bench writes the
//! model (with its `--grid` of copies) and each ray set to a scratch folder, then times radiant
//! and Embree in turns, so that both see the same state of a shared, noisy machine.

use std::path::{Path, PathBuf};
use std::process::Command;

/// Where the harness is looked for when `--embree` names no path: `RADIANT_EMBREE_BENCH`, then
/// `../shared/tools/embree-bench` from the current folder.
pub fn default_harness() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("RADIANT_EMBREE_BENCH") {
        return Some(PathBuf::from(p));
    }
    let p = PathBuf::from("../shared/tools/embree-bench");
    p.is_file().then_some(p)
}

/// One run of the harness.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EmbreeRun {
    /// Closest-hit Mrays/s (`rtcIntersect1`).
    pub closest_mrays_s: f64,
    /// Any-hit Mrays/s (`rtcOccluded1`).
    pub any_mrays_s: f64,
}

/// Runs `harness` on `model` and `rays` with `threads` threads, writing Embree's closest-hit
/// distances to `hits`.
pub fn run(
    harness: &Path,
    model: &Path,
    rays: &Path,
    threads: usize,
    hits: &Path,
) -> Result<EmbreeRun, String> {
    let out = Command::new(harness)
        .arg(model)
        .arg(rays)
        .arg(threads.to_string())
        .arg(hits)
        .output()
        .map_err(|e| format!("{}: {e}", harness.display()))?;
    let stdout = String::from_utf8_lossy(&out.stdout);
    if !out.status.success() {
        return Err(format!(
            "{} failed ({}): {}{}",
            harness.display(),
            out.status,
            stdout.trim(),
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    parse_line(&stdout).ok_or_else(|| {
        format!(
            "{}: no line with closest_mrays_s and any_mrays_s in its output: {}",
            harness.display(),
            stdout.trim()
        )
    })
}

/// Reads the harness's JSON line (the last line that has both figures).
pub fn parse_line(stdout: &str) -> Option<EmbreeRun> {
    stdout.lines().rev().find_map(|line| {
        Some(EmbreeRun {
            closest_mrays_s: field(line, "closest_mrays_s")?,
            any_mrays_s: field(line, "any_mrays_s")?,
        })
    })
}

/// The number after `"key":` in a flat JSON line.
fn field(line: &str, key: &str) -> Option<f64> {
    let quoted = format!("\"{key}\"");
    let rest = &line[line.find(&quoted)? + quoted.len()..];
    let rest = rest.trim_start().strip_prefix(':')?.trim_start();
    let end = rest
        .find(|c: char| !(c.is_ascii_digit() || "+-.eE".contains(c)))
        .unwrap_or(rest.len());
    rest[..end].parse().ok()
}

/// How two tracers' closest-hit distances compare, ray by ray.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct HitAgreement {
    /// Rays compared.
    pub rays: usize,
    /// Both miss, or both hit within a relative 10⁻⁴ of each other.
    pub same: usize,
    /// Embree hits at a distance below 10⁻⁴ of the model's diagonal where radiant hits farther
    /// or misses: Embree casts from t = 0 with no offset, so a ray that starts on a surface can
    /// hit that surface again (the harness's own note).
    pub embree_self: usize,
    /// Any other difference.
    pub other: usize,
}

/// Compares radiant's distances `ours` with Embree's `theirs` for a model of diagonal
/// `diagonal`.
pub fn compare_hits(ours: &[f32], theirs: &[f32], diagonal: f32) -> HitAgreement {
    let mut a = HitAgreement {
        rays: ours.len().min(theirs.len()),
        ..Default::default()
    };
    let tiny = 1e-4 * diagonal;
    for (&r, &e) in ours.iter().zip(theirs) {
        let both_miss = r.is_infinite() && e.is_infinite();
        let close = r.is_finite() && e.is_finite() && (r - e).abs() <= 1e-4 * r.max(e);
        if both_miss || close {
            a.same += 1;
        } else if e < tiny && r > e {
            a.embree_self += 1;
        } else {
            a.other += 1;
        }
    }
    a
}

/// As [`compare_hits`], for any-hit results: `ours` is 0 for an occluded ray and +∞ otherwise,
/// and Embree's closest-hit distance counts as occluded when it is finite.
pub fn compare_occlusion(ours: &[f32], theirs: &[f32], diagonal: f32) -> HitAgreement {
    let mut a = HitAgreement {
        rays: ours.len().min(theirs.len()),
        ..Default::default()
    };
    let tiny = 1e-4 * diagonal;
    for (&r, &e) in ours.iter().zip(theirs) {
        if (r == 0.0) == e.is_finite() {
            a.same += 1;
        } else if e < tiny {
            a.embree_self += 1;
        } else {
            a.other += 1;
        }
    }
    a
}

/// Reads a file of one little-endian f32 per ray.
pub fn read_hits(path: &Path) -> Result<Vec<f32>, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(bytes
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_the_harness_line() {
        let out = "noise\n{\"tris\": 15452, \"rays\": 1048576, \"threads\": 1, \"build_s\": 0.0137, \"closest_mrays_s\": 3.365, \"any_mrays_s\": 4.471}\n";
        assert_eq!(
            parse_line(out),
            Some(EmbreeRun {
                closest_mrays_s: 3.365,
                any_mrays_s: 4.471
            })
        );
        assert_eq!(parse_line("{\"closest_mrays_s\": 3.0}"), None);
        assert_eq!(parse_line(""), None);
    }

    #[test]
    fn sorts_differences() {
        let inf = f32::INFINITY;
        let ours = [inf, 2.0, 2.0, inf, 0.5, 3.0];
        let theirs = [inf, 2.000_01, 1e-6, 1e-6, 0.5, 4.0];
        let a = compare_hits(&ours, &theirs, 1.0);
        assert_eq!(
            a,
            HitAgreement {
                rays: 6,
                same: 3,
                embree_self: 2,
                other: 1
            }
        );
    }

    #[test]
    fn sorts_occlusion_differences() {
        let inf = f32::INFINITY;
        let ours = [0.0, inf, inf, 0.0, inf];
        let theirs = [0.7, inf, 1e-6, inf, 3.0];
        let a = compare_occlusion(&ours, &theirs, 1.0);
        assert_eq!(
            a,
            HitAgreement {
                rays: 5,
                same: 2,
                embree_self: 1,
                other: 2
            }
        );
    }
}
