// Mesh attributes, unweld() and bounds(): see mesh.h.
#include "shadelab/mesh/mesh.h"

#include <sstream>
#include <string>

#include <glm/common.hpp>

#include "shadelab/core/memory_budget.h"
#include "shadelab/core/types.h"

namespace shadelab {

std::vector<VertexAttribute> Mesh::attributes() const {
  std::vector<VertexAttribute> attributes = {VertexAttribute{positions, 3},
                                             VertexAttribute{normals, 3}};
  if (!corner_barycentrics.empty()) attributes.push_back(VertexAttribute{corner_barycentrics, 3});
  return attributes;
}

uint64_t mesh_bytes(uint64_t vertices, uint64_t triangles, bool corner_barycentrics) {
  const uint64_t floats_per_vertex = corner_barycentrics ? 9 : 6;
  return vertices * floats_per_vertex * sizeof(float) + triangles * 3 * sizeof(uint32_t);
}

Mesh unweld(const Mesh& mesh) {
  const uint64_t corners = mesh.indices.size();
  if (corners > kMaxMeshVertices) {
    std::ostringstream message;
    message << "unweld of a mesh with " << mesh.triangle_count() << " triangles: " << corners
            << " vertices exceed the limit of " << kMaxMeshVertices;
    throw Error(message.str());
  }
  check_memory_budget(mesh_bytes(corners, mesh.triangle_count(), true),
                      "unweld of a mesh with " + std::to_string(mesh.triangle_count()) +
                          " triangles (" + std::to_string(corners) + " vertices)");
  const bool has_normals = !mesh.normals.empty();
  if (has_normals && mesh.normals.size() != mesh.positions.size()) {
    std::ostringstream message;
    message << "unweld: the mesh has " << mesh.positions.size() << " position floats but "
            << mesh.normals.size() << " normal floats";
    throw Error(message.str());
  }
  Mesh out;
  out.positions.reserve(3 * corners);
  if (has_normals) out.normals.reserve(3 * corners);
  out.corner_barycentrics.reserve(3 * corners);
  out.indices.reserve(corners);
  for (uint64_t corner = 0; corner < corners; ++corner) {
    const uint32_t source = mesh.indices[corner];
    if (source >= mesh.vertex_count()) {
      std::ostringstream message;
      message << "unweld: index " << corner << " is " << source << " but the mesh has "
              << mesh.vertex_count() << " vertices";
      throw Error(message.str());
    }
    const float* position = &mesh.positions[3 * size_t(source)];
    out.positions.insert(out.positions.end(), position, position + 3);
    if (has_normals) {
      const float* normal = &mesh.normals[3 * size_t(source)];
      out.normals.insert(out.normals.end(), normal, normal + 3);
    }
    const uint64_t which = corner % 3;
    out.corner_barycentrics.insert(
        out.corner_barycentrics.end(),
        {which == 0 ? 1.0f : 0.0f, which == 1 ? 1.0f : 0.0f, which == 2 ? 1.0f : 0.0f});
    out.indices.push_back(uint32_t(corner));
  }
  return out;
}

Bounds bounds(const Mesh& mesh) {
  if (mesh.vertex_count() == 0) throw Error("bounds of a mesh without vertices");
  Bounds result{glm::vec3(mesh.positions[0], mesh.positions[1], mesh.positions[2]),
                glm::vec3(mesh.positions[0], mesh.positions[1], mesh.positions[2])};
  for (size_t i = 0; i < size_t(mesh.vertex_count()); ++i) {
    const glm::vec3 p(mesh.positions[3 * i], mesh.positions[3 * i + 1], mesh.positions[3 * i + 2]);
    result.min = glm::min(result.min, p);
    result.max = glm::max(result.max, p);
  }
  return result;
}

}  // namespace shadelab
