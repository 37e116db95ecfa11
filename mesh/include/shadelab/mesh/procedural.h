// Built-in procedural meshes: indexed triangle lists with per-vertex positions and unit
// normals, counter-clockwise seen from outside (GL's default front face), closed except
// for the plane. Each validates its parameters and throws shadelab::Error naming the
// parameter and its value, also when the mesh would exceed kMaxMeshVertices or
// kMaxMeshTriangles (mesh.h).
#pragma once

#include <cstdint>

#include "shadelab/api.h"
#include "shadelab/mesh/mesh.h"

SHADELAB_API_BEGIN

namespace shadelab {

// An axis-aligned cube centred at the origin with edge length `size` (finite, > 0): 24
// vertices (four per face, so each face has its own normal) and 12 triangles. Faces in
// the order +x, -x, +y, -y, +z, -z; face f is vertices 4f .. 4f + 3 and triangles 2f,
// 2f + 1.
Mesh make_cube(float size);

// A UV sphere of `stacks` bands from pole to pole and `slices` around the axis (y):
// 2 * slices * (stacks - 1) triangles. Throws shadelab::Error for stacks < 2 or slices < 3.
Mesh make_uv_sphere(float radius, uint32_t stacks, uint32_t slices);

// The sphere whose triangle count is closest to `triangles`, with stacks == slices.
Mesh make_uv_sphere_with_triangles(float radius, uint32_t triangles);

// A torus around the y axis: the tube's centre circle has radius `major_radius` in the
// xz plane, the tube radius `minor_radius` (0 < minor < major, so the surface does not
// intersect itself). `rings` segments around y and `sides` around the tube (each >= 3):
// rings * sides vertices, vertex ring * sides + side, and 2 * rings * sides triangles.
Mesh make_torus(float major_radius, float minor_radius, uint32_t rings, uint32_t sides);

// A `width` (x) by `depth` (z) rectangle in the plane y = 0, centred at the origin, facing
// up (normal +y, counter-clockwise seen from above), divided into subdivisions_x by
// subdivisions_z cells (each >= 1): (subdivisions_x + 1) * (subdivisions_z + 1) vertices,
// vertex row * (subdivisions_x + 1) + column with rows along z, and two triangles per cell.
Mesh make_plane(float width, float depth, uint32_t subdivisions_x, uint32_t subdivisions_z);

}  // namespace shadelab

SHADELAB_API_END
