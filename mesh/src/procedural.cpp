#include "shadelab/mesh/procedural.h"

#include <cmath>
#include <numbers>
#include <sstream>

#include "shadelab/pipeline/types.h"

namespace shadelab {

std::vector<VertexAttribute> Mesh::attributes() const {
  return {VertexAttribute{positions, 3}, VertexAttribute{normals, 3}};
}

Mesh make_uv_sphere(float radius, uint32_t stacks, uint32_t slices) {
  if (stacks < 2 || slices < 3) {
    std::ostringstream message;
    message << "UV sphere with " << stacks << " stacks and " << slices
            << " slices; it needs at least 2 stacks and 3 slices";
    throw Error(message.str());
  }
  Mesh mesh;
  // Rings 1 .. stacks-1 share vertices; each pole is a single vertex.
  const uint32_t rings = stacks - 1;
  mesh.positions.reserve(3 * (size_t(rings) * slices + 2));
  mesh.normals.reserve(mesh.positions.capacity());
  auto add_vertex = [&](double x, double y, double z) {
    mesh.normals.insert(mesh.normals.end(), {float(x), float(y), float(z)});
    mesh.positions.insert(mesh.positions.end(),
                          {float(radius * x), float(radius * y), float(radius * z)});
  };
  add_vertex(0, 1, 0);  // north pole: vertex 0
  for (uint32_t ring = 1; ring <= rings; ++ring) {
    const double theta = std::numbers::pi * ring / stacks;
    for (uint32_t slice = 0; slice < slices; ++slice) {
      const double phi = 2 * std::numbers::pi * slice / slices;
      add_vertex(std::sin(theta) * std::sin(phi), std::cos(theta), std::sin(theta) * std::cos(phi));
    }
  }
  const uint32_t south = uint32_t(mesh.positions.size() / 3);
  add_vertex(0, -1, 0);

  auto ring_vertex = [&](uint32_t ring, uint32_t slice) {
    return 1 + (ring - 1) * slices + slice % slices;
  };
  mesh.indices.reserve(size_t(6) * slices * rings);
  for (uint32_t slice = 0; slice < slices; ++slice)
    mesh.indices.insert(mesh.indices.end(), {0u, ring_vertex(1, slice), ring_vertex(1, slice + 1)});
  for (uint32_t ring = 1; ring < rings; ++ring) {
    for (uint32_t slice = 0; slice < slices; ++slice) {
      const uint32_t a = ring_vertex(ring, slice), b = ring_vertex(ring, slice + 1);
      const uint32_t c = ring_vertex(ring + 1, slice), d = ring_vertex(ring + 1, slice + 1);
      mesh.indices.insert(mesh.indices.end(), {a, c, d, a, d, b});
    }
  }
  for (uint32_t slice = 0; slice < slices; ++slice)
    mesh.indices.insert(mesh.indices.end(),
                        {south, ring_vertex(rings, slice + 1), ring_vertex(rings, slice)});
  return mesh;
}

Mesh make_uv_sphere_with_triangles(float radius, uint32_t triangles) {
  // 2 n (n - 1) triangles for n stacks and n slices.
  const double n = (1 + std::sqrt(1 + 2.0 * triangles)) / 2;
  const uint32_t size = std::max(3u, uint32_t(std::lround(n)));
  return make_uv_sphere(radius, size, size);
}

}  // namespace shadelab
