// The procedural meshes of procedural.h. Positions and normals are computed in double and
// rounded once to float, so a vertex shared by several triangles is one vertex with one
// value, and normals are unit length to float precision.
#include "shadelab/mesh/procedural.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <string>

#include "shadelab/core/memory_budget.h"
#include "shadelab/core/types.h"
#include "shadelab/mesh/mesh.h"

namespace shadelab {
namespace {

void require_positive(const char* shape, const char* parameter, float value) {
  if (!(std::isfinite(value) && value > 0)) {
    std::ostringstream message;
    message << shape << " with " << parameter << " " << value << "; the " << parameter
            << " must be finite and > 0";
    throw Error(message.str());
  }
}

// `description` names the shape and its counts, e.g. "torus with 3 rings and 4 sides".
void require_within_limits(const std::string& description, uint64_t vertices, uint64_t triangles) {
  if (vertices > kMaxMeshVertices || triangles > kMaxMeshTriangles) {
    std::ostringstream message;
    message << description << ": " << vertices << " vertices and " << triangles
            << " triangles exceed the limits of " << kMaxMeshVertices << " and "
            << kMaxMeshTriangles;
    throw Error(message.str());
  }
  check_memory_budget(mesh_bytes(vertices, triangles),
                      description + " (" + std::to_string(vertices) + " vertices, " +
                          std::to_string(triangles) + " triangles)");
}

void add_vertex(Mesh& mesh, double px, double py, double pz, double nx, double ny, double nz) {
  mesh.positions.insert(mesh.positions.end(), {float(px), float(py), float(pz)});
  mesh.normals.insert(mesh.normals.end(), {float(nx), float(ny), float(nz)});
}

}  // namespace

Mesh make_cube(float size) {
  require_positive("cube", "size", size);
  Mesh mesh;
  mesh.positions.reserve(24 * 3);
  mesh.normals.reserve(24 * 3);
  mesh.indices.reserve(12 * 3);
  const double half = 0.5 * double(size);
  for (uint32_t face = 0; face < 6; ++face) {
    // Face normal n = sign * e_axis. With u = e_(axis+1), v = e_(axis+2) (u x v = e_axis),
    // swapped for the negative faces, the corners -u-v, +u-v, +u+v, -u+v run
    // counter-clockwise seen from outside: (p1 - p0) x (p2 - p0) = 4 u x v = 4 n.
    const uint32_t axis = face / 2;
    const double sign = face % 2 == 0 ? 1.0 : -1.0;
    uint32_t u = (axis + 1) % 3, v = (axis + 2) % 3;
    if (sign < 0) std::swap(u, v);
    const double corner_u[4] = {-1, 1, 1, -1}, corner_v[4] = {-1, -1, 1, 1};
    const uint32_t first = 4 * face;
    for (uint32_t corner = 0; corner < 4; ++corner) {
      double p[3], n[3] = {0, 0, 0};
      p[axis] = sign * half;
      p[u] = corner_u[corner] * half;
      p[v] = corner_v[corner] * half;
      n[axis] = sign;
      add_vertex(mesh, p[0], p[1], p[2], n[0], n[1], n[2]);
    }
    mesh.indices.insert(mesh.indices.end(),
                        {first, first + 1, first + 2, first, first + 2, first + 3});
  }
  return mesh;
}

Mesh make_uv_sphere(float radius, uint32_t stacks, uint32_t slices) {
  require_positive("UV sphere", "radius", radius);
  if (stacks < 2 || slices < 3) {
    std::ostringstream message;
    message << "UV sphere with " << stacks << " stacks and " << slices
            << " slices; it needs at least 2 stacks and 3 slices";
    throw Error(message.str());
  }
  // Rings 1 .. stacks-1 share vertices; each pole is a single vertex.
  const uint32_t rings = stacks - 1;
  require_within_limits("UV sphere with " + std::to_string(stacks) + " stacks and " +
                            std::to_string(slices) + " slices",
                        uint64_t(rings) * slices + 2, 2 * uint64_t(rings) * slices);
  Mesh mesh;
  mesh.positions.reserve(3 * (size_t(rings) * slices + 2));
  mesh.normals.reserve(mesh.positions.capacity());
  auto add_sphere_vertex = [&](double x, double y, double z) {
    add_vertex(mesh, radius * x, radius * y, radius * z, x, y, z);
  };
  add_sphere_vertex(0, 1, 0);  // north pole: vertex 0
  for (uint32_t ring = 1; ring <= rings; ++ring) {
    const double theta = std::numbers::pi * ring / stacks;
    for (uint32_t slice = 0; slice < slices; ++slice) {
      const double phi = 2 * std::numbers::pi * slice / slices;
      add_sphere_vertex(std::sin(theta) * std::sin(phi), std::cos(theta),
                        std::sin(theta) * std::cos(phi));
    }
  }
  const uint32_t south = uint32_t(mesh.positions.size() / 3);
  add_sphere_vertex(0, -1, 0);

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

Mesh make_torus(float major_radius, float minor_radius, uint32_t rings, uint32_t sides) {
  require_positive("torus", "major radius", major_radius);
  require_positive("torus", "minor radius", minor_radius);
  if (!(minor_radius < major_radius)) {
    std::ostringstream message;
    message << "torus with major radius " << major_radius << " and minor radius " << minor_radius
            << "; the minor radius must be smaller, or the tube intersects "
            << "itself";
    throw Error(message.str());
  }
  if (rings < 3 || sides < 3) {
    std::ostringstream message;
    message << "torus with " << rings << " rings and " << sides
            << " sides; it needs at least 3 rings and 3 sides";
    throw Error(message.str());
  }
  const uint64_t quads = uint64_t(rings) * sides;
  require_within_limits(
      "torus with " + std::to_string(rings) + " rings and " + std::to_string(sides) + " sides",
      quads, 2 * quads);
  Mesh mesh;
  mesh.positions.reserve(3 * quads);
  mesh.normals.reserve(3 * quads);
  mesh.indices.reserve(6 * quads);
  // phi turns around y (x = sin phi, z = cos phi, as the sphere), theta around the tube.
  // At phi = theta = 0, increasing phi moves along +x and increasing theta along +y, and
  // x cross y = +z is the outward normal there: so the quad (ring, side), (ring + 1, side),
  // (ring + 1, side + 1), (ring, side + 1) runs counter-clockwise seen from outside.
  for (uint32_t ring = 0; ring < rings; ++ring) {
    const double phi = 2 * std::numbers::pi * ring / rings;
    for (uint32_t side = 0; side < sides; ++side) {
      const double theta = 2 * std::numbers::pi * side / sides;
      const double nx = std::cos(theta) * std::sin(phi), ny = std::sin(theta),
                   nz = std::cos(theta) * std::cos(phi);
      add_vertex(mesh, major_radius * std::sin(phi) + minor_radius * nx, minor_radius * ny,
                 major_radius * std::cos(phi) + minor_radius * nz, nx, ny, nz);
    }
  }
  auto vertex = [&](uint32_t ring, uint32_t side) { return (ring % rings) * sides + side % sides; };
  for (uint32_t ring = 0; ring < rings; ++ring) {
    for (uint32_t side = 0; side < sides; ++side) {
      const uint32_t a = vertex(ring, side), b = vertex(ring + 1, side);
      const uint32_t c = vertex(ring + 1, side + 1), d = vertex(ring, side + 1);
      mesh.indices.insert(mesh.indices.end(), {a, b, c, a, c, d});
    }
  }
  return mesh;
}

Mesh make_plane(float width, float depth, uint32_t subdivisions_x, uint32_t subdivisions_z) {
  require_positive("plane", "width", width);
  require_positive("plane", "depth", depth);
  if (subdivisions_x < 1 || subdivisions_z < 1) {
    std::ostringstream message;
    message << "plane with " << subdivisions_x << " x " << subdivisions_z
            << " subdivisions; it needs at least 1 in each direction";
    throw Error(message.str());
  }
  const uint64_t columns = uint64_t(subdivisions_x) + 1, rows = uint64_t(subdivisions_z) + 1;
  const uint64_t cells = uint64_t(subdivisions_x) * subdivisions_z;
  require_within_limits("plane with " + std::to_string(subdivisions_x) + " x " +
                            std::to_string(subdivisions_z) + " subdivisions",
                        columns * rows, 2 * cells);
  Mesh mesh;
  mesh.positions.reserve(3 * columns * rows);
  mesh.normals.reserve(3 * columns * rows);
  mesh.indices.reserve(6 * cells);
  for (uint64_t row = 0; row < rows; ++row) {
    const double z = double(depth) * (double(row) / double(subdivisions_z) - 0.5);
    for (uint64_t column = 0; column < columns; ++column) {
      const double x = double(width) * (double(column) / double(subdivisions_x) - 0.5);
      add_vertex(mesh, x, 0, z, 0, 1, 0);
    }
  }
  // Seen from above (+y), z cross x = +y: the cell (column, row), (column, row + 1),
  // (column + 1, row + 1), (column + 1, row) runs counter-clockwise.
  auto vertex = [&](uint64_t column, uint64_t row) { return uint32_t(row * columns + column); };
  for (uint64_t row = 0; row < subdivisions_z; ++row) {
    for (uint64_t column = 0; column < subdivisions_x; ++column) {
      const uint32_t a = vertex(column, row), b = vertex(column, row + 1);
      const uint32_t c = vertex(column + 1, row + 1), d = vertex(column + 1, row);
      mesh.indices.insert(mesh.indices.end(), {a, b, c, a, c, d});
    }
  }
  return mesh;
}

}  // namespace shadelab
