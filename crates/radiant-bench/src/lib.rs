//! # radiant-bench
//!
//! The benchmarks behind the `radiant` binary's `bench` and `trace-bench` commands, in their
//! own crate so that the product's crates carry none of them. Each module is one command; its
//! `Options` are what the command line sets, and its `run` prints a Markdown table (and, where
//! it says so, writes files and fails when a check does not hold).
//!
//! | module | command | what it measures |
//! |---|---|---|
//! | [`raster`] | `radiant bench raster` | frame time of the raster passes against entity count |
//! | [`window`] | `radiant bench raster --window` | a game loop's frame time in a window, present included |
//! | [`accuracy`] | `radiant bench accuracy` | every pass's error against time, with plots |
//! | [`animation`] | `radiant bench animation` | skinned characters: sampling, posing, rendering |
//! | [`environment`] | `radiant bench environment` | prefiltering an environment image at 1k, 2k and 4k |
//! | [`skip`] | `radiant bench skip` | what unneeded work costs, and that skipped work is skipped |
//! | [`reload`] | `radiant bench reload` | hot-reload latency, alone and beside a reader |
//! | [`trace`] | `radiant trace-bench` | ray casting, closest and any hit, on ray files |
//! | [`rays`] | (used by `trace`) | ray sets and ray and result files another tracer can read |
//! | [`embree`] | `radiant trace-bench --embree` | Embree 4 on the same rays, in turns with radiant |
//!
//! Timings are from whatever machine runs them: compare ratios measured in one run, not
//! absolute figures across machines.

use std::time::Duration;

pub mod accuracy;
pub mod animation;
pub mod embree;
pub mod environment;
pub mod hair;
pub mod raster;
pub mod rays;
pub mod reload;
pub mod shadows;
pub mod skip;
pub mod trace;
pub mod window;

/// The median of `v` (the upper one for an even count). `v` must not be empty.
pub fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}
