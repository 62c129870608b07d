#!/usr/bin/env python3
"""Writes the hand-made glTF fixtures of tests/test_gltf.cpp and seeds of
tests/fuzz (fuzz_gltf). Run from anywhere; the files are committed, this is
how they were made:
  lights.gltf    ground quad + floating card, a camera, KHR_lights_punctual
                 point, spot and directional lights, KHR_materials_transmission/ior
  materials.gltf four quads whose materials test the mirror rule, and one
                 with a base-colour texture (ignored)
  points.gltf    only a POINTS primitive: no triangles
  ../../fuzz/corpus/gltf/{lights.gltf,quad.glb,points.gltf,external.gltf}
                 (external.gltf reads b.bin, which fuzz_gltf writes beside it)
"""
import base64, json, os, struct

HERE = os.path.dirname(os.path.abspath(__file__))
SEEDS = os.path.join(HERE, '..', '..', 'fuzz', 'corpus', 'gltf')


def quad(y, half, dx=0.0):
    return [(-half + dx, y, -half), (half + dx, y, -half), (half + dx, y, half), (-half + dx, y, half)]


def build(quads, extra):
    """quads: list of (positions, material or None, mode[, node extras]); one mesh and node each."""
    buf = b''
    views, accessors, meshes, nodes = [], [], [], []
    for i, (pos, mat, mode, *node_extra) in enumerate(quads):
        p = b''.join(struct.pack('<3f', *v) for v in pos)
        views.append({"buffer": 0, "byteOffset": len(buf), "byteLength": len(p)})
        lo = [min(v[k] for v in pos) for k in range(3)]
        hi = [max(v[k] for v in pos) for k in range(3)]
        accessors.append({"bufferView": len(views) - 1, "componentType": 5126, "count": len(pos),
                          "type": "VEC3", "min": lo, "max": hi})
        buf += p
        prim = {"attributes": {"POSITION": len(accessors) - 1}, "mode": mode}
        if mode == 4:
            ib = b''.join(struct.pack('<H', k) for k in [0, 2, 1, 0, 3, 2])
            views.append({"buffer": 0, "byteOffset": len(buf), "byteLength": len(ib)})
            accessors.append({"bufferView": len(views) - 1, "componentType": 5123, "count": 6,
                              "type": "SCALAR"})
            buf += ib
            prim["indices"] = len(accessors) - 1
        if mat is not None:
            prim["material"] = mat
        meshes.append({"name": f"mesh{i}", "primitives": [prim]})
        nodes.append({"name": f"node{i}", "mesh": i, **(node_extra[0] if node_extra else {})})
    d = {"asset": {"version": "2.0", "generator": "lmm tests/data/gltf/make_fixtures.py"},
         "scene": 0, "scenes": [{"nodes": list(range(len(nodes)))}], "nodes": nodes,
         "meshes": meshes, "accessors": accessors, "bufferViews": views}
    for k, v in extra.items():
        if k == "nodes":
            for n in v:
                d["scenes"][0]["nodes"].append(len(d["nodes"]))
                d["nodes"].append(n)
        else:
            d[k] = v
    return d, buf


def embed(d, buf):
    d = dict(d)
    d["buffers"] = [{"byteLength": len(buf),
                     "uri": "data:application/octet-stream;base64," + base64.b64encode(buf).decode()}]
    return json.dumps(d, indent=1) + '\n'


def glb(d, buf):
    d = dict(d)
    d["buffers"] = [{"byteLength": len(buf)}]
    j = json.dumps(d, separators=(',', ':')).encode()
    j += b' ' * (-len(j) % 4)
    b = buf + b'\0' * (-len(buf) % 4)
    body = struct.pack('<I4s', len(j), b'JSON') + j + struct.pack('<I4s', len(b), b'BIN\0') + b
    return struct.pack('<4sII', b'glTF', 2, 12 + len(body)) + body


def write(path, data):
    with open(path, 'wb' if isinstance(data, bytes) else 'w') as f:
        f.write(data)


lights, lights_buf = build(
    [(quad(0, 2), 0, 4), (quad(1, 0.5), 1, 4, {"translation": [0, 0.5, 0]})],
    {"extensionsUsed": ["KHR_lights_punctual", "KHR_materials_transmission", "KHR_materials_ior"],
     "nodes": [
         {"name": "cam", "camera": 0, "translation": [0, 3, 6],
          "rotation": [-0.2588190451, 0, 0, 0.9659258263]},
         {"name": "bulb", "translation": [0, 5, 0], "extensions": {"KHR_lights_punctual": {"light": 0}}},
         {"name": "spot", "translation": [3, 5, 0], "extensions": {"KHR_lights_punctual": {"light": 1}}},
         {"name": "sun", "rotation": [-0.7071067812, 0, 0, 0.7071067812],
          "extensions": {"KHR_lights_punctual": {"light": 2}}}],
     "cameras": [{"type": "perspective", "perspective": {"yfov": 0.8, "aspectRatio": 1.5, "znear": 0.1}}],
     "extensions": {"KHR_lights_punctual": {"lights": [
         {"type": "point", "color": [1, 0.5, 0.25], "intensity": 20},
         {"type": "spot", "color": [1, 1, 1], "intensity": 10, "spot": {"outerConeAngle": 0.5}},
         {"type": "directional", "color": [1, 1, 1], "intensity": 5}]}},
     "materials": [
         {"name": "floor", "pbrMetallicRoughness": {"baseColorFactor": [0.2, 0.4, 0.6, 1],
                                                     "metallicFactor": 0.0, "roughnessFactor": 1.0}},
         {"name": "glass", "pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1, 1],
                                                     "metallicFactor": 0.0, "roughnessFactor": 0.0},
          "extensions": {"KHR_materials_transmission": {"transmissionFactor": 0.75},
                         "KHR_materials_ior": {"ior": 1.33}}}]})
write(os.path.join(HERE, 'lights.gltf'), embed(lights, lights_buf))
write(os.path.join(SEEDS, 'lights.gltf'), embed(lights, lights_buf))

def pbr(name, base, metallic, roughness, **more):
    m = {"name": name, "pbrMetallicRoughness": {"baseColorFactor": base + [1], "metallicFactor": metallic,
                                                 "roughnessFactor": roughness}}
    m["pbrMetallicRoughness"].update(more)
    return m

mats, mats_buf = build(
    [(quad(0, 0.4, 2.0 * i), i, 4) for i in range(5)],
    {"materials": [pbr("mirror", [0.9, 0.8, 0.7], 1.0, 0.05),
                   pbr("edge", [0.5, 0.5, 0.5], 0.9, 0.1),
                   pbr("rough_metal", [0.9, 0.8, 0.7], 1.0, 0.2),
                   pbr("plastic", [0.1, 0.6, 0.2], 0.5, 0.0),
                   pbr("textured", [1.0, 1.0, 1.0], 0.0, 1.0, baseColorTexture={"index": 0})],
     "textures": [{"source": 0}], "images": [{"uri": "no-such-image.png"}]})
write(os.path.join(HERE, 'materials.gltf'), embed(mats, mats_buf))

pts, pts_buf = build([(quad(0, 1), None, 0)], {})
write(os.path.join(HERE, 'points.gltf'), embed(pts, pts_buf))
write(os.path.join(SEEDS, 'points.gltf'), embed(pts, pts_buf))

q, q_buf = build([(quad(0, 1), None, 4)], {})
write(os.path.join(SEEDS, 'quad.glb'), glb(q, q_buf))

# The quad of fuzz_gltf's b.bin: 4 float vertices, then 6 16-bit indices.
ext = {"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
       "nodes": [{"mesh": 0, "translation": [1, 2, 3]}],
       "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
       "buffers": [{"byteLength": 64, "uri": "b.bin"}],
       "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 48},
                       {"buffer": 0, "byteOffset": 48, "byteLength": 12}],
       "accessors": [{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3",
                      "min": [0, 0, 0], "max": [1, 1, 0]},
                     {"bufferView": 1, "componentType": 5123, "count": 6, "type": "SCALAR"}]}
write(os.path.join(SEEDS, 'external.gltf'), json.dumps(ext, indent=1) + '\n')
