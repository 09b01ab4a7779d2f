//! # radiant-testdata
//!
//! Where radiant's tests find the third-party test data: Khronos' glTF sample models and
//! conformance suites, and the Cornell box (listed, with their sources and licences, in
//! `../shared/testdata/SOURCES.md`). The files are read in place and never copied into the
//! repository.
//!
//! A test that needs them asks [`dir`] for a folder:
//!
//! 1. `$RADIANT_TESTDATA`, if set: a path to the test data folder. If it is set and the folder
//!    lacks what the test needs, the test fails: the setting is wrong.
//! 2. Otherwise `../shared/testdata` beside the workspace, where this project's machines keep
//!    it.
//!
//! When neither holds it, the test is skipped with one line on stderr that says what is
//! missing and how to provide it, so that a fresh clone's `cargo test --workspace` passes.
//! With `RADIANT_REQUIRE_TESTDATA=1` (CI sets it) the test fails instead, so that tests
//! needing the data can never pass silently.
//!
//! [`reference`](mod@reference) holds known answers written from specifications, for the tests of every
//! pass.
//!
//! ```
//! fn every_sample_model_imports() {
//!     let Some(gltf) = radiant_testdata::dir("gltf", "every_sample_model_imports") else {
//!         return; // skipped, and said so
//!     };
//!     assert!(gltf.is_dir());
//! }
//! # every_sample_model_imports();
//! ```

pub mod gltf_writer;
pub mod reference;
pub mod rng;
pub mod scenes;

use std::io::Write;
use std::path::{Path, PathBuf};

/// The variable that points the tests at the test data.
pub const DIR_VAR: &str = "RADIANT_TESTDATA";

/// The variable that makes missing test data a failure (`1`).
pub const REQUIRE_VAR: &str = "RADIANT_REQUIRE_TESTDATA";

/// Where the data is looked for when [`DIR_VAR`] is not set: `../shared/testdata` beside the
/// workspace root.
pub fn default_root() -> PathBuf {
    // crates/radiant-testdata → the workspace → the folder holding it.
    let mut p = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    for _ in 0..3 {
        p.pop();
    }
    p.join("shared/testdata")
}

/// Where the test data was looked for, and whether it was there.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Lookup {
    /// `sub` is at this path.
    Found(PathBuf),
    /// [`DIR_VAR`] names a folder without `sub`: the setting is wrong.
    NotInDirVar(PathBuf),
    /// [`DIR_VAR`] is not set and the default folder lacks `sub`.
    Absent(PathBuf),
}

/// Looks for `sub` (`"gltf"`, `"cornell"`) of the test data, with `dir_var` as the value of
/// [`DIR_VAR`]. [`dir`] is this with the environment's value, plus what to do when it is
/// missing.
pub fn lookup(sub: &str, dir_var: Option<&Path>) -> Lookup {
    match dir_var {
        Some(root) => {
            let p = root.join(sub);
            if p.is_dir() {
                Lookup::Found(p)
            } else {
                Lookup::NotInDirVar(p)
            }
        }
        None => {
            let p = default_root().join(sub);
            if p.is_dir() {
                Lookup::Found(std::fs::canonicalize(&p).unwrap_or(p))
            } else {
                Lookup::Absent(p)
            }
        }
    }
}

/// The folder `sub` of the test data, for test `test`; `None` when the test is to be skipped.
///
/// # Panics
///
/// If [`DIR_VAR`] is set but its folder lacks `sub`, or if the data is missing and
/// [`REQUIRE_VAR`] is `1`.
pub fn dir(sub: &str, test: &str) -> Option<PathBuf> {
    let var = std::env::var_os(DIR_VAR).filter(|v| !v.is_empty());
    let missing = match lookup(sub, var.as_deref().map(Path::new)) {
        Lookup::Found(p) => return Some(p),
        Lookup::NotInDirVar(p) => {
            panic!(
                "{test}: {DIR_VAR} is set, but {} is not a folder; point it at the test data folder (the one holding gltf/ and cornell/)",
                p.display()
            )
        }
        Lookup::Absent(p) => p,
    };
    let line = format!(
        "{test}: SKIPPED, the third-party test data is missing ({} not found); set {DIR_VAR}=/path/to/testdata to run it (see docs/guide/testing.md), or {REQUIRE_VAR}=1 to make this a failure",
        missing.display()
    );
    if std::env::var(REQUIRE_VAR).as_deref() == Ok("1") {
        panic!(
            "{test}: {REQUIRE_VAR}=1 but {} is missing",
            missing.display()
        );
    }
    // Straight to the stream, past the test harness's capture, so that the skip is seen.
    let _ = writeln!(std::io::stderr(), "{line}");
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_set_variable_is_used_and_a_wrong_one_is_named() {
        let here = Path::new(env!("CARGO_MANIFEST_DIR"));
        assert_eq!(lookup("src", Some(here)), Lookup::Found(here.join("src")));
        assert_eq!(
            lookup("gltf", Some(here)),
            Lookup::NotInDirVar(here.join("gltf"))
        );
    }

    #[test]
    fn without_the_variable_the_shared_folder_is_used_if_it_is_there() {
        match lookup("no-such-data-set", None) {
            Lookup::Absent(p) => assert!(p.ends_with("shared/testdata/no-such-data-set")),
            other => panic!("{other:?}"),
        }
    }
}
