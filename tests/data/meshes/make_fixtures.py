#!/usr/bin/env python3
"""Writes the binary mesh fixtures of this folder (binary PLY, glTF with embedded or separate
buffers, GLB).

The text fixtures (*.obj, the ASCII *.ply, malformed.gltf, quad.stl) are written by hand;
these are generated because their payload is float32/uint16 bytes. Run from this folder:
python3 make_fixtures.py. tests/test_mesh.cpp computes the same float32 values from the
same decimals, so a change here must be made there too.
"""
import base64
import json
import struct

# A unit quad at z = 0.5 with positions and normals that are not exact in decimal, so a loader
# that round-trips them through text or renormalizes them changes their bits.
POSITIONS = [(0.1, 0.2, 0.5), (1.1, 0.2, 0.5), (1.1, 1.2, 0.5), (0.1, 1.2, 0.5)]
NORMALS = [(0.0, 0.0, 1.0), (0.1, 0.0, 0.995), (0.1, 0.1, 0.99), (0.0, 0.1, 0.995)]
QUAD_TRIANGLES = [0, 1, 2, 0, 2, 3]


def f32(values):
    return struct.pack("<%df" % len(values), *values)


def flat(rows):
    return [value for row in rows for value in row]


def binary_ply(path, truncate_by=0):
    header = (
        "ply\nformat binary_little_endian 1.0\ncomment quad: one 4-sided face\n"
        "element vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
        "property float nx\nproperty float ny\nproperty float nz\n"
        "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
    ).encode()
    body = b"".join(f32(p + n) for p, n in zip(POSITIONS, NORMALS))
    body += struct.pack("<B4i", 4, 0, 1, 2, 3)
    data = header + body
    with open(path, "wb") as out:
        out.write(data[: len(data) - truncate_by])


def gltf_quad(accessor_count=4):
    """The quad as glTF JSON plus its buffer: positions, normals, then uint16 indices."""
    buffer = f32(flat(POSITIONS)) + f32(flat(NORMALS)) + struct.pack("<6H", *QUAD_TRIANGLES)
    document = {
        "asset": {"version": "2.0", "generator": "shadelab tests/data/meshes/make_fixtures.py"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1}, "indices": 2}]}],
        "buffers": [{"byteLength": len(buffer)}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 48},
            {"buffer": 0, "byteOffset": 48, "byteLength": 48},
            {"buffer": 0, "byteOffset": 96, "byteLength": 12},
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": accessor_count, "type": "VEC3",
             "min": [0.1, 0.2, 0.5], "max": [1.1, 1.2, 0.5]},
            {"bufferView": 1, "componentType": 5126, "count": accessor_count, "type": "VEC3"},
            {"bufferView": 2, "componentType": 5123, "count": 6, "type": "SCALAR"},
        ],
    }
    return document, buffer


def write_gltf(path, document, buffer):
    document["buffers"][0]["uri"] = (
        "data:application/octet-stream;base64," + base64.b64encode(buffer).decode())
    with open(path, "w") as out:
        json.dump(document, out, indent=1)
        out.write("\n")


def write_gltf_referring(path, document, buffer, uri, buffer_path):
    """The document with its buffer in the file `buffer_path`, which it names by `uri`."""
    document["buffers"][0]["uri"] = uri
    with open(buffer_path, "wb") as out:
        out.write(buffer)
    with open(path, "w") as out:
        json.dump(document, out, indent=1)
        out.write("\n")


def write_glb(path, document, buffer):
    text = json.dumps(document).encode()
    text += b" " * (-len(text) % 4)
    buffer += b"\0" * (-len(buffer) % 4)
    chunks = struct.pack("<II", len(text), 0x4E4F534A) + text
    chunks += struct.pack("<II", len(buffer), 0x004E4942) + buffer
    with open(path, "wb") as out:
        out.write(struct.pack("<III", 0x46546C67, 2, 12 + len(chunks)) + chunks)


def scene_gltf():
    """Two meshes placed by four nodes, to check node order and transforms.

    mesh 0: a triangle with normals, not indexed; mesh 1: a triangle without normals.
    Scene nodes 0 (mesh 0), 1 (mesh 1, translated by +10 x, with child 2: mesh 0 turned
    90 degrees about x) and 3 (mesh 0 mirrored in x).
    """
    triangle = [(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0)]
    up = [(0.0, 0.0, 1.0)] * 3
    flat_triangle = [(0.0, 0.0, 0.0), (2.0, 0.0, 0.0), (0.0, 0.0, -2.0)]  # faces +y
    buffer = f32(flat(triangle)) + f32(flat(up)) + f32(flat(flat_triangle))
    half_turn = 0.5 ** 0.5
    document = {
        "asset": {"version": "2.0", "generator": "shadelab tests/data/meshes/make_fixtures.py"},
        "scene": 0,
        "scenes": [{"nodes": [0, 1, 3]}],
        "nodes": [
            {"mesh": 0},
            {"mesh": 1, "translation": [10.0, 0.0, 0.0], "children": [2]},
            {"mesh": 0, "rotation": [half_turn, 0.0, 0.0, half_turn]},
            {"mesh": 0, "scale": [-1.0, 1.0, 1.0]},
        ],
        "meshes": [
            {"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1}}]},
            {"primitives": [{"attributes": {"POSITION": 2}}]},
        ],
        "buffers": [{"byteLength": len(buffer)}],
        "bufferViews": [{"buffer": 0, "byteOffset": 36 * i, "byteLength": 36} for i in range(3)],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
             "min": [0.0, 0.0, 0.0], "max": [1.0, 1.0, 0.0]},
            {"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC3"},
            {"bufferView": 2, "componentType": 5126, "count": 3, "type": "VEC3",
             "min": [0.0, 0.0, -2.0], "max": [2.0, 0.0, 0.0]},
        ],
    }
    return document, buffer


def out_of_range_gltf():
    """The quad with its last index 7 of 4 vertices (Assimp drops that triangle)."""
    document, buffer = gltf_quad()
    return document, buffer[:96] + struct.pack("<6H", 0, 1, 2, 0, 2, 7)


binary_ply("quad_binary.ply")
binary_ply("truncated_binary.ply", truncate_by=6)
write_gltf("quad.gltf", *gltf_quad())
write_glb("quad.glb", *gltf_quad())
# The accessors claim 5 vertices; their buffer views hold 4.
write_gltf("short_buffer.gltf", *gltf_quad(accessor_count=5))
write_gltf("scene.gltf", *scene_gltf())
write_gltf("out_of_range.gltf", *out_of_range_gltf())
# glTF URIs are RFC 3986: the file on disk has spaces, the URI spells each as %20.
write_gltf_referring("encoded_uri.gltf", *gltf_quad(), uri="quad%20with%20spaces.bin",
                     buffer_path="quad with spaces.bin")
