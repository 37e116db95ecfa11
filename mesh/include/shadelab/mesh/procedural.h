// Built-in procedural meshes: indexed triangle lists with per-vertex positions and
// normals, counter-clockwise seen from outside (GL's default front face).
#pragma once

#include <cstdint>
#include <vector>

#include "shadelab/pipeline/vertex_input.h"

namespace shadelab {

struct Mesh {
  std::vector<float> positions;   // xyz per vertex
  std::vector<float> normals;     // xyz per vertex, unit length
  std::vector<uint32_t> indices;  // three per triangle

  uint32_t vertex_count() const { return uint32_t(positions.size() / 3); }
  uint32_t triangle_count() const { return uint32_t(indices.size() / 3); }

  // Attribute 0: position, attribute 1: normal. The spans borrow this mesh's storage.
  std::vector<VertexAttribute> attributes() const;
};

// A UV sphere of `stacks` bands from pole to pole and `slices` around the axis (y):
// 2 * slices * (stacks - 1) triangles. Throws shadelab::Error for stacks < 2 or slices < 3.
Mesh make_uv_sphere(float radius, uint32_t stacks, uint32_t slices);

// The sphere whose triangle count is closest to `triangles`, with stacks == slices.
Mesh make_uv_sphere_with_triangles(float radius, uint32_t triangles);

}  // namespace shadelab
