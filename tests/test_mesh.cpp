// shadelab::mesh: the procedural shapes (counts, unit normals, outward counter-clockwise
// winding, closed surfaces), unweld and bounds, load_mesh on the committed assets and the
// fixtures in tests/data/meshes (face and vertex order, triangulation in place, merged OBJ
// corners, node transforms, normals kept or computed), every kind of bad input it rejects,
// and the dragon when tools/fetch_dragon.sh has fetched it. Expected values come from the
// files' text read here, from hand computation, or from geometry (double precision).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <future>
#include <limits>
#include <map>
#include <numbers>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "shadelab/core/types.h"
#include "shadelab/mesh/assets.h"
#include "shadelab/mesh/load_mesh.h"
#include "shadelab/mesh/mesh.h"
#include "shadelab/mesh/procedural.h"
#include "test_support.h"

namespace shadelab {
namespace {

using testing::error_message;
using ::testing::HasSubstr;
using ::testing::Not;

// tests/data/meshes/NAME. __FILE__ is absolute (CMake compiles sources by full path), so
// the fixtures are found from any working directory.
std::filesystem::path fixture(const std::string& name) {
  return std::filesystem::path(__FILE__).parent_path() / "data" / "meshes" / name;
}

glm::dvec3 position(const Mesh& mesh, uint32_t vertex) {
  return {mesh.positions[3 * size_t(vertex)], mesh.positions[3 * size_t(vertex) + 1],
          mesh.positions[3 * size_t(vertex) + 2]};
}
glm::dvec3 normal(const Mesh& mesh, uint32_t vertex) {
  return {mesh.normals[3 * size_t(vertex)], mesh.normals[3 * size_t(vertex) + 1],
          mesh.normals[3 * size_t(vertex) + 2]};
}
glm::dvec3 corner(const Mesh& mesh, uint32_t triangle, uint32_t k) {
  return position(mesh, mesh.indices[3 * size_t(triangle) + k]);
}
// (b - a) x (c - a) of a triangle, in double: twice its area along its normal.
glm::dvec3 area_vector(const Mesh& mesh, uint32_t triangle) {
  const glm::dvec3 a = corner(mesh, triangle, 0);
  return glm::cross(corner(mesh, triangle, 1) - a, corner(mesh, triangle, 2) - a);
}

// load_mesh's error for `path`, from another thread, given `limit` to answer: a load that
// hangs must fail the test rather than stall the suite. A thread stuck inside Assimp cannot
// be stopped, so the process then exits with the failure.
std::string load_error_within(const std::filesystem::path& path, std::chrono::seconds limit) {
  auto result =
      std::async(std::launch::async, [path] { return error_message([&] { load_mesh(path); }); });
  if (result.wait_for(limit) != std::future_status::ready) {
    std::fprintf(stderr, "FAILED: load_mesh(%s) did not return within %lld s\n",
                 path.string().c_str(), static_cast<long long>(limit.count()));
    std::_Exit(1);
  }
  return result.get();
}

void expect_unit_normals(const Mesh& mesh, const std::string& label) {
  ASSERT_EQ(mesh.normals.size(), mesh.positions.size()) << label;
  for (uint32_t v = 0; v < mesh.vertex_count(); ++v)
    ASSERT_NEAR(glm::length(normal(mesh, v)), 1.0, 1e-6) << label << " vertex " << v;
}

void expect_valid_indices(const Mesh& mesh, const std::string& label) {
  ASSERT_EQ(mesh.indices.size() % 3, 0u) << label;
  for (uint32_t index : mesh.indices) ASSERT_LT(index, mesh.vertex_count()) << label;
}

// Every triangle has area and faces away from `inside(t)`, a point inside the solid
// behind triangle t (the centre, for a convex shape).
void expect_outward(const Mesh& mesh, const std::function<glm::dvec3(uint32_t)>& inside,
                    const std::string& label) {
  for (uint32_t t = 0; t < mesh.triangle_count(); ++t) {
    const glm::dvec3 centroid =
        (corner(mesh, t, 0) + corner(mesh, t, 1) + corner(mesh, t, 2)) / 3.0;
    ASSERT_GT(glm::dot(area_vector(mesh, t), centroid - inside(t)), 0.0)
        << label << " triangle " << t;
  }
}

// A closed, consistently wound surface: each directed edge once, and its reverse once,
// so each edge belongs to exactly two triangles that traverse it in opposite directions.
// Vertices are identified by index, or by position where faces do not share vertices.
void expect_closed(const Mesh& mesh, bool by_position, const std::string& label) {
  using Key = std::pair<std::vector<float>, std::vector<float>>;
  auto id = [&](uint32_t v) {
    if (by_position)
      return std::vector<float>(&mesh.positions[3 * size_t(v)], &mesh.positions[3 * size_t(v)] + 3);
    return std::vector<float>{float(v)};
  };
  std::map<Key, int> directed;
  for (uint32_t t = 0; t < mesh.triangle_count(); ++t)
    for (uint32_t k = 0; k < 3; ++k)
      ++directed[{id(mesh.indices[3 * t + k]), id(mesh.indices[3 * t + (k + 1) % 3])}];
  for (const auto& [edge, count] : directed) {
    ASSERT_EQ(count, 1) << label << ": a directed edge is used " << count << " times";
    const auto reverse = directed.find({edge.second, edge.first});
    ASSERT_NE(reverse, directed.end()) << label << ": an edge has only one triangle";
  }
}

// ---- Procedural meshes ----

TEST(Procedural, CubeHas24VerticesAnd12TrianglesWithPerFaceNormals) {
  const float size = 3.0f;
  const Mesh cube = make_cube(size);
  ASSERT_EQ(cube.vertex_count(), 24u);
  ASSERT_EQ(cube.triangle_count(), 12u);
  expect_valid_indices(cube, "cube");
  expect_unit_normals(cube, "cube");
  // Face f: vertices 4f..4f+3 on the plane axis = sign * size / 2 with normal sign * e_axis,
  // in the order +x, -x, +y, -y, +z, -z, and triangles 2f, 2f+1 made of them.
  for (uint32_t face = 0; face < 6; ++face) {
    const int axis = int(face / 2);
    const double sign = face % 2 == 0 ? 1.0 : -1.0;
    glm::dvec3 expected_normal(0.0);
    expected_normal[axis] = sign;
    for (uint32_t v = 4 * face; v < 4 * face + 4; ++v) {
      EXPECT_EQ(normal(cube, v), expected_normal) << "vertex " << v;
      EXPECT_EQ(position(cube, v)[axis], sign * size / 2) << "vertex " << v;
      for (int other = 0; other < 3; ++other)
        EXPECT_EQ(std::abs(position(cube, v)[other]), size / 2.0) << "vertex " << v;
    }
    for (uint32_t t = 2 * face; t < 2 * face + 2; ++t) {
      for (uint32_t k = 0; k < 3; ++k) {
        EXPECT_GE(cube.indices[3 * t + k], 4 * face);
        EXPECT_LT(cube.indices[3 * t + k], 4 * face + 4);
      }
      // Each triangle is half a face: area size^2 / 2, along the face normal.
      EXPECT_EQ(area_vector(cube, t), expected_normal * double(size) * double(size))
          << "triangle " << t;
    }
  }
  expect_outward(
      cube, [](uint32_t) { return glm::dvec3(0.0); }, "cube");
  expect_closed(cube, true, "cube");
  const Bounds box = bounds(cube);
  EXPECT_EQ(box.min, glm::vec3(-1.5f));
  EXPECT_EQ(box.max, glm::vec3(1.5f));
}

TEST(Procedural, UvSphereIsClosedWithOutwardUnitNormals) {
  for (const auto& [stacks, slices] : {std::pair{2u, 3u}, std::pair{8u, 12u}, std::pair{17u, 5u}}) {
    const std::string label = "sphere " + std::to_string(stacks) + "x" + std::to_string(slices);
    const float radius = 2.5f;
    const Mesh sphere = make_uv_sphere(radius, stacks, slices);
    EXPECT_EQ(sphere.vertex_count(), (stacks - 1) * slices + 2) << label;
    EXPECT_EQ(sphere.triangle_count(), 2 * slices * (stacks - 1)) << label;
    expect_valid_indices(sphere, label);
    expect_unit_normals(sphere, label);
    for (uint32_t v = 0; v < sphere.vertex_count(); ++v) {
      EXPECT_NEAR(glm::length(position(sphere, v)), radius, 1e-6) << label;
      EXPECT_LT(glm::length(normal(sphere, v) - position(sphere, v) / double(radius)), 1e-6)
          << label;
    }
    expect_outward(
        sphere, [](uint32_t) { return glm::dvec3(0.0); }, label);
    expect_closed(sphere, false, label);
  }
  EXPECT_EQ(make_uv_sphere_with_triangles(1.0f, 2 * 20 * 19).triangle_count(), 2u * 20 * 19);
}

TEST(Procedural, TorusIsClosedWithNormalsAwayFromTheTubeCentre) {
  const double major = 2.0, minor = 0.5;
  for (const auto& [rings, sides] : {std::pair{3u, 3u}, std::pair{24u, 12u}, std::pair{7u, 30u}}) {
    const std::string label = "torus " + std::to_string(rings) + "x" + std::to_string(sides);
    const Mesh torus = make_torus(float(major), float(minor), rings, sides);
    EXPECT_EQ(torus.vertex_count(), rings * sides) << label;
    EXPECT_EQ(torus.triangle_count(), 2 * rings * sides) << label;
    expect_valid_indices(torus, label);
    expect_unit_normals(torus, label);
    // The tube centre nearest to p: the major circle in y = 0 at p's angle around y.
    auto tube_centre = [&](glm::dvec3 p) {
      const glm::dvec3 around(p.x, 0, p.z);
      return around * (major / glm::length(around));
    };
    for (uint32_t v = 0; v < torus.vertex_count(); ++v) {
      const glm::dvec3 p = position(torus, v);
      const glm::dvec3 from_centre = p - tube_centre(p);
      EXPECT_NEAR(glm::length(from_centre), minor, 1e-6) << label << " vertex " << v;
      EXPECT_LT(glm::length(normal(torus, v) - from_centre / minor), 1e-5) << label;
    }
    // Behind a triangle: the mean of its corners' tube centres, on the tube's axis.
    expect_outward(
        torus,
        [&](uint32_t t) {
          return (tube_centre(corner(torus, t, 0)) + tube_centre(corner(torus, t, 1)) +
                  tube_centre(corner(torus, t, 2))) /
                 3.0;
        },
        label);
    expect_closed(torus, false, label);
    const Bounds box = bounds(torus);
    EXPECT_LE(box.max.y, minor + 1e-6) << label;
    EXPECT_GE(box.min.y, -minor - 1e-6) << label;
    EXPECT_LE(box.max.x, major + minor + 1e-6) << label;
    EXPECT_NEAR(box.max.z, major + minor, 1e-6) << label;  // ring 0, side 0 at +z
  }
}

TEST(Procedural, PlaneFacesUpWithEveryCellTwoTriangles) {
  const float width = 4.0f, depth = 2.0f;
  const uint32_t sx = 4, sz = 3;
  const Mesh plane = make_plane(width, depth, sx, sz);
  ASSERT_EQ(plane.vertex_count(), (sx + 1) * (sz + 1));
  ASSERT_EQ(plane.triangle_count(), 2 * sx * sz);
  expect_valid_indices(plane, "plane");
  double area = 0;
  for (uint32_t t = 0; t < plane.triangle_count(); ++t) {
    const glm::dvec3 n = area_vector(plane, t);
    // Counter-clockwise seen from above: the area vector points straight up.
    EXPECT_GT(n.y, 0.0) << "triangle " << t;
    EXPECT_EQ(n.x, 0.0);
    EXPECT_EQ(n.z, 0.0);
    area += n.y / 2;
  }
  EXPECT_DOUBLE_EQ(area, double(width) * depth);
  for (uint32_t v = 0; v < plane.vertex_count(); ++v) {
    EXPECT_EQ(normal(plane, v), glm::dvec3(0, 1, 0));
    EXPECT_EQ(position(plane, v).y, 0.0);
  }
  // Vertex row * (sx + 1) + column, rows along z.
  EXPECT_EQ(position(plane, 0), glm::dvec3(-2, 0, -1));
  EXPECT_EQ(position(plane, 1), glm::dvec3(-1, 0, -1));
  EXPECT_LT(glm::length(position(plane, sx + 1) - glm::dvec3(-2, 0, -1 + 2.0 / 3.0)), 1e-7);
  const Bounds box = bounds(plane);
  EXPECT_EQ(box.min, glm::vec3(-2, 0, -1));
  EXPECT_EQ(box.max, glm::vec3(2, 0, 1));
  // Interior edges have two triangles, the 2 (sx + sz) boundary edges one.
  std::map<std::pair<uint32_t, uint32_t>, int> edges;
  for (uint32_t t = 0; t < plane.triangle_count(); ++t)
    for (uint32_t k = 0; k < 3; ++k) {
      const uint32_t a = plane.indices[3 * t + k], b = plane.indices[3 * t + (k + 1) % 3];
      ++edges[{std::min(a, b), std::max(a, b)}];
    }
  int boundary = 0;
  for (const auto& [edge, count] : edges) {
    EXPECT_TRUE(count == 1 || count == 2);
    boundary += count == 1;
  }
  EXPECT_EQ(boundary, int(2 * (sx + sz)));
}

TEST(Procedural, BadParametersAreErrorsNamingThem) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  EXPECT_THAT(error_message([] { make_cube(0.0f); }), HasSubstr("cube with size 0"));
  EXPECT_THAT(error_message([] { make_cube(-2.0f); }), HasSubstr("cube with size -2"));
  EXPECT_THAT(error_message([&] { make_cube(nan); }), HasSubstr("cube with size nan"));
  EXPECT_THAT(error_message([&] { make_cube(inf); }), HasSubstr("cube with size inf"));
  EXPECT_THAT(error_message([] { make_uv_sphere(0.0f, 4, 4); }), HasSubstr("radius 0"));
  EXPECT_THAT(error_message([] { make_uv_sphere(1.0f, 1, 4); }), HasSubstr("1 stacks"));
  EXPECT_THAT(error_message([] { make_torus(1.0f, 1.0f, 8, 8); }),
              HasSubstr("major radius 1 and minor radius 1"));
  EXPECT_THAT(error_message([] { make_torus(1.0f, -0.5f, 8, 8); }), HasSubstr("minor radius -0.5"));
  EXPECT_THAT(error_message([] { make_torus(1.0f, 0.5f, 2, 8); }), HasSubstr("2 rings"));
  EXPECT_THAT(error_message([] { make_torus(1.0f, 0.5f, 8, 1); }), HasSubstr("1 sides"));
  EXPECT_THAT(error_message([] { make_plane(0.0f, 1.0f, 1, 1); }), HasSubstr("width 0"));
  EXPECT_THAT(error_message([&] { make_plane(1.0f, nan, 1, 1); }), HasSubstr("depth nan"));
  EXPECT_THAT(error_message([] { make_plane(1.0f, 1.0f, 0, 3); }), HasSubstr("0 x 3 subdivisions"));
  // Counts past the limits are refused before any memory is taken.
  EXPECT_THAT(error_message([] { make_torus(2.0f, 1.0f, 100000, 100000); }),
              HasSubstr("10000000000 vertices"));
  EXPECT_THAT(error_message([] { make_plane(1.0f, 1.0f, 70000, 70000); }),
              HasSubstr("exceed the limits"));
  EXPECT_THAT(error_message([] { make_uv_sphere(1.0f, 70000, 70000); }),
              HasSubstr("exceed the limits"));
}

// ---- unweld, bounds, attributes ----

TEST(Unweld, EveryTriangleGetsItsOwnCornersWithBarycentrics) {
  const Mesh sphere = make_uv_sphere(1.0f, 5, 7);
  const Mesh flat = unweld(sphere);
  ASSERT_EQ(flat.triangle_count(), sphere.triangle_count());
  ASSERT_EQ(flat.vertex_count(), 3 * sphere.triangle_count());
  ASSERT_EQ(flat.corner_barycentrics.size(), flat.positions.size());
  for (uint32_t t = 0; t < flat.triangle_count(); ++t) {
    for (uint32_t k = 0; k < 3; ++k) {
      const uint32_t v = 3 * t + k, source = sphere.indices[3 * t + k];
      ASSERT_EQ(flat.indices[v], v);
      EXPECT_EQ(position(flat, v), position(sphere, source));
      EXPECT_EQ(normal(flat, v), normal(sphere, source));
      for (uint32_t c = 0; c < 3; ++c)
        EXPECT_EQ(flat.corner_barycentrics[3 * v + c], c == k ? 1.0f : 0.0f);
    }
  }
  // Attribute 2 only where there are barycentrics; all three components each.
  const std::vector<VertexAttribute> welded = sphere.attributes();
  const std::vector<VertexAttribute> unwelded = flat.attributes();
  ASSERT_EQ(welded.size(), 2u);
  ASSERT_EQ(unwelded.size(), 3u);
  EXPECT_EQ(unwelded[0].data.data(), flat.positions.data());
  EXPECT_EQ(unwelded[1].data.data(), flat.normals.data());
  EXPECT_EQ(unwelded[2].data.data(), flat.corner_barycentrics.data());
  for (const VertexAttribute& attribute : unwelded) EXPECT_EQ(attribute.components, 3u);
}

TEST(Unweld, OutOfRangeIndexIsAnError) {
  Mesh mesh = make_cube(1.0f);
  mesh.indices[7] = 24;
  EXPECT_THAT(error_message([&] { unweld(mesh); }), HasSubstr("index 7 is 24"));
}

TEST(Bounds, EmptyMeshIsAnErrorAndBoundsCoverEveryVertex) {
  EXPECT_THAT(error_message([] { bounds(Mesh{}); }), HasSubstr("without vertices"));
  Mesh mesh;
  mesh.positions = {1, -2, 3, -4, 5, -6, 0.5f, 0.5f, 0.5f};
  const Bounds box = bounds(mesh);
  EXPECT_EQ(box.min, glm::vec3(-4, -2, -6));
  EXPECT_EQ(box.max, glm::vec3(1, 5, 3));
}

// ---- Loading the committed assets ----

// The `v`, `vn` and `f` lines of an OBJ, as text, read independently of load_mesh.
struct ObjText {
  std::vector<std::vector<std::string>> v, vn;
  std::vector<std::vector<std::pair<int, int>>> faces;  // (v, vn) per corner, 1-based
};

ObjText read_obj(const std::filesystem::path& path) {
  ObjText obj;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream words(line);
    std::string keyword, word;
    words >> keyword;
    if (keyword == "v" || keyword == "vn") {
      std::vector<std::string> values;
      while (words >> word) values.push_back(word);
      (keyword == "v" ? obj.v : obj.vn).push_back(values);
    } else if (keyword == "f") {
      std::vector<std::pair<int, int>> corners;
      while (words >> word) {  // a//n
        const size_t slashes = word.find("//");
        corners.emplace_back(
            std::stoi(word.substr(0, slashes)),
            slashes == std::string::npos ? 0 : std::stoi(word.substr(slashes + 2)));
      }
      obj.faces.push_back(corners);
    }
  }
  return obj;
}

// Assimp's number parser is not correctly rounded: allow the float next to strtof's.
void expect_float_of_text(float loaded, const std::string& text, const std::string& label) {
  const float exact = std::strtof(text.c_str(), nullptr);
  EXPECT_TRUE(loaded == exact || loaded == std::nextafter(exact, 1e30f) ||
              loaded == std::nextafter(exact, -1e30f))
      << label << ": loaded " << loaded << ", the file says " << text;
}

TEST(LoadMesh, BunnyKeepsTheFilesFacesAndMergesItsCorners) {
  const std::filesystem::path path = asset_path("bunny.obj");
  const ObjText obj = read_obj(path);
  ASSERT_EQ(obj.faces.size(), 3674u);
  const Mesh bunny = load_mesh(path);
  EXPECT_EQ(bunny.triangle_count(), 3674u);
  EXPECT_EQ(bunny.vertex_count(), 1839u);
  // Each distinct (v, vn) pair the faces name is one vertex.
  std::set<std::pair<int, int>> distinct;
  for (const auto& face : obj.faces) distinct.insert(face.begin(), face.end());
  EXPECT_EQ(distinct.size(), size_t(bunny.vertex_count()));
  expect_valid_indices(bunny, "bunny");
  // The first and the last face, corner by corner, as the file writes them. Vertices are
  // numbered by first appearance, so the first face is vertices 0, 1, 2.
  for (size_t face : {size_t(0), obj.faces.size() - 1}) {
    for (uint32_t k = 0; k < 3; ++k) {
      const auto [v, vn] = obj.faces[face][k];
      const uint32_t index = bunny.indices[3 * face + k];
      if (face == 0) {
        EXPECT_EQ(index, k);
      }
      for (uint32_t c = 0; c < 3; ++c) {
        const std::string label = "face " + std::to_string(face) + " corner " + std::to_string(k);
        expect_float_of_text(bunny.positions[3 * index + c], obj.v[v - 1][c], label);
        expect_float_of_text(bunny.normals[3 * index + c], obj.vn[vn - 1][c], label + " normal");
      }
    }
  }
  // Bounds over the file's `v` lines (every one is used), to the parser's last bit.
  const Bounds box = bounds(bunny);
  for (uint32_t c = 0; c < 3; ++c) {
    double low = INFINITY, high = -INFINITY;
    for (const auto& v : obj.v) {
      low = std::min(low, std::strtod(v[c].c_str(), nullptr));
      high = std::max(high, std::strtod(v[c].c_str(), nullptr));
    }
    EXPECT_NEAR(box.min[c], low, 1e-6 * std::abs(low) + 1e-9) << "axis " << c;
    EXPECT_NEAR(box.max[c], high, 1e-6 * std::abs(high) + 1e-9) << "axis " << c;
  }
}

TEST(LoadMesh, TeapotKeepsItsTrianglesInOrder) {
  const std::filesystem::path path = asset_path("teapot.obj");
  const ObjText obj = read_obj(path);
  const Mesh teapot = load_mesh(path);
  ASSERT_EQ(teapot.triangle_count(), 992u);
  ASSERT_EQ(obj.faces.size(), 992u);
  // The merge joins corners with the same position and normal text (the seams repeat
  // them), numbered by first appearance.
  std::map<std::vector<std::string>, uint32_t> first_seen;
  for (size_t face = 0; face < obj.faces.size(); ++face) {
    for (uint32_t k = 0; k < 3; ++k) {
      const auto [v, vn] = obj.faces[face][k];
      std::vector<std::string> key = obj.v[v - 1];
      key.insert(key.end(), obj.vn[vn - 1].begin(), obj.vn[vn - 1].end());
      const auto [found, inserted] = first_seen.try_emplace(key, uint32_t(first_seen.size()));
      ASSERT_EQ(teapot.indices[3 * face + k], found->second) << "face " << face << " corner " << k;
    }
  }
  EXPECT_EQ(teapot.vertex_count(), first_seen.size());
  EXPECT_LT(teapot.vertex_count(), obj.v.size());
}

TEST(Assets, AssetPathFindsCommittedFilesAndNamesMissingOnes) {
  EXPECT_TRUE(std::filesystem::is_regular_file(asset_path("bunny.obj")));
  EXPECT_TRUE(std::filesystem::is_regular_file(asset_path("README.md")));
  const std::string message = error_message([] { asset_path("no_such_mesh.obj"); });
  EXPECT_THAT(message, HasSubstr("no_such_mesh.obj"));
  EXPECT_THAT(error_message([] { find_dragon("res9"); }), HasSubstr("dragon level 'res9'"));
}

TEST(Assets, DragonSearchStartsWithTheEnvironmentVariable) {
  const char* saved = std::getenv("SHADELAB_DRAGON_DIR");
  const std::string previous = saved ? saved : "";
  const std::filesystem::path dir =
      std::filesystem::path(::testing::TempDir()) / "shadelab_dragon_search";
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "dragon_vrip_res4.ply") << "ply\n";
  setenv("SHADELAB_DRAGON_DIR", dir.c_str(), 1);
  const std::vector<std::filesystem::path> dirs = dragon_search_dirs();
  const std::optional<std::filesystem::path> found = find_dragon("res4");
  if (saved)
    setenv("SHADELAB_DRAGON_DIR", previous.c_str(), 1);
  else
    unsetenv("SHADELAB_DRAGON_DIR");
  std::filesystem::remove_all(dir);
  ASSERT_GE(dirs.size(), 1u);
  EXPECT_EQ(dirs[0], dir);
  ASSERT_TRUE(found.has_value());
  EXPECT_EQ(*found, dir / "dragon_vrip_res4.ply");
}

// The source tree's data by default (this test runs in it), $SHADELAB_DATA_DIR's when set;
// the installed copy, found once the source tree is gone, is tools/check_install.sh's.
// Sets an environment variable (or unsets it, for null) for its scope, then puts back what
// was there before.
class ScopedEnvironment {
 public:
  ScopedEnvironment(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) previous_ = old;
    if (value)
      setenv(name, value, 1);
    else
      unsetenv(name);
  }
  ~ScopedEnvironment() {
    if (previous_)
      setenv(name_, previous_->c_str(), 1);
    else
      unsetenv(name_);
  }
  ScopedEnvironment(const ScopedEnvironment&) = delete;
  ScopedEnvironment& operator=(const ScopedEnvironment&) = delete;

 private:
  const char* name_;
  std::optional<std::string> previous_;
};

TEST(Assets, DataDirIsTheSourceTreeUnlessTheEnvironmentNamesOne) {
  const ScopedEnvironment unset("SHADELAB_DATA_DIR", nullptr);
  const std::filesystem::path source = data_dir();
  EXPECT_TRUE(std::filesystem::is_regular_file(source / "scenes" / "gallery" / "03-gooch.json"));
  EXPECT_EQ(asset_path("bunny.obj"), source / "assets" / "bunny.obj");
  const std::filesystem::path dir =
      std::filesystem::path(::testing::TempDir()) / "shadelab_data_dir";
  std::filesystem::create_directories(dir / "assets");
  std::ofstream(dir / "assets" / "only-here.obj") << "v 0 0 0\n";
  std::filesystem::path overridden, found;
  std::string missing;
  {
    const ScopedEnvironment set("SHADELAB_DATA_DIR", dir.c_str());
    overridden = data_dir();
    found = asset_path("only-here.obj");
    missing = error_message([] { asset_path("bunny.obj"); });
  }
  std::filesystem::remove_all(dir);
  EXPECT_EQ(overridden, dir);
  EXPECT_EQ(found, dir / "assets" / "only-here.obj");
  EXPECT_THAT(missing, HasSubstr((dir / "assets" / "bunny.obj").string()));
  EXPECT_EQ(data_dir(), source);
}

// ---- Fixtures: order, triangulation, merging, normals ----

TEST(LoadMesh, ObjQuadSharesItsVertices) {
  const Mesh quad = load_mesh(fixture("quad.obj"));
  ASSERT_EQ(quad.vertex_count(), 4u);
  EXPECT_EQ(quad.indices, (std::vector<uint32_t>{0, 1, 2, 0, 2, 3}));
  EXPECT_EQ(quad.positions, (std::vector<float>{0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0}));
  for (uint32_t v = 0; v < 4; ++v) EXPECT_EQ(normal(quad, v), glm::dvec3(0, 0, 1));
}

TEST(LoadMesh, PolygonIsTriangulatedInItsPlace) {
  const Mesh mesh = load_mesh(fixture("polygon.obj"));
  ASSERT_EQ(mesh.triangle_count(), 5u);  // 1 + (5 - 2) + 1
  EXPECT_EQ(mesh.vertex_count(), 8u);    // 8 distinct corners
  expect_valid_indices(mesh, "polygon");
  // Triangles 0 and 4 are the file's first and last faces, corners in order.
  EXPECT_EQ(corner(mesh, 0, 0), glm::dvec3(5, 0, 0));
  EXPECT_EQ(corner(mesh, 0, 1), glm::dvec3(6, 0, 0));
  EXPECT_EQ(corner(mesh, 0, 2), glm::dvec3(5, 1, 0));
  EXPECT_EQ(corner(mesh, 4, 0), glm::dvec3(6, 0, 0));
  EXPECT_EQ(corner(mesh, 4, 1), glm::dvec3(5, 1, 0));
  EXPECT_EQ(corner(mesh, 4, 2), glm::dvec3(2, 2, 0));
  // Triangles 1-3 tile the pentagon (0,0) (1,0) (2,2) (1,1) (0,1): its corners only,
  // each one used, counter-clockwise like it, areas summing to its area 3/2.
  const std::set<std::pair<double, double>> pentagon = {{0, 0}, {1, 0}, {2, 2}, {1, 1}, {0, 1}};
  std::set<std::pair<double, double>> used;
  double area = 0;
  for (uint32_t t = 1; t <= 3; ++t) {
    for (uint32_t k = 0; k < 3; ++k) {
      const glm::dvec3 p = corner(mesh, t, k);
      EXPECT_EQ(p.z, 0.0);
      EXPECT_TRUE(pentagon.count({p.x, p.y})) << "triangle " << t << " corner " << k;
      used.insert({p.x, p.y});
    }
    const glm::dvec3 n = area_vector(mesh, t);
    EXPECT_GT(n.z, 0.0) << "triangle " << t;
    area += n.z / 2;
  }
  EXPECT_EQ(used, pentagon);
  EXPECT_DOUBLE_EQ(area, 1.5);
}

// Triangle i of order.obj and order.ply lies at x = 10 i with corners (10i, 0, 0),
// (10i + 1, 0, 0), (10i, 1, 0).
void expect_file_face_order(const Mesh& mesh, const std::string& label) {
  ASSERT_EQ(mesh.triangle_count(), 4u) << label;
  for (uint32_t t = 0; t < 4; ++t) {
    EXPECT_EQ(corner(mesh, t, 0), glm::dvec3(10 * t, 0, 0)) << label << " triangle " << t;
    EXPECT_EQ(corner(mesh, t, 1), glm::dvec3(10 * t + 1, 0, 0)) << label << " triangle " << t;
    EXPECT_EQ(corner(mesh, t, 2), glm::dvec3(10 * t, 1, 0)) << label << " triangle " << t;
    for (uint32_t k = 0; k < 3; ++k)
      EXPECT_EQ(normal(mesh, mesh.indices[3 * t + k]), glm::dvec3(0, 0, 1)) << label;
  }
}

TEST(LoadMesh, FaceOrderIsTheFilesAcrossMaterialsAndObjects) {
  const Mesh obj = load_mesh(fixture("order.obj"));
  expect_file_face_order(obj, "order.obj");
  // OBJ vertices are numbered by first appearance in the faces, not by `v` line.
  EXPECT_EQ(obj.indices, (std::vector<uint32_t>{0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11}));
  const Mesh ply = load_mesh(fixture("order.ply"));
  expect_file_face_order(ply, "order.ply");
  // PLY keeps the file's vertices and indices.
  EXPECT_EQ(ply.indices, (std::vector<uint32_t>{9, 10, 11, 6, 7, 8, 3, 4, 5, 0, 1, 2}));
  EXPECT_EQ(position(ply, 0), glm::dvec3(30, 0, 0));
}

TEST(LoadMesh, MissingNormalsAreAreaWeighted) {
  // The fold A(0,0,0) B(1,0,0) C(0,2,0) D(0,0,1), triangles A B C and A D B:
  // (B - A) x (C - A) = (1,0,0) x (0,2,0) = (0,0,2) and (D - A) x (B - A) = (0,0,1) x (1,0,0)
  // = (0,1,0). A and B touch both: (0,1,2) / sqrt(5) (an unweighted average would give
  // (0,1,1) / sqrt(2)); C only the first, (0,0,1); D only the second, (0,1,0).
  const double s = std::sqrt(5.0);
  const std::vector<glm::dvec3> expected = {
      {0, 1 / s, 2 / s}, {0, 1 / s, 2 / s}, {0, 0, 1}, {0, 1, 0}};
  for (const char* name : {"no_normals.obj", "no_normals.ply"}) {
    const Mesh mesh = load_mesh(fixture(name));
    ASSERT_EQ(mesh.vertex_count(), 4u) << name;
    EXPECT_EQ(mesh.indices, (std::vector<uint32_t>{0, 1, 2, 0, 3, 1})) << name;
    for (uint32_t v = 0; v < 4; ++v)
      EXPECT_LT(glm::length(normal(mesh, v) - expected[v]), 1e-7) << name << " vertex " << v;
  }
}

// The quad of make_fixtures.py: float32 positions and normals, which a loader that goes
// through text or renormalizes would change.
const std::vector<float> kQuadPositions = {0.1f, 0.2f, 0.5f, 1.1f, 0.2f, 0.5f,
                                           1.1f, 1.2f, 0.5f, 0.1f, 1.2f, 0.5f};
const std::vector<float> kQuadNormals = {0.0f, 0.0f, 1.0f,  0.1f, 0.0f, 0.995f,
                                         0.1f, 0.1f, 0.99f, 0.0f, 0.1f, 0.995f};

TEST(LoadMesh, GltfAndGlbKeepVerticesIndicesAndNormalsExactly) {
  for (const char* name : {"quad.gltf", "quad.glb"}) {
    const Mesh mesh = load_mesh(fixture(name));
    EXPECT_EQ(mesh.positions, kQuadPositions) << name;
    EXPECT_EQ(mesh.normals, kQuadNormals) << name;
    EXPECT_EQ(mesh.indices, (std::vector<uint32_t>{0, 1, 2, 0, 2, 3})) << name;
  }
}

TEST(LoadMesh, GltfBufferUriIsPercentDecoded) {
  // The URI spells the file name's spaces as %20 (RFC 3986); no file has the encoded name.
  ASSERT_TRUE(std::filesystem::exists(fixture("quad with spaces.bin")));
  ASSERT_FALSE(std::filesystem::exists(fixture("quad%20with%20spaces.bin")));
  for (const bool isolate : {true, false}) {
    const Mesh mesh = load_mesh(fixture("encoded_uri.gltf"),
                                {.reference_folders = {}, .isolate_import = isolate});
    EXPECT_EQ(mesh.positions, kQuadPositions) << "isolated " << isolate;
    EXPECT_EQ(mesh.normals, kQuadNormals) << "isolated " << isolate;
    EXPECT_EQ(mesh.indices, (std::vector<uint32_t>{0, 1, 2, 0, 2, 3})) << "isolated " << isolate;
  }
}

TEST(LoadMesh, BinaryPlyKeepsNormalsExactlyAndTriangulatesItsQuad) {
  const Mesh mesh = load_mesh(fixture("quad_binary.ply"));
  EXPECT_EQ(mesh.positions, kQuadPositions);
  EXPECT_EQ(mesh.normals, kQuadNormals);
  ASSERT_EQ(mesh.triangle_count(), 2u);
  expect_valid_indices(mesh, "quad_binary.ply");
  double area = 0;
  for (uint32_t t = 0; t < 2; ++t) {
    const glm::dvec3 n = area_vector(mesh, t);
    EXPECT_GT(n.z, 0.0);
    area += n.z / 2;
  }
  EXPECT_NEAR(area, 1.0, 1e-6);  // the unit quad, float32 corners
}

TEST(LoadMesh, GltfNodesAreConcatenatedInOrderWithTheirTransforms) {
  // Scene nodes 0 (mesh 0), 1 (mesh 1 translated +10 x; child 2: mesh 0 turned 90 degrees
  // about x, then translated by its parent), 3 (mesh 0 mirrored in x).
  const Mesh mesh = load_mesh(fixture("scene.gltf"));
  ASSERT_EQ(mesh.triangle_count(), 4u);
  ASSERT_EQ(mesh.vertex_count(), 12u);
  const std::vector<std::vector<glm::dvec3>> expected_positions = {
      {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}},
      {{10, 0, 0}, {12, 0, 0}, {10, 0, -2}},
      {{10, 0, 0}, {11, 0, 0}, {10, 0, 1}},  // about x by 90 degrees: (x, y, z) -> (x, -z, y)
      {{0, 0, 0}, {0, 1, 0}, {-1, 0, 0}},    // mirrored, last two corners swapped
  };
  const std::vector<glm::dvec3> expected_normals = {{0, 0, 1}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}};
  for (uint32_t t = 0; t < 4; ++t) {
    for (uint32_t k = 0; k < 3; ++k) {
      const uint32_t v = mesh.indices[3 * t + k];
      EXPECT_LT(glm::length(position(mesh, v) - expected_positions[t][k]), 1e-6)
          << "triangle " << t << " corner " << k;
      EXPECT_LT(glm::length(normal(mesh, v) - expected_normals[t]), 1e-6)
          << "triangle " << t << " corner " << k;
    }
    // Every copy stays counter-clockwise about its normal, the mirrored one included.
    EXPECT_GT(glm::dot(area_vector(mesh, t), expected_normals[t]), 0.0) << "triangle " << t;
  }
  // The untransformed copy keeps the file's values bit for bit.
  for (uint32_t v = 0; v < 3; ++v) EXPECT_EQ(normal(mesh, v), glm::dvec3(0, 0, 1));
}

// ---- Bad input ----

// load_mesh(path)'s message: it names the file, is one line, and contains `expected`.
void expect_load_error(const std::filesystem::path& path,
                       const std::vector<std::string>& expected) {
  const std::string message = load_error_within(path, std::chrono::seconds(20));
  EXPECT_THAT(message, HasSubstr(path.string()));
  EXPECT_THAT(message, Not(HasSubstr("\n")));
  for (const std::string& part : expected) EXPECT_THAT(message, HasSubstr(part)) << path;
}

TEST(LoadMeshErrors, MissingEmptyAndUnknownFiles) {
  expect_load_error(fixture("no_such_file.obj"), {"no such file"});
  expect_load_error(fixture("empty.obj"), {"is empty"});
  expect_load_error(fixture("quad.stl"), {"unknown extension '.stl'"});
  expect_load_error(fixture(""), {"unknown extension"});
  const std::filesystem::path dir =
      std::filesystem::path(::testing::TempDir()) / "shadelab_mesh_dir.obj";
  std::filesystem::create_directories(dir);
  expect_load_error(dir, {"is not a regular file"});
  std::filesystem::remove_all(dir);
}

TEST(LoadMeshErrors, MalformedObj) {
  expect_load_error(fixture("truncated.obj"), {"line 8", "face with 2 corners"});
  expect_load_error(fixture("out_of_range.obj"), {"line 7", "vertex index 9", "has 4"});
}

TEST(LoadMeshErrors, MalformedPly) {
  expect_load_error(fixture("malformed.ply"), {"line 11", "'zz' is not a number"});
  // Assimp 5.2 loops forever on this header; the check stops at the end of the file.
  expect_load_error(fixture("no_end_header.ply"), {"no end_header", "line 8"});
  // Assimp 5.2 crashes on this one, and repeats the last face of the next.
  expect_load_error(fixture("truncated_binary.ply"), {"truncated", "element face"});
  expect_load_error(fixture("truncated.ply"), {"1 of the 2 items of element face"});
}

TEST(LoadMeshErrors, MalformedGltf) {
  expect_load_error(fixture("malformed.gltf"), {"malformed glTF JSON", "line"});
  expect_load_error(fixture("short_buffer.gltf"), {"accessors[0]"});
  // Assimp 5.2 drops the triangle whose index is out of range.
  expect_load_error(fixture("out_of_range.gltf"), {"2 triangles but Assimp read 1"});
}

// Files made here: each is one known way Assimp would misread or crash.
class LoadMeshWrittenFiles : public ::testing::Test {
 protected:
  std::filesystem::path write(const std::string& name, const std::string& contents) {
    const std::filesystem::path path =
        std::filesystem::path(::testing::TempDir()) / ("shadelab_test_mesh_" + name);
    std::ofstream(path, std::ios::binary) << contents;
    written_.push_back(path);
    return path;
  }
  void TearDown() override {
    for (const std::filesystem::path& path : written_) std::filesystem::remove(path);
  }

 private:
  std::vector<std::filesystem::path> written_;
};

TEST_F(LoadMeshWrittenFiles, ObjThatAssimpWouldMisread) {
  const std::string triangle = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
  expect_load_error(write("bom.obj", "\xEF\xBB\xBF" + triangle), {"byte-order mark"});
  expect_load_error(write("two.obj", "v 0 0\n" + triangle), {"line 1", "'v' with 2 coordinates"});
  expect_load_error(write("word.obj", "v 0 x 0\n" + triangle), {"line 1", "'x' is not a number"});
  expect_load_error(write("line.obj", triangle + "l 1 2\n"), {"line 5", "lines"});
  expect_load_error(write("relative.obj", triangle + "f -1 -2 -4\n"),
                    {"line 5", "relative vertex index -4"});
  expect_load_error(write("zero.obj", triangle + "f 0 1 2\n"), {"line 5", "'0'"});
  expect_load_error(write("mixed.obj", triangle + "vn 0 0 1\nf 1//1 2//1 3//1\n"),
                    {"line 6", "face with normals, but the face on line 4 has none"});
  expect_load_error(write("no_faces.obj", "v 0 0 0\n"), {"has no faces"});
  expect_load_error(write("nan.obj", "v 0 0 0\nv 1 0 0\nv 0 1e999 0\nf 1 2 3\n"),
                    {"non-finite position"});
  // Negative (relative) indices that stay in range are fine.
  EXPECT_EQ(load_mesh(write("relative_ok.obj", triangle + "f -3 -2 -1\n")).triangle_count(), 2u);
}

TEST_F(LoadMeshWrittenFiles, PlyAndGlbThatAssimpWouldMisread) {
  const std::string header =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
  const std::string vertices = "0 0 0\n1 0 0\n0 1 0\n";
  expect_load_error(write("index.ply", header + vertices + "3 0 1 3\n"),
                    {"line 13", "vertex index 3 but the file has 3"});
  expect_load_error(write("negative.ply", header + vertices + "3 0 -1 2\n"), {"vertex index -1"});
  expect_load_error(write("line.ply", header + vertices + "2 0 1\n"), {"2 vertices"});
  expect_load_error(write("short.ply", header + vertices + "3 0 1\n"), {"too few values"});
  expect_load_error(write("no_ply.ply", "plx\n"), {"'ply'"});
  std::string big_count = header;
  big_count.replace(big_count.find("vertex 3"), 8, "vertex 99999999999");
  expect_load_error(write("big.ply", big_count), {"99999999999 vertices"});
  // A GLB whose JSON chunk claims more bytes than the file holds (Assimp allocates them).
  std::string glb = "glTF";
  auto u32 = [](uint32_t value) {
    return std::string{char(value & 0xFF), char(value >> 8 & 0xFF), char(value >> 16 & 0xFF),
                       char(value >> 24)};
  };
  glb += u32(2) + u32(24) + u32(0x7FFFFFF0) + "JSON" + "{}  ";
  expect_load_error(write("chunk.glb", glb), {"claims 2147483632 bytes"});
}

TEST_F(LoadMeshWrittenFiles, GltfThatAssimpWouldMisread) {
  // Nested 200,000 deep: Assimp's recursive JSON parser overflows the stack.
  const std::string nested =
      "{\"asset\":{\"version\":\"2.0\"},\"extras\":" + std::string(200000, '[') +
      std::string(200000, ']') + "}";
  expect_load_error(write("nested.gltf", nested), {"nested more than 256"});
  expect_load_error(write("version.gltf", R"({"asset":{"version":"1.0"}})"), {"glTF version 1.0"});
  expect_load_error(
      write(
          "lines.gltf",
          R"({"asset":{"version":"2.0"},"meshes":[{"primitives":[{"attributes":{"POSITION":0},"mode":1}]}],"accessors":[{"count":2}]})"),
      {"meshes[0].primitives[0]", "mode 1"});
  expect_load_error(
      write(
          "accessor.gltf",
          R"({"asset":{"version":"2.0"},"meshes":[{"primitives":[{"attributes":{"POSITION":3}}]}]})"),
      {"names accessor 3"});
}

// A one-triangle glTF whose buffer (36 bytes of positions) and second image are the URIs
// given, spelt into the JSON as they are.
std::string gltf_triangle(const std::string& buffer_uri, const std::string& image_uri) {
  std::string text = R"({"asset": {"version": "2.0"},
    "buffers": [{"uri": "BUFFER", "byteLength": 36}],
    "images": [{"uri": "wood.png"}, {"uri": "IMAGE"}],
    "bufferViews": [{"buffer": 0, "byteLength": 36}],
    "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
    "nodes": [{"mesh": 0}], "scenes": [{"nodes": [0]}], "scene": 0})";
  text.replace(text.find("BUFFER"), 6, buffer_uri);
  text.replace(text.find("IMAGE"), 5, image_uri);
  return text;
}

TEST_F(LoadMeshWrittenFiles, GltfUrisWithBadPercentEncodingsAreRefused) {
  int file = 0;
  // '%' must be followed by two hexadecimal digits (RFC 3986, section 2.1).
  for (const std::string uri : {"tri%zz.bin", "tri%.bin", "tri.bin%", "tri%2.bin", "%g0tri.bin"})
    expect_load_error(
        write("percent_" + std::to_string(file++) + ".gltf", gltf_triangle(uri, "wood.png")),
        {"buffers[0].uri '" + uri + "'", "percent-encoding"});
  expect_load_error(write("percent_image.gltf", gltf_triangle("tri.bin", "wood%2x.png")),
                    {"images[1].uri 'wood%2x.png'", "percent-encoding"});
  // A NUL byte cannot be part of a file name; Assimp would cut the name there.
  expect_load_error(write("percent_nul.gltf", gltf_triangle("tri.bin%00.png", "wood.png")),
                    {"buffers[0].uri 'tri.bin%00.png'", "NUL"});
}

// ---- The dragon (tools/fetch_dragon.sh) ----

// A PLY's first and last face lines' indices and its element counts, read as text.
struct PlyFaces {
  uint64_t vertices = 0, faces = 0;
  std::vector<uint32_t> first, last;
};

PlyFaces read_ply_faces(const std::filesystem::path& path) {
  PlyFaces ply;
  std::ifstream in(path);
  std::string line, word;
  while (std::getline(in, line) && line != "end_header") {
    std::istringstream words(line);
    std::string element;
    words >> word >> element;
    uint64_t count = 0;
    if (word == "element" && words >> count)
      (element == "vertex" ? ply.vertices : ply.faces) = count;
  }
  for (uint64_t v = 0; v < ply.vertices; ++v) std::getline(in, line);
  auto indices_of = [](const std::string& text) {
    std::istringstream words(text);
    uint32_t count = 0, index = 0;
    words >> count;
    std::vector<uint32_t> indices;
    while (words >> index) indices.push_back(index);
    return indices;
  };
  std::getline(in, line);
  ply.first = indices_of(line);
  std::string last = line;
  while (std::getline(in, line))
    if (!line.empty()) last = line;
  ply.last = indices_of(last);
  return ply;
}

TEST(Dragon, FullDragonLoadsWithEveryFaceInOrder) {
  const std::optional<std::filesystem::path> path = find_dragon("full");
  if (!path) {
    std::ostringstream dirs;
    for (const std::filesystem::path& dir : dragon_search_dirs()) dirs << " " << dir.string();
    GTEST_SKIP() << "the dragon is not fetched (looked in" << dirs.str()
                 << "); run tools/fetch_dragon.sh";
  }
  const PlyFaces ply = read_ply_faces(*path);
  ASSERT_EQ(ply.faces, 871414u);
  const Mesh dragon = load_mesh(*path);
  EXPECT_EQ(dragon.triangle_count(), 871414u);
  EXPECT_EQ(dragon.vertex_count(), 437645u);
  ASSERT_EQ(ply.first.size(), 3u);
  ASSERT_EQ(ply.last.size(), 3u);
  for (uint32_t k = 0; k < 3; ++k) {
    EXPECT_EQ(dragon.indices[k], ply.first[k]);
    EXPECT_EQ(dragon.indices[dragon.indices.size() - 3 + k], ply.last[k]);
  }
  expect_valid_indices(dragon, "dragon");
  expect_unit_normals(dragon, "dragon");
  const Bounds box = bounds(dragon);  // assets/README.md's table
  EXPECT_NEAR(box.min.x, -0.108, 0.0005);
  EXPECT_NEAR(box.max.y, 0.197, 0.0005);
}

TEST(Dragon, DecimatedLevelsLoadWithTheirCounts) {
  const std::vector<std::tuple<const char*, uint32_t, uint32_t>> levels = {
      {"res2", 100250, 202520}, {"res3", 22998, 47794}, {"res4", 5205, 11102}};
  int found = 0;
  for (const auto& [level, vertices, triangles] : levels) {
    const std::optional<std::filesystem::path> path = find_dragon(level);
    if (!path) continue;
    ++found;
    const Mesh dragon = load_mesh(*path);
    EXPECT_EQ(dragon.vertex_count(), vertices) << level;
    EXPECT_EQ(dragon.triangle_count(), triangles) << level;
  }
  if (found == 0) GTEST_SKIP() << "the dragon is not fetched; run tools/fetch_dragon.sh";
}

}  // namespace
TEST(LoadMeshReferences, FilesOutsideTheModelsFolderAreRefused) {
  // model/ holds the models; a material library and a glTF buffer sit beside it, outside.
  const std::filesystem::path root =
      std::filesystem::path(::testing::TempDir()) / "shadelab_test_mesh_references";
  const std::filesystem::path folder = root / "model";
  std::filesystem::remove_all(root);
  std::filesystem::create_directories(folder);
  auto write = [](const std::filesystem::path& path, const std::string& contents) {
    std::ofstream(path, std::ios::binary) << contents;
    return path;
  };
  const std::string triangle = "v 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl red\nf 1 2 3\n";
  const std::string material = "newmtl red\nKd 1 0 0\n";
  write(root / "outside.mtl", material);
  write(folder / "inside.mtl", material);
  write(root / "outside.bin", std::string(64, '\0'));

  // A material library beside the model is read.
  EXPECT_EQ(
      load_mesh(write(folder / "inside.obj", "mtllib inside.mtl\n" + triangle)).triangle_count(),
      1u);
  // Up and out: refused, naming the reference. (An OBJ's absolute mtllib path is looked
  // for inside the model's folder by Assimp itself, so it never leaves it.)
  expect_load_error(write(folder / "up.obj", "mtllib ../outside.mtl\n" + triangle),
                    {"outside.mtl", "outside the model's folder"});
  const std::string gltf = R"({"asset": {"version": "2.0"},
    "buffers": [{"uri": "URI", "byteLength": 36}],
    "bufferViews": [{"buffer": 0, "byteLength": 36}],
    "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                   "min": [0, 0, 0], "max": [0, 0, 0]}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
    "nodes": [{"mesh": 0}], "scenes": [{"nodes": [0]}], "scene": 0})";
  // A glTF buffer up and out is refused by the confinement; by absolute path, Assimp looks
  // for it inside the model's folder (as for an OBJ), and fails to find it there.
  std::string up = gltf, absolute = gltf;
  up.replace(up.find("URI"), 3, "../outside.bin");
  absolute.replace(absolute.find("URI"), 3, (root / "outside.bin").string());
  expect_load_error(write(folder / "up.gltf", up), {"outside.bin", "outside the model's folder"});
  expect_load_error(write(folder / "absolute.gltf", absolute),
                    {"could not open referenced file", "outside.bin"});
  std::filesystem::remove_all(root);
}

TEST(LoadMeshReferences, PercentEncodedEscapesAreRefusedNamingTheField) {
  // model/ holds the models; outside.bin, a triangle's positions, sits beside it, outside.
  const std::filesystem::path root =
      std::filesystem::path(::testing::TempDir()) / "shadelab_test_mesh_encoded_references";
  const std::filesystem::path folder = root / "model";
  std::filesystem::remove_all(root);
  std::filesystem::create_directories(folder);
  const std::vector<float> triangle = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const std::string bytes(reinterpret_cast<const char*>(triangle.data()),
                          triangle.size() * sizeof(float));
  std::ofstream(root / "outside.bin", std::ios::binary) << bytes;
  std::ofstream(folder / "inside.bin", std::ios::binary) << bytes;
  auto write = [&](const std::string& name, const std::string& buffer, const std::string& image) {
    std::ofstream(folder / name, std::ios::binary) << gltf_triangle(buffer, image);
    return folder / name;
  };
  // Each decodes to ../outside.bin: '.' and '/' spelt in either case, or only the '/'.
  int file = 0;
  for (const std::string uri : {"%2e%2e%2foutside.bin", "%2E%2E%2Foutside.bin", "..%2foutside.bin",
                                "sub%2f..%2f..%2foutside.bin"})
    expect_load_error(write("escape_" + std::to_string(file++) + ".gltf", uri, "wood.png"),
                      {"buffers[0].uri '" + uri + "'", "outside the model's folder"});
  expect_load_error(write("escape_image.gltf", "inside.bin", "..%2Fwood.png"),
                    {"images[1].uri '..%2Fwood.png'", "outside the model's folder"});
  // Where the caller allows the folder above, the same reference is read from there.
  const Mesh allowed = load_mesh(write("allowed.gltf", "..%2foutside.bin", "wood.png"),
                                 {.reference_folders = {root}});
  EXPECT_EQ(allowed.positions, triangle);
  EXPECT_EQ(allowed.indices, (std::vector<uint32_t>{0, 1, 2}));
  std::filesystem::remove_all(root);
}

}  // namespace shadelab
