"""Mitsuba 3's render of three spheres under a generated environment: the reference that
`tests/environment_mitsuba.rs` compares radiant's path tracer with.

It writes, beside this directory:

- `mitsuba-environment-sky.exr`: the environment, 512 × 256, linear RGB: a sky brightening
  towards the zenith, a ground below the horizon, a sun disc (2.5° radius, 1 500 times the
  sky) and three coloured panels (red to the left, green behind, blue to the right);
- `mitsuba-environment.exr`: Mitsuba's render, 120 × 48, of a diffuse sphere, a smooth
  conductor (a perfect mirror of reflectance (0.9, 0.8, 0.6)) and a rough white conductor
  (GGX, α 0.25) in a row, lit by that environment alone (`envmap`, identity `to_world`).

Run it from the repository root, in a virtual environment with Mitsuba 3 and NumPy
(`python3 -m venv /tmp/mts && /tmp/mts/bin/pip install mitsuba numpy`):

    /tmp/mts/bin/python tests/references/mitsuba/environment.py [--spp 4096]

The scene is written out in the test too; the two must change together. Mitsuba's
`max_depth` counts the camera ray's hit of the light as depth 1, so its 65 is radiant's 64.
"""

import argparse
import math
import os

import numpy as np
import mitsuba as mi

mi.set_variant("scalar_rgb")

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.dirname(HERE)
WIDTH, HEIGHT = 512, 256
SUN = np.array([0.45, 0.55, 0.35])
SUN /= np.linalg.norm(SUN)
SUN_RADIUS = math.radians(2.5)


def direction(u, v):
    """The world direction of image coordinates (u, v): Mitsuba's envmap with an identity
    `to_world`, u = atan2(x, -z) / 2π, v = acos(y) / π."""
    phi, theta = 2.0 * math.pi * u, math.pi * v
    s = math.sin(theta)
    return np.array([s * math.sin(phi), math.cos(theta), -s * math.cos(phi)])


def radiance(d):
    """The environment's radiance from direction d."""
    if d[1] >= 0.0:
        c = np.array([0.25, 0.35, 0.6]) * (0.4 + 0.6 * d[1]) + 0.05
    else:
        c = np.array([0.12, 0.1, 0.08])
    if d.dot(SUN) > math.cos(SUN_RADIUS):
        c = c + np.array([1500.0, 1400.0, 1250.0]) * 0.5
    if d[0] < -0.75 and abs(d[1]) < 0.35:
        c = c + np.array([2.0, 0.15, 0.1])
    if d[2] < -0.8 and 0.1 < d[1] < 0.5:
        c = c + np.array([0.1, 1.5, 0.2])
    if d[0] > 0.8 and -0.2 < d[1] < 0.25:
        c = c + np.array([0.1, 0.3, 2.5])
    return c


def sky():
    """The environment image, each texel its centre's radiance."""
    img = np.zeros((HEIGHT, WIDTH, 3), dtype=np.float32)
    for y in range(HEIGHT):
        for x in range(WIDTH):
            img[y, x] = radiance(direction((x + 0.5) / WIDTH, (y + 0.5) / HEIGHT))
    return img


def scene(sky_path, spp):
    sphere = lambda x, bsdf: {
        "type": "sphere",
        "center": [x, 0.5, 0.0],
        "radius": 0.5,
        "bsdf": bsdf,
    }
    return {
        "type": "scene",
        "integrator": {"type": "path", "max_depth": 65},
        "sensor": {
            "type": "perspective",
            "fov": 24.0,
            "fov_axis": "y",
            "near_clip": 0.1,
            "far_clip": 100.0,
            "to_world": mi.ScalarTransform4f().look_at(
                origin=[0.0, 1.2, 6.0], target=[0.0, 0.5, 0.0], up=[0.0, 1.0, 0.0]
            ),
            "film": {
                "type": "hdrfilm",
                "width": 120,
                "height": 48,
                "rfilter": {"type": "box"},
                "pixel_format": "rgb",
            },
            "sampler": {"type": "independent", "sample_count": spp},
        },
        "sky": {"type": "envmap", "filename": sky_path},
        "diffuse": sphere(
            -1.15, {"type": "diffuse", "reflectance": {"type": "rgb", "value": [0.7, 0.5, 0.3]}}
        ),
        "mirror": sphere(
            0.0,
            {
                "type": "conductor",
                "material": "none",
                "specular_reflectance": {"type": "rgb", "value": [0.9, 0.8, 0.6]},
            },
        ),
        "rough": sphere(
            1.15,
            {
                "type": "roughconductor",
                "material": "none",
                "distribution": "ggx",
                "alpha": 0.25,
            },
        ),
    }


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--spp", type=int, default=4096)
    args = parser.parse_args()
    sky_path = os.path.join(OUT, "mitsuba-environment-sky.exr")
    mi.Bitmap(sky()).write(sky_path)
    image = mi.render(mi.load_dict(scene(sky_path, args.spp)))
    render_path = os.path.join(OUT, "mitsuba-environment.exr")
    mi.Bitmap(image).write(render_path)
    mean = np.array(image).reshape(-1, 3).mean(axis=0)
    print(f"wrote {sky_path} and {render_path} ({args.spp} spp): mean {mean}")


if __name__ == "__main__":
    main()
