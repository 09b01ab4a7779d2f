//! `radiant bench reload`: hot-reload latency, from a file being written to the new data
//! being visible after `AssetServer::update()`, with the real watcher on the real file system,
//! with and without another thread reading the file in a loop.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use radiant::crates::assets::texture::ColorSpace;
use radiant::{AssetEventKind, AssetServer, Transform};

/// Options of `bench reload`.
pub struct Options {
    /// Writes per asset and row.
    pub runs: usize,
}

/// The two assets timed: a 1 MB GLB and a 4 MB PNG.
#[derive(Clone, Copy, PartialEq)]
enum Asset {
    Model,
    Texture,
}

impl Asset {
    fn name(self) -> &'static str {
        match self {
            Asset::Model => "glTF (GLB)",
            Asset::Texture => "texture (PNG, 1024² RGBA noise)",
        }
    }

    fn file(self) -> &'static str {
        match self {
            Asset::Model => "model.glb",
            Asset::Texture => "texture.png",
        }
    }

    /// Version `n` of the file; no two versions are equal.
    fn contents(self, n: usize) -> Vec<u8> {
        match self {
            Asset::Model => glb(1 << 20, n as f32 * 0.001),
            Asset::Texture => noise_png(1024, n as u32 + 1),
        }
    }
}

/// A thread that reads a file every millisecond until stopped, as an image viewer refreshing
/// its file or a game polling its assets does.
struct BackgroundReader {
    stop: Arc<AtomicBool>,
    reads: Arc<AtomicU64>,
    thread: JoinHandle<()>,
}

/// How often the background reader reads.
const READ_EVERY: Duration = Duration::from_millis(1);

impl BackgroundReader {
    fn start(path: PathBuf) -> Self {
        let stop = Arc::new(AtomicBool::new(false));
        let reads = Arc::new(AtomicU64::new(0));
        let thread = {
            let (stop, reads) = (stop.clone(), reads.clone());
            std::thread::spawn(move || {
                while !stop.load(Ordering::Relaxed) {
                    if std::fs::read(&path).is_ok() {
                        reads.fetch_add(1, Ordering::Relaxed);
                    }
                    std::thread::sleep(READ_EVERY);
                }
            })
        };
        Self {
            stop,
            reads,
            thread,
        }
    }

    /// Stops the thread and returns how many reads it made.
    fn stop(self) -> u64 {
        self.stop.store(true, Ordering::Relaxed);
        let _ = self.thread.join();
        self.reads.load(Ordering::Relaxed)
    }
}

/// One row of the table.
struct Row {
    asset: Asset,
    size: u64,
    reads: Option<u64>,
    times: Vec<Duration>,
}

/// The bench: the GLB and the PNG, each without and then with a background reader.
pub fn run(opts: &Options) -> Result<(), String> {
    let dir = std::env::temp_dir().join(format!("radiant-bench-reload-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let result = measure(&dir, opts);
    let _ = std::fs::remove_dir_all(&dir);
    let rows = result?;
    println!("| asset | file size | background reader | p50 | p95 | runs |");
    println!("|---|---:|---|---:|---:|---:|");
    for row in rows {
        let mut times = row.times;
        times.sort();
        let reader = match row.reads {
            None => "none".to_string(),
            Some(n) => format!("every {} ms ({n} reads)", READ_EVERY.as_millis()),
        };
        println!(
            "| {} | {:.2} MB | {reader} | {:.1} ms | {:.1} ms | {} |",
            row.asset.name(),
            row.size as f64 / 1e6,
            percentile(&times, 0.5).as_secs_f64() * 1e3,
            percentile(&times, 0.95).as_secs_f64() * 1e3,
            times.len()
        );
    }
    Ok(())
}

fn measure(dir: &Path, opts: &Options) -> Result<Vec<Row>, String> {
    let write = |asset: Asset, n: usize| {
        let path = dir.join(asset.file());
        std::fs::write(&path, asset.contents(n)).map_err(|e| format!("{}: {e}", path.display()))
    };
    write(Asset::Model, 0)?;
    write(Asset::Texture, 0)?;
    let mut server = AssetServer::new(dir);
    server.watch().map_err(|e| e.to_string())?;
    let mut world = radiant::hecs::World::new();
    let model = server.load_model(Asset::Model.file());
    server.spawn_model(&mut world, model, Transform::IDENTITY);
    let texture = server.load_texture(Asset::Texture.file(), ColorSpace::Srgb);
    server.update_until_idle(&mut world, Duration::from_secs(30));
    println!(
        "reload latency: from the write returning to the new data being visible after update(), polling update() every 0.5 ms; the watcher waits for {} ms of quiet",
        radiant::crates::assets::QUIET.as_millis()
    );
    let generation = |server: &AssetServer, asset: Asset| match asset {
        Asset::Model => server.store.models.generation(model).unwrap_or(0),
        Asset::Texture => server.store.textures.generation(texture).unwrap_or(0),
    };
    let mut version = 0;
    let mut rows = Vec::new();
    for asset in [Asset::Model, Asset::Texture] {
        for with_reader in [false, true] {
            let path = dir.join(asset.file());
            let size = std::fs::metadata(&path)
                .map_err(|e| format!("{}: {e}", path.display()))?
                .len();
            let reader = with_reader.then(|| BackgroundReader::start(path.clone()));
            let mut times = Vec::new();
            for _ in 0..opts.runs.max(1) {
                version += 1;
                let bytes = asset.contents(version);
                let before = generation(&server, asset);
                let start = Instant::now();
                std::fs::write(&path, &bytes).map_err(|e| format!("{}: {e}", path.display()))?;
                while generation(&server, asset) == before {
                    let events = server.update(&mut world);
                    if let Some(e) = events
                        .iter()
                        .find(|e| matches!(e.kind, AssetEventKind::Failed { .. }))
                    {
                        return Err(format!("{e:?}"));
                    }
                    if start.elapsed() > Duration::from_secs(10) {
                        return Err(format!(
                            "{}: no reload within 10 s{}",
                            asset.name(),
                            if with_reader {
                                " with the reader running"
                            } else {
                                ""
                            }
                        ));
                    }
                    std::thread::sleep(Duration::from_micros(500));
                }
                times.push(start.elapsed());
                // Let the file settle before the next run.
                std::thread::sleep(Duration::from_millis(60));
                server.update(&mut world);
            }
            rows.push(Row {
                asset,
                size,
                reads: reader.map(BackgroundReader::stop),
                times,
            });
        }
    }
    Ok(rows)
}

/// A GLB of about `bytes` bytes: one mesh of non-indexed triangles, positions and normals,
/// its vertices shifted by `shift` (so that two versions differ).
fn glb(bytes: usize, shift: f32) -> Vec<u8> {
    let vertices = (bytes / 24 / 3) * 3;
    let mut bin = Vec::with_capacity(vertices * 24);
    for i in 0..vertices {
        let t = i as f32 * 0.001;
        for v in [t.sin() + shift, t.cos(), (i % 3) as f32 * 0.01] {
            bin.extend_from_slice(&v.to_le_bytes());
        }
    }
    for _ in 0..vertices {
        for v in [0.0f32, 0.0, 1.0] {
            bin.extend_from_slice(&v.to_le_bytes());
        }
    }
    let n = vertices;
    let json = format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],"nodes":[{{"mesh":0}}],"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0,"NORMAL":1}}}}]}}],"accessors":[{{"bufferView":0,"componentType":5126,"count":{n},"type":"VEC3","min":[-2,-2,-1],"max":[3,2,1]}},{{"bufferView":1,"componentType":5126,"count":{n},"type":"VEC3"}}],"bufferViews":[{{"buffer":0,"byteLength":{a}}},{{"buffer":0,"byteOffset":{a},"byteLength":{a}}}],"buffers":[{{"byteLength":{b}}}]}}"#,
        a = n * 12,
        b = n * 24
    );
    crate::rays::glb_container(json, bin)
}

/// A PNG of random noise (incompressible), `side × side` RGBA: 4 MB at 1024.
fn noise_png(side: u32, seed: u32) -> Vec<u8> {
    let mut s = seed.wrapping_mul(2_654_435_761).max(1);
    let img = radiant::image::RgbaImage::from_fn(side, side, |_, _| {
        s ^= s << 13;
        s ^= s >> 17;
        s ^= s << 5;
        radiant::image::Rgba(s.to_le_bytes())
    });
    let mut out = std::io::Cursor::new(Vec::new());
    let _ = img.write_to(&mut out, radiant::image::ImageFormat::Png);
    out.into_inner()
}

/// The `p` quantile of `sorted`, which must not be empty.
fn percentile(sorted: &[Duration], p: f64) -> Duration {
    sorted[((sorted.len() as f64 * p).ceil() as usize).clamp(1, sorted.len()) - 1]
}
