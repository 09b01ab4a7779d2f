#!/usr/bin/env python3
"""Writes studio.hdr: an equirectangular environment of a photographic studio, made of area
panels, for radiant's environment light (docs/guide/environment.md). Pure Python, no
dependencies; run from anywhere: `python3 assets/environments/generate.py`.

The mapping is Mitsuba 3's envmap (radiant's): a world direction d reads the image at
u = atan2(d.x, -d.z) / 2pi (wrapped into [0, 1)), v = acos(d.y) / pi, from the top-left.

The studio: a dim warm-grey room (radiance 0.05), a floor a little darker, and three
softboxes, rectangles in azimuth and elevation: a large key light to the front-left and above
(radiance 12), a fill to the right (3), and a narrow rim strip behind (8), plus a faint
ceiling panel (1). Linear radiance in W/(sr m^2) per channel; written as Radiance RGBE,
flat scanlines (no run-length encoding), 512 x 256.
"""

import math
import os
import struct

WIDTH, HEIGHT = 512, 256

# (azimuth centre, half width, elevation centre, half height) in degrees, radiance rgb.
# Azimuth is measured from -Z towards +X (the image's u times 360), elevation up from the
# horizon.
PANELS = [
    ((-40.0, 22.0, 35.0, 16.0), (12.0, 11.6, 11.0)),  # key: front-left, above
    ((75.0, 18.0, 15.0, 20.0), (3.0, 3.1, 3.3)),      # fill: right
    ((180.0, 6.0, 20.0, 25.0), (8.0, 8.0, 8.4)),      # rim: behind, a narrow strip
    ((0.0, 180.0, 80.0, 10.0), (1.0, 1.0, 1.0)),      # ceiling
]
ROOM = (0.05, 0.048, 0.045)
FLOOR = (0.03, 0.028, 0.026)


def radiance(u, v):
    azimuth = u * 360.0
    if azimuth > 180.0:
        azimuth -= 360.0
    elevation = 90.0 - v * 180.0
    for (az, half_w, el, half_h), rgb in PANELS:
        d = (azimuth - az + 180.0) % 360.0 - 180.0
        if abs(d) <= half_w and abs(elevation - el) <= half_h:
            return rgb
    return FLOOR if elevation < 0.0 else ROOM


def rgbe(rgb):
    m = max(rgb)
    if m < 1e-32:
        return bytes([0, 0, 0, 0])
    mantissa, exponent = math.frexp(m)
    scale = mantissa * 256.0 / m
    return bytes([int(c * scale) for c in rgb] + [exponent + 128])


def main():
    out = os.path.join(os.path.dirname(os.path.abspath(__file__)), "studio.hdr")
    with open(out, "wb") as f:
        f.write(b"#?RADIANCE\n# radiant assets/environments/generate.py: a studio of area panels\n")
        f.write(b"FORMAT=32-bit_rle_rgbe\n\n")
        f.write(f"-Y {HEIGHT} +X {WIDTH}\n".encode())
        for y in range(HEIGHT):
            row = bytearray()
            for x in range(WIDTH):
                row += rgbe(radiance((x + 0.5) / WIDTH, (y + 0.5) / HEIGHT))
            f.write(row)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
