// load_mesh: a Mesh (mesh.h) from a Wavefront OBJ, PLY (ASCII or binary) or glTF 2.0
// (.gltf, .glb) file, read with Assimp (linked privately: this header needs none of it).
//
// What it guarantees, so that primitive ids and vertex ids can be traced to the file:
// - Face order: triangle i is the file's face i. A polygon of n sides becomes n - 2
//   triangles (Assimp's triangulation, which may not be a fan from its first corner) in
//   its place, so faces after it move down by n - 3. Assimp's reordering steps (cache
//   locality, sorting by type) are never run, and the triangles Assimp produced are
//   counted against the file's faces: a file whose faces Assimp would drop is an error.
// - Vertices: PLY and glTF keep the file's vertices in the file's order (vertex i is
//   vertex i of the file). Assimp expands OBJ to three vertices per face; load_mesh then
//   merges corners whose position and normal are bit-identical, in order of first
//   appearance, so each distinct file vertex is one vertex, shaded once. gl_VertexID then
//   numbers OBJ vertices by first appearance in the faces, not by `v` line.
// - Scenes: meshes are concatenated in node order (depth first, parent before children,
//   children in file order), each node's meshes in its order; a mesh that several nodes
//   name appears once per node. Each copy is transformed by its node's global transform
//   (normals by the inverse transpose, then normalized; neither is touched where the
//   transform is the identity, so file values stay bit-exact), and where that transform
//   mirrors, the last two corners of each triangle swap so front faces stay
//   counter-clockwise. Meshes no node names are not loaded.
// - Normals: the file's, as stored (not renormalized). A mesh without normals gets smooth
//   area-weighted ones: per vertex, the normalized sum of the unnormalized cross products
//   (b - a) x (c - a) of its triangles, in double precision; (0, 1, 0) where that sum is
//   zero (no triangle with area touches the vertex).
// - Validity: positions and normals finite, every index below vertex_count(), at least one
//   triangle, within kMaxMeshVertices and kMaxMeshTriangles.
// Values are Assimp's: its OBJ and ASCII PLY number parser is not correctly rounded, so a
// coordinate can be 1 ulp from the nearest float to the decimal text.
//
// Errors: shadelab::Error with a one-line message "PATH: problem", naming the line, face,
// element or JSON position where known: a missing, unreadable or empty file, an unknown
// extension, malformed or truncated contents, indices out of range, no triangles. The
// checks in front of Assimp also stop the cases where Assimp 5.2 would hang, crash or
// silently misread (mesh/src/file_checks.h). Files the model refers to (glTF buffer and
// image URIs, percent-decoded as RFC 3986 spells them; OBJ mtllib lines) are read only from
// the model's own folder and below, and from the folders MeshLoadOptions::reference_folders
// adds; a reference outside them (`../` however encoded, an absolute path, a link out) is an
// error naming it, and so is a URI with a malformed percent-encoding.
//
// Resources: the import runs in a process of its own, shadelab-import (unless
// MeshLoadOptions says otherwise), so that a file that makes Assimp crash, loop or
// allocate without bound ends in an error instead: the helper is stopped past
// MeshLoadOptions::time_limit or once it holds more memory than the budget allows
// (shadelab/core/memory_budget.h). Before the import, the vertices and triangles the file
// declares are checked against the budget.
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <vector>

#include "shadelab/api.h"
#include "shadelab/mesh/mesh.h"

SHADELAB_API_BEGIN

namespace shadelab {

struct MeshLoadOptions {
  // Folders, besides the model's own, whose files (and everything below them) the model
  // may refer to: a user's explicit permission, e.g. a shared texture folder. "/" allows
  // every file.
  std::vector<std::filesystem::path> reference_folders;
  // Import in the shadelab-import process (the default). In-process is for a debugger or a fuzzer,
  // which want to see Assimp's crash where it happens; it has no time or memory bound.
  bool isolate_import = true;
  // Wall time the isolated import may take. A minute is about 60 times what the 871k-
  // triangle dragon's PLY takes here.
  std::chrono::milliseconds time_limit{60'000};
  // Bytes the caller already holds against the memory budget (a scene's framebuffer and
  // earlier meshes): the mesh may use the rest.
  uint64_t memory_in_use = 0;
};

// Reads `path`, choosing the format by its extension (case-insensitive): .obj, .ply,
// .gltf, .glb. The file must not change while it loads (it is read twice: checked, then
// imported).
Mesh load_mesh(const std::filesystem::path& path, const MeshLoadOptions& options = {});

}  // namespace shadelab

SHADELAB_API_END
