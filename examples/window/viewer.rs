//! A window with an orbit camera showing a scene file, hot-reloading it and its assets as they
//! are saved: radiant-window's [`App`] with nothing added.
//!
//! Run with `cargo run --release --example viewer [-- scene.toml]` (default: the showcase).
//! Drag to orbit, scroll to zoom; keys 0–6 force a shading model (0: each entity its own),
//! `p` the path tracer, `+`/`-` the exposure, `v` vsync. A broken save shows its error in the
//! title bar and keeps the last good version on screen. `--exit-after N` closes the window
//! after N frames (a smoke test under Xvfb); `--environment FILE` lights the scene with an
//! environment image (`assets/environments/studio.hdr`, say). The frame report is printed
//! once a second.

use radiant_window::{App, AppError, Args};

fn main() -> Result<(), AppError> {
    let args = Args::parse();
    App::scene(args.scene.as_deref())?
        .title("radiant viewer")
        .run()
}
