"""Path-tracing efficiency on the shared Cornell box: radiant against Mitsuba 3 (scalar_rgb).

Efficiency is 1 / (relMSE x seconds), relMSE = mean((x - ref)^2 / (ref^2 + 0.01)) over pixels
and channels, each renderer against its own converged reference: radiant's is
tests/references/cornell-emissive.exr (8192 spp), Mitsuba's an 8192-spp render of its own,
made on the first run and cached. Both render 64x64 at 256 spp on 2 threads, three seeds
each; the medians are printed. (Mitsuba 3 hangs here with one thread, so both use two.)

Each renderer runs with two samplers: independent random numbers (the sampler cbox-rgb.xml
names for Mitsuba, `--sampler independent` for radiant) and low-discrepancy points
(Mitsuba's `ldsampler`, in a copy of the scene made under $TMPDIR; radiant's default,
Owen-scrambled Sobol points).

Run with the Python of a virtual environment that has `mitsuba` and `numpy`:

    python3 -m venv /tmp/mitsuba-env && /tmp/mitsuba-env/bin/pip install mitsuba numpy
    RADIANT_EXPORT_CORNELL=/tmp/cornell cargo test -p radiant-examples --test emissive_gltf an_emissive
    cargo build --release -p radiant-cli
    /tmp/mitsuba-env/bin/python docs/perf/path_efficiency.py target/release/radiant /tmp/cornell/cornell.gltf
"""
import os, re, shutil, statistics, subprocess, sys, time

import drjit as dr
import mitsuba as mi
import numpy as np

mi.set_variant("scalar_rgb")
HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
SCENE = os.path.join(REPO, "..", "shared", "testdata", "cornell", "mitsuba3-cbox", "cbox-rgb.xml")
RADIANT_REF = os.path.join(REPO, "tests", "references", "cornell-emissive.exr")
SPP, SIDE, THREADS, SEEDS = 256, 64, 2, [1, 2, 3]


def load(path):
    return np.array(mi.Bitmap(path), dtype=np.float64)[..., :3]


def relmse(x, ref):
    return float(np.mean((x - ref) ** 2 / (ref ** 2 + 0.01)))


def ld_scene(work):
    """A copy of the Mitsuba scene whose sampler is `ldsampler`; returns its XML's path."""
    copy = os.path.join(work, "radiant-cbox-ldsampler")
    shutil.rmtree(copy, ignore_errors=True)
    shutil.copytree(os.path.dirname(SCENE), copy)
    base = os.path.join(copy, "fragments", "base.xml")
    with open(base) as f:
        xml = f.read()
    assert '<sampler type="independent">' in xml
    with open(base, "w") as f:
        f.write(xml.replace('<sampler type="independent">', '<sampler type="ldsampler">'))
    return os.path.join(copy, os.path.basename(SCENE))


def mitsuba(scene_xml, spp, seed, out):
    """Renders the Mitsuba scene (unbounded depth, as radiant's 64) and returns the seconds."""
    dr.set_thread_count(THREADS)
    scene = mi.load_file(scene_xml, spp=spp, res=SIDE, max_depth=65)
    mi.render(scene, spp=1)  # warm-up
    t = time.perf_counter()
    img = mi.render(scene, spp=spp, seed=seed)
    seconds = time.perf_counter() - t
    mi.Bitmap(img).write(out)
    return seconds


def radiant(binary, gltf, sampler, seed, out):
    """Renders with radiant's path tracer and returns the seconds it reports for the frame."""
    p = subprocess.run(
        ["env", f"RAYON_NUM_THREADS={THREADS}", binary, "render", gltf, "--shading", "path",
         "--spp", str(SPP), "--max-depth", "64", "--seed", str(seed), "--width", str(SIDE),
         "--height", str(SIDE), "--backend", "cpu", "--sampler", sampler, "-o", out],
        capture_output=True, text=True, check=True)
    return float(re.search(r"total: ([0-9.]+) ms", p.stdout + p.stderr).group(1)) / 1000


def main():
    binary, gltf = sys.argv[1], sys.argv[2]
    work = os.environ.get("TMPDIR", "/tmp")
    mitsuba_ref = os.path.join(work, "radiant-mitsuba-cbox-8192.exr")
    if not os.path.exists(mitsuba_ref):
        print(f"rendering Mitsuba's 8192-spp reference to {mitsuba_ref} ...", flush=True)
        mitsuba(SCENE, 8192, 77, mitsuba_ref)
    refs = {"radiant": load(RADIANT_REF), "mitsuba": load(mitsuba_ref)}
    print(f"references: relMSE between them {relmse(refs['radiant'], refs['mitsuba']):.6f}, "
          f"means {refs['radiant'].mean():.5f} (radiant) and {refs['mitsuba'].mean():.5f} (Mitsuba)")
    ld = ld_scene(work)
    runs = {
        "radiant, Sobol": lambda seed, out: radiant(binary, gltf, "sobol", seed, out),
        "radiant, independent": lambda seed, out: radiant(binary, gltf, "independent", seed, out),
        "Mitsuba 3, ldsampler": lambda seed, out: mitsuba(ld, SPP, seed, out),
        "Mitsuba 3, independent": lambda seed, out: mitsuba(SCENE, SPP, seed, out),
    }
    rows = {who: [] for who in runs}
    for seed in SEEDS:  # in turns, so that all see the same state of the machine
        for who, run in runs.items():
            out = os.path.join(work, f"radiant-efficiency-{who.replace(', ', '-').replace(' ', '')}-{seed}.exr")
            s = run(seed, out)
            e = relmse(load(out), refs["radiant" if who.startswith("radiant") else "mitsuba"])
            rows[who].append((e, s, 1 / (e * s)))
            print(f"{who:24} seed {seed}: relMSE {e:.6f}, {s:.3f} s, efficiency {1 / (e * s):.0f}", flush=True)
    med = {w: [statistics.median(r[i] for r in rows[w]) for i in range(3)] for w in rows}
    print("| renderer, sampler | relMSE | seconds | efficiency 1/(relMSE·s) |")
    print("|---|---:|---:|---:|")
    for w in runs:
        print(f"| {w} | {med[w][0]:.6f} | {med[w][1]:.3f} | {med[w][2]:.0f} |")
    for ours, theirs in (("radiant, Sobol", "Mitsuba 3, ldsampler"),
                         ("radiant, Sobol", "Mitsuba 3, independent"),
                         ("radiant, independent", "Mitsuba 3, independent")):
        print(f"{ours} / {theirs} efficiency: {med[ours][2] / med[theirs][2]:.2f} (medians of {len(SEEDS)} seeds)")


if __name__ == "__main__":
    main()
