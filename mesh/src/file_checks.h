// Checks of a mesh file's bytes before Assimp reads them (internal to shadelab::mesh).
// Assimp 5.2.5 turns some malformed files into silently wrong meshes or into a crash or a
// hang (docs/robustness.md has what was found): a PLY header
// without end_header loops forever, a truncated binary PLY crashes, a truncated ASCII PLY
// repeats its last face, a glTF face with an out-of-range index is dropped, deeply nested
// glTF JSON overflows the stack, a UTF-8 byte-order mark loses an OBJ's first vertex and a
// `v` line with two coordinates swallows the next line. These checks read the structure
// (counts, indices, lengths; not the values) and throw shadelab::Error "NAME: problem",
// with the line or element where there is one, so Assimp only sees well-formed files.
// They also count the triangles the file's faces make, which load_mesh compares with what
// Assimp produced.
#pragma once

#include <cstdint>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "shadelab/core/types.h"

namespace shadelab::detail {

// Throws shadelab::Error "NAME: PARTS...", the form of every load_mesh error.
template <class... Parts>
[[noreturn]] void fail(const std::string& name, const Parts&... parts) {
  std::ostringstream message;
  message << name << ": ";
  (message << ... << parts);
  throw Error(message.str());
}

// A file a glTF document names by URI: buffers[i].uri or images[i].uri, data: URIs aside.
struct GltfReference {
  std::string field;  // "buffers[0].uri"
  std::string uri;    // as the file spells it
  // The URI percent-decoded (RFC 3986, section 2.1): the file's name relative to the
  // model's folder. Assimp 5.2.5 opens the URI as spelt, without decoding it.
  std::string path;
};

struct FileFacts {
  uint64_t triangles = 0;  // n - 2 per n-sided face, over the whole file
  // The vertices Assimp makes of the file before load_mesh merges any: PLY's vertex
  // element, glTF's POSITION accessors, one per face corner for OBJ. With the triangles,
  // a lower bound of the import's memory, checked against the budget before it runs.
  uint64_t vertices = 0;
  // glTF only: the triangles of each primitive, in the order meshes[i].primitives[j],
  // which is the order of Assimp's meshes.
  std::vector<uint64_t> primitive_triangles;
  // glTF only: the files the document names, for load_mesh to confine and to give Assimp.
  std::vector<GltfReference> references;
};

// `name` is how messages name the file. Each throws shadelab::Error on the first problem.
// OBJ: faces of >= 3 corners whose v/vt/vn indices (1-based, or negative: relative) name
// existing entries, either every corner with a normal or none, no points or lines, 3
// coordinates per v and vn, no byte-order mark, at least one face.
FileFacts check_obj(std::string_view text, const std::string& name);
// PLY: a complete header (ply, format, element, property, end_header) with a vertex element
// holding x, y, z and a face element holding vertex_indices; a body holding every item the
// header declares (ASCII: one line per item with enough numbers; binary: enough bytes);
// faces of >= 3 vertices with indices below the vertex count.
FileFacts check_ply(std::string_view bytes, const std::string& name);
// glTF 2.0 JSON: well-formed, nested at most kMaxJsonNesting deep, version 2.x, triangle
// primitives whose accessors exist, buffer and image URIs that are strings with valid
// percent-encodings and no NUL byte.
FileFacts check_gltf(std::string_view json, const std::string& name);
// GLB: a version 2 header whose length is the file's, chunks inside the file, the first
// one JSON (checked as check_gltf does).
FileFacts check_glb(std::string_view bytes, const std::string& name);

// glTF's own structure nests 7 deep (root, meshes, mesh, primitives, primitive, attributes,
// value); 256 leaves room for any "extras" while keeping Assimp's recursive JSON parser
// far from a thread's stack limit (200,000 levels crash it).
inline constexpr int kMaxJsonNesting = 256;

}  // namespace shadelab::detail
