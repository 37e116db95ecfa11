#!/usr/bin/python3
"""Writes the bad-input catalogue: every file here and catalogue.json, which says for each
what is wrong with it and what its error must say. tests/test_bad_input_catalogue.cpp runs
every loader and the command line over each (and over the cases too large or too odd to
check in, which it makes itself: deeply nested JSON, non-UTF-8 and dash-leading names).

Run it after changing a case: ./make_inputs.py (deterministic; the files are committed).
"""
import base64
import json
import random
import struct
from pathlib import Path

HERE = Path(__file__).resolve().parent
TRIANGLE = "v 0 0 0\nv 1 0 0\nv 0 1 0\n"
PLY_HEADER = ("ply\nformat ascii 1.0\nelement vertex {v}\nproperty float x\nproperty float y\n"
              "property float z\nelement face {f}\nproperty list uchar int vertex_indices\n"
              "end_header\n")
rng = random.Random(20261214)


def garbage(size):
    return bytes(rng.randrange(256) for _ in range(size))


def gltf(positions=None, indices=None, uri=None, count=3):
    """A one-triangle glTF whose buffer is `uri` or a data URI of the floats and indices."""
    if uri is None:
        data = struct.pack("<9f", *(positions or [0, 0, 0, 1, 0, 0, 0, 1, 0]))
        if indices is not None:
            data += struct.pack("<3H", *indices) + b"\0\0"
        uri = "data:application/octet-stream;base64," + base64.b64encode(data).decode()
    document = {
        "asset": {"version": "2.0"},
        "buffers": [{"uri": uri, "byteLength": 36 + (8 if indices is not None else 0)}],
        "bufferViews": [{"buffer": 0, "byteLength": 36}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": count, "type": "VEC3",
                       "min": [0, 0, 0], "max": [1, 1, 0]}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "nodes": [{"mesh": 0}], "scenes": [{"nodes": [0]}], "scene": 0}
    if indices is not None:
        document["bufferViews"].append({"buffer": 0, "byteOffset": 36, "byteLength": 6})
        document["accessors"].append({"bufferView": 1, "componentType": 5123, "count": 3,
                                      "type": "SCALAR"})
        document["meshes"][0]["primitives"][0]["indices"] = 1
    return json.dumps(document).encode()


def glb(json_chunk, declared_length=None, chunk_length=None):
    json_chunk += b" " * (-len(json_chunk) % 4)
    body = struct.pack("<I4s", chunk_length or len(json_chunk), b"JSON") + json_chunk
    length = declared_length or 12 + len(body)
    return struct.pack("<4sII", b"glTF", 2, length) + body


def scene(**fields):
    document = {"resolution": [32, 32], "objects": [{"mesh": {"procedural": "cube"}}]}
    document.update(fields)
    return json.dumps(document).encode()


# name: (bytes, what is wrong, the parts of the error message)
CASES = {
    # ---- OBJ ----
    "empty.obj": (b"", "an empty file", ["is empty"]),
    "garbage.obj": (garbage(512), "binary garbage", ["has no faces"]),
    "truncated.obj": ((TRIANGLE + "f 1 2").encode(), "cut off in its last face",
                      ["line 4", "face with 2 corners"]),
    "index_out_of_range.obj": ((TRIANGLE + "f 1 2 99\n").encode(), "a face index past the vertices",
                               ["vertex index 99", "the file has 3"]),
    "negative_index.obj": ((TRIANGLE + "f -1 -2 -9\n").encode(),
                           "a relative index before the first vertex",
                           ["line 4", "relative vertex index -9"]),
    "nan.obj": (("v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").encode(), "a NaN coordinate",
                ["line 1", "'nan' is not a number"]),
    "inf.obj": (("v 0 0 0\nv 1e999 0 0\nv 0 1 0\nf 1 2 3\n").encode(),
                "a coordinate past the float range", ["vertex 1 has a non-finite position"]),
    "reference_outside.obj": (("mtllib ../outside.mtl\nusemtl red\n" + TRIANGLE + "f 1 2 3\n")
                              .encode(), "a material library outside the model's folder",
                              ["outside.mtl", "outside the model's folder"]),
    # ---- PLY ----
    "header_never_ends.ply": (b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n",
                              "a header without end_header (Assimp loops forever)",
                              ["no end_header"]),
    "billion_vertices.ply": ((PLY_HEADER.format(v=1000000000, f=1) +
                              "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n").encode(),
                             "a header declaring 10^9 vertices the file does not hold",
                             ["declares 1000000000 vertices, more than the limit"]),
    "wrong_count.ply": ((PLY_HEADER.format(v=3, f=3) + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n").encode(),
                        "three faces declared, one given", ["1 of the 3 items of element face"]),
    "index_out_of_range.ply": ((PLY_HEADER.format(v=3, f=1) + "0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n")
                               .encode(), "a face index past the vertices",
                               ["vertex index 7 but the file has 3"]),
    "negative_index.ply": ((PLY_HEADER.format(v=3, f=1) + "0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n")
                           .encode(), "a negative face index", ["vertex index -1"]),
    "nan.ply": ((PLY_HEADER.format(v=3, f=1) + "nan nan nan\n1 0 0\n0 1 0\n3 0 1 2\n").encode(),
                "NaN coordinates", ["line 10", "'nan' is not a number"]),
    "garbage.ply": (b"ply\n" + garbage(512), "a PLY signature and then binary garbage",
                    ["line 2: unknown PLY header keyword", "\\x"]),
    "truncated_binary.ply": ((PLY_HEADER.replace("ascii", "binary_little_endian")
                              .format(v=3, f=1)).encode() + struct.pack("<9f", 0, 0, 0, 1, 0, 0,
                                                                        0, 1, 0) + b"\x03\0\0",
                             "a binary body cut off in its face (Assimp crashes)",
                             ["truncated", "element face"]),
    # ---- glTF and GLB ----
    "garbage.gltf": (garbage(512), "binary garbage", ["malformed glTF JSON"]),
    "truncated.gltf": (gltf()[:200], "JSON cut off", ["malformed glTF JSON"]),
    "index_out_of_range.gltf": (gltf(indices=[0, 1, 9]), "an index past the vertices "
                                "(Assimp drops the face)", ["has no faces", "out of range"]),
    "billion_count.gltf": (gltf(count=999999999), "an accessor counting 10^9 vertices in a "
                           "36-byte buffer", ["declares 999999999 vertices, more than the limit"]),
    "nan.gltf": (gltf(positions=[float("nan")] * 3 + [1, 0, 0, 0, 1, 0]), "NaN positions",
                 ["non-finite position"]),
    "reference_outside.gltf": (gltf(uri="../secret.bin"), "a buffer outside the model's folder",
                               ["secret.bin", "outside the model's folder"]),
    "truncated.glb": (glb(gltf())[:40], "a GLB cut off", ["the GLB header says"]),
    "chunk_overflow.glb": (glb(gltf(), chunk_length=0x7FFFFFF0), "a chunk claiming 2 GiB",
                           ["claims 2147483632 bytes"]),
    "garbage.glb": (garbage(512), "binary garbage", ["is not a GLB file"]),
    # ---- Scene files ----
    "empty.json": (b"", "an empty file", ["unexpected end of input"]),
    "garbage.json": (garbage(512), "binary garbage", ["parse error at line 1"]),
    "truncated.json": (scene()[:30], "JSON cut off", ["parse error at line 1", "column 31"]),
    "not_utf8.json": (b'{"caption": "caf\xe9", "objects": []}', "a string that is not UTF-8",
                      ["parse error", "ill-formed UTF-8"]),
    "wrong_type.json": (scene(resolution=["wide", 32]), "a string where a number belongs",
                        ["resolution"]),
    "negative_size.json": (scene(resolution=[-1, 32]), "a negative width", ["resolution"]),
    "huge_size.json": (scene(resolution=[1000000000, 32]), "a width past GL's 16384",
                       ["resolution"]),
    "infinite_value.json": (scene(lights=[{"Position": [1e999, 0, 0, 1]}])
                            .replace(b"Infinity", b"1e999"), "a light at infinity (1e999)",
                            ["1e999", "numbers must be finite"]),
    "huge_count.json": (scene(objects=[{"mesh": {"procedural": "sphere", "stacks": 4000000000,
                                                  "slices": 4000000000}}]),
                        "a sphere of 1.6e19 vertices", ["objects[0].mesh.stacks"]),
    "unknown_key.json": (scene(resolutoin=[64, 64]), "a misspelt key",
                         ["resolutoin", "unknown key"]),
    "missing_mesh.json": (scene(objects=[{"mesh": {"file": "no_such_mesh.obj"}}]),
                          "a mesh file that does not exist", ["no_such_mesh.obj", "no such file"]),
    "mesh_is_folder.json": (scene(objects=[{"mesh": {"file": "."}}]), "a folder as the mesh",
                            ["objects[0].mesh", "unknown extension"]),
    "bad_mesh.json": (scene(objects=[{"mesh": {"file": "truncated.obj"}}]),
                      "a mesh from this catalogue", ["truncated.obj", "line 4"]),
    "unknown_shader.json": (scene(objects=[{"mesh": {"procedural": "cube"},
                                            "shader": {"name": "toon"}}]),
                            "a shader no one registered", ["toon"]),
    "missing_plugin.json": (scene(plugins=["no_such_plugin.so"]), "a plugin that does not exist",
                            ["plugins[0]", "no_such_plugin.so", "no such plugin file"]),
    "garbage_plugin.json": (scene(plugins=["garbage.glb"]), "a plugin that is not a shared library",
                            ["plugins[0]", "garbage.glb", "invalid ELF header"]),
    "objects_not_array.json": (scene(objects={"mesh": "cube"}), "objects as an object",
                               ["objects"]),
}


# Scene files every command (render, crosscheck, probe) runs over: one per stage a scene
# fails in (JSON, keys, values, meshes, plugins). The others run through render alone, as
# the commands share the loading code and each run costs the program's half-second start.
EVERY_COMMAND = {"truncated.json", "unknown_key.json", "huge_size.json", "bad_mesh.json",
                 "garbage_plugin.json"}


def main():
    catalogue = {}
    for name, (contents, what, error) in CASES.items():
        (HERE / name).write_bytes(contents)
        commands = ["render", "crosscheck", "probe"] if name in EVERY_COMMAND else ["render"]
        catalogue[name] = {"what": what, "error": error, "commands": commands}
    (HERE / "catalogue.json").write_text(json.dumps(catalogue, indent=2) + "\n")


if __name__ == "__main__":
    main()
