# Generates assets/scenes/cornell/*.gltf: the Cornell box's geometry (Cornell University's
# measured data, in metres: the numbers times 0.001 in f32, as radiant computes them), one
# file per material, positions only (radiant computes angle-weighted normals, as for any glTF
# mesh without them).
import base64, json, os, struct
import numpy as np
s = np.float32(0.001)
def scale(p): return [float(np.float32(c) * s) for c in p]
def quad(v): return ([scale(p) for p in v], [0, 1, 2, 0, 2, 3])
def block(top, h):
    up = lambda xz: scale([xz[0], h, xz[1]])
    down = lambda xz: scale([xz[0], 0.0, xz[1]])
    faces = [[up(t) for t in top]]
    for i in range(4):
        j = (i + 1) % 4
        faces.append([up(top[i]), down(top[i]), down(top[j]), up(top[j])])
    p, idx = [], []
    for f in faces:
        k = len(p); p += f; idx += [k, k + 1, k + 2, k, k + 2, k + 3]
    return (p, idx)
parts = {
  "walls": [("floor", quad([[552.8,0,0],[0,0,0],[0,0,559.2],[549.6,0,559.2]])),
            ("ceiling", quad([[556,548.8,0],[556,548.8,559.2],[0,548.8,559.2],[0,548.8,0]])),
            ("back wall", quad([[549.6,0,559.2],[0,0,559.2],[0,548.8,559.2],[556,548.8,559.2]]))],
  "green": [("green wall", quad([[0,0,559.2],[0,0,0],[0,548.8,0],[0,548.8,559.2]]))],
  "red": [("red wall", quad([[552.8,0,0],[549.6,0,559.2],[556,548.8,559.2],[556,548.8,0]]))],
  "lamp": [("lamp", quad([[343,548.3,227],[343,548.3,332],[213,548.3,332],[213,548.3,227]]))],
  "blocks": [("short block", block([[130,65],[82,225],[240,272],[290,114]], 165.0)),
            ("tall block", block([[423,247],[265,296],[314,456],[472,406]], 330.0))],
}
for name, meshes in parts.items():
    buf = b""; views = []; accessors = []; gmeshes = []; nodes = []
    for (mname, (pos, idx)) in meshes:
        pb = struct.pack("<%df" % (3 * len(pos)), *[c for p in pos for c in p])
        ib = struct.pack("<%dI" % len(idx), *idx)
        lo = [min(p[i] for p in pos) for i in range(3)]; hi = [max(p[i] for p in pos) for i in range(3)]
        # f32 bounds: the values are f32 already, so min/max are exact.
        views.append({"buffer": 0, "byteOffset": len(buf), "byteLength": len(pb), "target": 34962}); buf += pb
        accessors.append({"bufferView": len(views) - 1, "componentType": 5126, "count": len(pos), "type": "VEC3", "min": lo, "max": hi})
        views.append({"buffer": 0, "byteOffset": len(buf), "byteLength": len(ib), "target": 34963}); buf += ib
        accessors.append({"bufferView": len(views) - 1, "componentType": 5125, "count": len(idx), "type": "SCALAR"})
        gmeshes.append({"name": mname, "primitives": [{"attributes": {"POSITION": len(accessors) - 2}, "indices": len(accessors) - 1}]})
        nodes.append({"name": mname, "mesh": len(gmeshes) - 1})
    doc = {"asset": {"version": "2.0", "generator": "radiant: the Cornell box (assets/scenes/cornell/README.md)"},
           "scene": 0, "scenes": [{"nodes": list(range(len(nodes)))}], "nodes": nodes, "meshes": gmeshes,
           "accessors": accessors, "bufferViews": views,
           "buffers": [{"byteLength": len(buf), "uri": "data:application/octet-stream;base64," + base64.b64encode(buf).decode()}]}
    open(os.path.join(os.path.dirname(os.path.abspath(__file__)), f"{name}.gltf"), "w").write(json.dumps(doc, indent=1) + "\n")
# The camera of ../cornell.toml: 278, 273, -800 looking along +z, as these f32 products.
print("eye", scale([278, 273, -800]), "target", scale([278, 273, -799]))
