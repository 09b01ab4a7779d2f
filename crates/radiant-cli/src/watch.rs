//! `radiant watch`: render, then render again after every change to the scene or its assets.

use std::time::Duration;

use crate::render::{Options, load, make_renderer, render_once, save};

/// Runs until interrupted (or, with `max_renders`, after that many renders, for tests).
pub fn run(opts: &Options, max_renders: Option<u64>) -> Result<(), String> {
    let Some(path) = opts.scene.as_deref() else {
        return Err("watch needs a scene file or glTF model to watch, e.g. `radiant watch assets/scenes/showcase.toml -o out.png`".into());
    };
    let mut loaded = load(Some(path), &opts.load)?;
    loaded.watch().map_err(|e| e.to_string())?;
    let mut renderer = make_renderer(opts)?;
    let image = render_once(&mut renderer, &mut loaded, opts, None)?;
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
        let reload = loaded.apply_reloads(opts.load.default_lights);
        for line in reload.lines() {
            println!("{line}");
        }
        if reload.changed() {
            match render_once(&mut renderer, &mut loaded, opts, None) {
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
