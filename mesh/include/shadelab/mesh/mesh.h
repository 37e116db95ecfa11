// The mesh every source produces (procedural.h, load_mesh.h): an indexed triangle list
// with a position and a normal per vertex, drawn by binding attributes() and indices.
// Guarantees of the producers: positions finite, indices < vertex_count(), three indices
// per triangle in the order the source lists the triangles.
#pragma once

#include <cstdint>
#include <vector>

#include <glm/vec3.hpp>

#include "shadelab/api.h"
#include "shadelab/core/vertex_input.h"

SHADELAB_API_BEGIN

namespace shadelab {

// Limits on what the producers make. Indices and vertex_count() are uint32_t, and
// unweld() makes three vertices per triangle; 2^28 vertices (6 GiB of positions and
// normals) and 2^28 triangles keep every count and index, and 3 * triangles, inside
// 32 bits, far beyond any mesh a CPU rasterizer draws interactively.
inline constexpr uint64_t kMaxMeshVertices = uint64_t(1) << 28;
inline constexpr uint64_t kMaxMeshTriangles = uint64_t(1) << 28;

struct Mesh {
  std::vector<float> positions;   // xyz per vertex
  std::vector<float> normals;     // xyz per vertex, unit length (loaded files: as stored)
  std::vector<uint32_t> indices;  // three per triangle
  // xyz per vertex: the corner's barycentric coordinates (1,0,0), (0,1,0) or (0,0,1) in
  // its own triangle. Empty unless the mesh comes from unweld().
  std::vector<float> corner_barycentrics;

  uint32_t vertex_count() const { return uint32_t(positions.size() / 3); }
  uint32_t triangle_count() const { return uint32_t(indices.size() / 3); }

  // Attribute 0: position, 1: normal, and 2: corner_barycentrics when the mesh has them.
  // The spans borrow this mesh's storage.
  std::vector<VertexAttribute> attributes() const;
};

// The bytes a Mesh of this many vertices and triangles holds (positions, normals,
// indices; with corner barycentrics when asked): what the memory budget is checked against
// (shadelab/core/memory_budget.h).
uint64_t mesh_bytes(uint64_t vertices, uint64_t triangles, bool corner_barycentrics = false);

// The mesh with every triangle given its own three vertices: triangle i is vertices 3i,
// 3i + 1, 3i + 2, its corners in the source's order, each with the source corner's
// position and normal and corner_barycentrics (1,0,0), (0,1,0), (0,0,1). Interpolated,
// attribute 2 is then the fragment's barycentric coordinates (the debug views' input).
// Throws shadelab::Error when an index is out of range or the result would exceed
// kMaxMeshVertices or the memory budget.
Mesh unweld(const Mesh& mesh);

// Axis-aligned bounds of all vertices (referenced or not).
struct Bounds {
  glm::vec3 min, max;
};
// Throws shadelab::Error for a mesh without vertices, which has no bounds.
Bounds bounds(const Mesh& mesh);

}  // namespace shadelab

SHADELAB_API_END
