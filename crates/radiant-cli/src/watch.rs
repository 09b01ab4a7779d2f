//! `radiant watch`: render, then render again after every change to the scene or its assets.

use std::time::Duration;

use radiant::AssetEventKind;

use crate::render::{Options, load, make_renderer, render_once, save};

/// Runs until interrupted (or, with `max_renders`, after that many renders, for tests).
pub fn run(opts: &Options, max_renders: Option<u64>) -> Result<(), String> {
    let Some(path) = opts.scene.as_deref() else {
        return Err("watch needs a scene file or glTF model to watch, e.g. `radiant watch assets/scenes/showcase.toml -o out.png`".into());
    };
    let mut loaded = load(Some(path), &opts.load)?;
    loaded.server.watch().map_err(|e| e.to_string())?;
    let mut renderer = make_renderer(opts)?;
    let image = render_once(&mut renderer, &mut loaded, opts)?;
    save(&image, opts)?;
    println!("wrote {}", opts.output.display());
    println!(
        "watching {} for changes (Ctrl-C to stop)",
        loaded.server.root().display()
    );
    let mut renders = 1u64;
    loop {
        if max_renders.is_some_and(|m| renders >= m) {
            return Ok(());
        }
        std::thread::sleep(Duration::from_millis(5));
        let events = loaded.server.update(&mut loaded.world);
        let mut changed = false;
        for e in events {
            match e.kind {
                AssetEventKind::Loaded | AssetEventKind::Reloaded => {
                    println!(
                        "reloaded {} in {} ms",
                        e.path.display(),
                        e.latency.as_millis()
                    );
                    for w in e.warnings {
                        println!("warning: {}: {w}", e.path.display());
                    }
                    changed = true;
                }
                AssetEventKind::Failed { error, .. } => {
                    // The error already names the file.
                    println!("error: {error} (keeping the last good version)");
                }
            }
        }
        if changed {
            // Nested loads (a scene's models) may follow; let them land before rendering.
            loaded
                .server
                .update_until_idle(&mut loaded.world, Duration::from_secs(30));
            // The scene may have gained or lost its own lights: the rig follows the rule.
            if let Some(note) = radiant::relight(
                &mut loaded.world,
                &loaded.server.store.materials,
                opts.load.default_lights,
            ) {
                println!("{note}");
            }
            match render_once(&mut renderer, &mut loaded, opts) {
                Ok(image) => {
                    save(&image, opts)?;
                    println!("wrote {}", opts.output.display());
                    renders += 1;
                }
                Err(e) => {
                    println!("error: rendering failed: {e} (the output keeps the last good image)")
                }
            }
        }
    }
}
