#!/usr/bin/env python3
"""Writes animated.gltf: a cube over a floor, with three clips that use the three
interpolations glTF defines. Standard library only; run it from anywhere:

    python3 assets/models/generate.py

- "bounce": the cube's translation, CUBICSPLINE: it leaves the floor fast and hangs at the top
  (the out-tangent at the floor is steep, the tangents at the top are zero);
- "spin": its rotation about +Y, LINEAR, a full turn in 4 s (five keys, 90 degrees apart);
- "pulse": its scale, STEP: 1, then 1.25 for half a second, then 1 again.
"""
import base64
import json
import math
import os
import struct

positions, normals, indices = [], [], []
for axis in range(3):
    for sign in (1.0, -1.0):
        n = [0.0, 0.0, 0.0]
        n[axis] = sign
        u = [0.0, 0.0, 0.0]
        u[(axis + 1) % 3] = 1.0
        v = [0.0, 0.0, 0.0]
        v[(axis + 2) % 3] = 1.0
        base = len(positions)
        for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
            positions.append([0.5 * (n[i] + a * u[i] + b * v[i]) for i in range(3)])
            normals.append(n)
        quad = [0, 1, 2, 0, 2, 3] if sign > 0 else [0, 2, 1, 0, 3, 2]
        indices += [base + q for q in quad]
floor_p = [[-3, 0, -3], [3, 0, -3], [3, 0, 3], [-3, 0, 3]]
floor_n = [[0, 1, 0]] * 4
floor_i = [0, 2, 1, 0, 3, 2]

blob = bytearray()
views, accessors = [], []


def add(values, fmt, count, kind, comp=5126, target=None, minmax=False):
    while len(blob) % 4:
        blob.append(0)
    offset = len(blob)
    for v in values:
        blob.extend(struct.pack("<" + fmt, *(v if isinstance(v, (list, tuple)) else [v])))
    view = {"buffer": 0, "byteOffset": offset, "byteLength": len(blob) - offset}
    if target:
        view["target"] = target
    views.append(view)
    acc = {"bufferView": len(views) - 1, "componentType": comp, "count": count, "type": kind}
    if minmax:
        width = len(values[0]) if isinstance(values[0], (list, tuple)) else 1
        cols = [[(v if isinstance(v, (list, tuple)) else [v])[i] for v in values] for i in range(width)]
        acc["min"] = [min(c) for c in cols]
        acc["max"] = [max(c) for c in cols]
    accessors.append(acc)
    return len(accessors) - 1


cube_pos = add(positions, "3f", len(positions), "VEC3", target=34962, minmax=True)
cube_nrm = add(normals, "3f", len(normals), "VEC3", target=34962)
cube_idx = add(indices, "H", len(indices), "SCALAR", comp=5123, target=34963)
floor_pos = add(floor_p, "3f", 4, "VEC3", target=34962, minmax=True)
floor_nrm = add(floor_n, "3f", 4, "VEC3", target=34962)
floor_idx = add(floor_i, "H", 6, "SCALAR", comp=5123, target=34963)

# bounce: keys at 0, 0.5, 1 s; each key is (in-tangent, value, out-tangent), in units per second.
bounce_t = add([0.0, 0.5, 1.0], "f", 3, "SCALAR", minmax=True)
bounce_v = add(
    [[0, 0, 0], [0, 0.5, 0], [0, 6, 0],
     [0, 0, 0], [0, 1.75, 0], [0, 0, 0],
     [0, -6, 0], [0, 0.5, 0], [0, 0, 0]],
    "3f", 9, "VEC3")
spin_t = add([0.0, 1.0, 2.0, 3.0, 4.0], "f", 5, "SCALAR", minmax=True)
spin_v = add([[0, math.sin(a / 2), 0, math.cos(a / 2)] for a in
              (0, math.pi / 2, math.pi, 3 * math.pi / 2, 2 * math.pi)], "4f", 5, "VEC4")
pulse_t = add([0.0, 0.5, 1.0], "f", 3, "SCALAR", minmax=True)
pulse_v = add([[1, 1, 1], [1.25, 1.25, 1.25], [1, 1, 1]], "3f", 3, "VEC3")


def clip(name, path, t, v, interp):
    return {"name": name,
            "channels": [{"sampler": 0, "target": {"node": 0, "path": path}}],
            "samplers": [{"input": t, "output": v, "interpolation": interp}]}


gltf = {
    "asset": {"version": "2.0", "generator": "assets/models/generate.py"},
    "scene": 0,
    "scenes": [{"nodes": [0, 1]}],
    "nodes": [
        {"name": "cube", "mesh": 0, "translation": [0, 0.5, 0]},
        {"name": "floor", "mesh": 1},
    ],
    "meshes": [
        {"name": "cube", "primitives": [{"attributes": {"POSITION": cube_pos, "NORMAL": cube_nrm},
                                          "indices": cube_idx, "material": 0}]},
        {"name": "floor", "primitives": [{"attributes": {"POSITION": floor_pos, "NORMAL": floor_nrm},
                                           "indices": floor_idx, "material": 1}]},
    ],
    "materials": [
        {"name": "red", "pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.15, 0.1, 1],
                                                  "metallicFactor": 0, "roughnessFactor": 0.4}},
        {"name": "floor", "pbrMetallicRoughness": {"baseColorFactor": [0.6, 0.6, 0.6, 1],
                                                    "metallicFactor": 0, "roughnessFactor": 0.9}},
    ],
    "animations": [
        clip("bounce", "translation", bounce_t, bounce_v, "CUBICSPLINE"),
        clip("spin", "rotation", spin_t, spin_v, "LINEAR"),
        clip("pulse", "scale", pulse_t, pulse_v, "STEP"),
    ],
    "accessors": accessors,
    "bufferViews": views,
    "buffers": [{"byteLength": len(blob),
                 "uri": "data:application/octet-stream;base64," + base64.b64encode(bytes(blob)).decode()}],
}
out = os.path.join(os.path.dirname(os.path.abspath(__file__)), "animated.gltf")
with open(out, "w") as f:
    json.dump(gltf, f, indent=1)
    f.write("\n")
print("wrote", out)
