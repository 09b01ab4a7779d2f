//! An animated glTF in a window: the model's first clip plays, and every three seconds the
//! program crossfades to the next one (space pauses, as in the viewer).
//!
//! Run with `cargo run --release --example animation [FILE.gltf]` (default: the generated
//! `assets/models/animated.gltf`, whose clips bounce, spin and pulse a cube).

use std::path::PathBuf;

use radiant::animation::{AnimationClips, AnimationPlayer};
use radiant_window::{App, AppError, Args};

fn main() -> Result<(), AppError> {
    let args = Args::parse();
    let file = args
        .scene
        .clone()
        .unwrap_or(PathBuf::from("assets/models/animated.gltf"));
    let mut next_switch = 3.0;
    App::scene(Some(&file))?
        .title("animation")
        .args(args)
        .run_with(move |frame| {
            if frame.time < next_switch {
                return;
            }
            next_switch += 3.0;
            for (player, clips) in frame
                .world
                .query_mut::<(&mut AnimationPlayer, &AnimationClips)>()
            {
                let next = (player.clip + 1) % clips.0.len();
                player.crossfade_to(next, 0.5);
            }
        })
}
