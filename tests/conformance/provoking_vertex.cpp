// Case 2: the provoking vertex. Lists, strips and fans, some clipped at x or at the near
// plane, and lists and strips with adjacency, drawn with the FIRST and the LAST convention: the
// flat attribute of vertex k is (k + 1, random, random, random), so the flat value a pixel gets
// names the vertex that provoked it, which must be glProvokingVertex's table's for both llvmpipe
// and shadelab, bit for bit the same.
#include <cinttypes>
#include <cstring>
#include <map>
#include <numbers>
#include <ostream>

#include "conformance.h"

namespace shadelab::conformance {
namespace {

// glProvokingVertex's table: the provoking vertex of triangle i (0-based).
uint32_t expected_provoking(sl::Topology topology, sl::ProvokingVertex pv, uint32_t i) {
  const bool first = pv == sl::ProvokingVertex::First;
  switch (topology) {
    case sl::Topology::TriangleList:
      return first ? 3 * i : 3 * i + 2;
    case sl::Topology::TriangleStrip:
      return first ? i : i + 2;
    case sl::Topology::TriangleFan:
      return first ? i + 1 : i + 2;
    case sl::Topology::TrianglesAdjacency:
      return first ? 6 * i : 6 * i + 4;
    case sl::Topology::TriangleStripAdjacency:
      return first ? 2 * i : 2 * i + 4;
  }
  return 0;
}

// The vertex that provokes each primitive of `draw`, by gl_PrimitiveID: the table over each
// run of elements between restart indices (the whole draw without them), primitive ids
// counting on across runs, and an element's vertex its index plus the base vertex.
std::vector<uint32_t> table_provoking_vertices(const DrawCall& draw) {
  const bool indexed = !draw.indices.empty();
  const uint32_t n = uint32_t(indexed ? draw.indices.size() : draw.vertices.size());
  std::vector<uint32_t> vertices;
  uint32_t start = 0;
  for (uint32_t e = 0; e <= n; ++e) {
    if (e < n && !(indexed && draw.restart_index && draw.indices[e] == *draw.restart_index))
      continue;
    const uint32_t count = e - start;
    uint32_t primitives = 0;
    switch (draw.topology) {
      case sl::Topology::TriangleList:
        primitives = count / 3;
        break;
      case sl::Topology::TriangleStrip:
      case sl::Topology::TriangleFan:
        primitives = count >= 3 ? count - 2 : 0;
        break;
      case sl::Topology::TrianglesAdjacency:
        primitives = count / 6;
        break;
      case sl::Topology::TriangleStripAdjacency:
        primitives = count >= 6 ? (count - 4) / 2 : 0;
        break;
    }
    for (uint32_t i = 0; i < primitives; ++i) {
      const uint32_t element = start + expected_provoking(draw.topology, draw.provoking, i);
      vertices.push_back(indexed ? uint32_t(int64_t(draw.indices[element]) + draw.base_vertex)
                                 : element);
    }
    start = e + 1;
  }
  return vertices;
}

struct ProvokingScene {
  Scene scene;
  bool exact_coverage;  // false where the geometry is clipped
  friend void PrintTo(const ProvokingScene& s, std::ostream* os) { *os << s.scene.name; }
};

std::vector<ProvokingScene> provoking_scenes() {
  testing::Rng rng(2001);
  struct Geometry {
    std::string name;
    DrawCall draw;  // all of the draw but its convention
    bool exact_coverage;
  };
  const auto geometry = [](std::string name, sl::Topology topology, std::vector<Vertex> vertices,
                           bool exact_coverage) {
    Geometry g{std::move(name), {}, exact_coverage};
    g.draw.topology = topology;
    g.draw.vertices = std::move(vertices);
    return g;
  };
  std::vector<Geometry> geometries;
  {  // list: 8 x 8 cells, one random triangle each
    Geometry g = geometry("list (64 triangles)", sl::Topology::TriangleList, {}, true);
    for (int cy = 0; cy < 8; ++cy)
      for (int cx = 0; cx < 8; ++cx) {
        ClipTriangle p;
        for (vec4& v : p) {
          // z, y, x: the order the scenes were first drawn in (as GCC evaluates a call's
          // arguments), so that the seed still gives the same scenes.
          const double z = rng.range(0.1, 0.9);
          const double y = cy * 32 + 1 + rng.range(0, 30);
          const double x = cx * 32 + 1 + rng.range(0, 30);
          v = clip_from_window(x, y, z, 1.0);
        }
        if (rng.coin()) std::swap(p[1], p[2]);
        for (const vec4& v : p) g.draw.vertices.push_back({v, vec4(0.0f), vec4(0.0f)});
      }
    geometries.push_back(g);
  }
  auto strip = [&](double x0, double x1, double y0, double y1, int columns, double w,
                   double near_dip_z) {
    std::vector<Vertex> v;
    for (int k = 0; k <= columns; ++k) {
      const double x = x0 + (x1 - x0) * k / columns;
      const double jitter = rng.range(-2, 2);
      const double z_bottom =
          (near_dip_z != 0.0 && k == columns / 2) ? near_dip_z : rng.range(0.1, 0.9);
      v.push_back({clip_from_window(x + jitter, y0, z_bottom, w), vec4(0.0f), vec4(0.0f)});
      v.push_back({clip_from_window(x + (x1 - x0) / columns / 2, y1, rng.range(0.1, 0.9), w),
                   vec4(0.0f), vec4(0.0f)});
    }
    return v;
  };
  geometries.push_back(geometry("strip (40 triangles)", sl::Topology::TriangleStrip,
                                strip(8, 248, 10, 70, 20, 1.0, 0.0), true));
  geometries.push_back(geometry("strip, w = 2 (30 triangles)", sl::Topology::TriangleStrip,
                                strip(8, 248, 80, 120, 15, 2.0, 0.0), true));
  {  // fan: hub + 25 ring vertices over 330 degrees
    Geometry g = geometry("fan (24 triangles)", sl::Topology::TriangleFan, {}, true);
    g.draw.vertices.push_back({clip_from_window(128.3, 180.6, 0.5, 1.0), vec4(0.0f), vec4(0.0f)});
    for (int k = 0; k < 25; ++k) {
      const double a = k * (330.0 / 24.0) * std::numbers::pi / 180.0;
      g.draw.vertices.push_back(
          {clip_from_window(128.3 + 70 * std::cos(a), 180.6 + 70 * std::sin(a) * 0.9,
                            rng.range(0.1, 0.9), 1.0),
           vec4(0.0f), vec4(0.0f)});
    }
    geometries.push_back(g);
  }
  // Partly off screen (piglit's flat-shaded strip off screen) and through the near plane:
  // the clipper must keep the original provoking vertex.
  geometries.push_back(geometry("strip partly off screen (x in [-90,346])",
                                sl::Topology::TriangleStrip,
                                strip(-90, 346, 130, 170, 16, 1.0, 0.0), false));
  geometries.push_back(geometry("strip through the near plane", sl::Topology::TriangleStrip,
                                strip(8, 248, 200, 250, 12, 1.0, -0.6), false));
  {  // fan whose hub is behind the near plane
    Geometry g = geometry("fan, hub behind the near plane", sl::Topology::TriangleFan, {}, false);
    g.draw.vertices.push_back({vec4(-0.6f, -0.2f, -2.0f, 1.0f), vec4(0.0f), vec4(0.0f)});
    for (int k = 0; k < 9; ++k) {
      const double a = k * 35.0 * std::numbers::pi / 180.0;
      g.draw.vertices.push_back(
          {clip_from_window(60 + 40 * std::cos(a), 100 + 40 * std::sin(a), 0.5, 1.0), vec4(0.0f),
           vec4(0.0f)});
    }
    geometries.push_back(g);
  }
  // The list and the first strip again, each element followed by an adjacent vertex in
  // the far corner, which neither renderer may draw.
  const auto with_adjacency = [&](const Geometry& g, sl::Topology topology, const char* name) {
    Geometry adjacent = geometry(name, topology, {}, g.exact_coverage);
    for (const Vertex& v : g.draw.vertices) {
      adjacent.draw.vertices.push_back(v);
      adjacent.draw.vertices.push_back(
          {clip_from_window(kW - 2.5, kH - 2.5, 0.5, 1.0), vec4(0.0f), vec4(0.0f)});
    }
    return adjacent;
  };
  geometries.push_back(with_adjacency(geometries[0], sl::Topology::TrianglesAdjacency,
                                      "triangles with adjacency (64 triangles)"));
  geometries.push_back(with_adjacency(geometries[1], sl::Topology::TriangleStripAdjacency,
                                      "strip with adjacency (40 triangles)"));
  // Indexed draws: the first strip and the fan with a restart index every few elements,
  // and the list behind 10 vertices it skips with a base vertex, its indices reversed.
  const auto restarted = [&](const Geometry& g, uint32_t run, const char* name) {
    Geometry r = geometry(name, g.draw.topology, g.draw.vertices, g.exact_coverage);
    r.draw.restart_index = 0xFFFFu;
    for (uint32_t k = 0; k < g.draw.vertices.size(); ++k) {
      if (k > 0 && k % run == 0) r.draw.indices.push_back(*r.draw.restart_index);
      r.draw.indices.push_back(k);
    }
    return r;
  };
  geometries.push_back(restarted(geometries[1], 7, "strip restarted every 7 elements"));
  geometries.push_back(restarted(geometries[3], 5, "fan restarted every 5 elements"));
  {
    Geometry g = geometry("list, reversed indices, base vertex 10", sl::Topology::TriangleList,
                          std::vector<Vertex>(10, geometries[0].draw.vertices[0]), true);
    g.draw.vertices.insert(g.draw.vertices.end(), geometries[0].draw.vertices.begin(),
                           geometries[0].draw.vertices.end());
    g.draw.base_vertex = 10;
    for (uint32_t k = uint32_t(geometries[0].draw.vertices.size()); k-- > 0;)
      g.draw.indices.push_back(k);
    geometries.push_back(g);
  }
  {
    Geometry g = restarted(geometries[1], 9, "strip restarted every 9 elements, base vertex 3");
    g.draw.vertices.insert(g.draw.vertices.begin(), 3, g.draw.vertices[0]);
    g.draw.base_vertex = 3;
    geometries.push_back(g);
  }
  // Instanced: the fan four times from base instance 1 (whole-pixel offsets, exact in
  // float on both sides), and the restarted strip three times with divisor 2.
  {
    Geometry g = geometries[3];
    g.name = "fan, 3 instances from base instance 1";
    g.draw.instances = {vec4(0, 0, 5, 0), vec4(-50, -100, 6, 0), vec4(50, -100, 7, 0),
                        vec4(0, -50, 8, 0)};
    g.draw.instance_count = 3;
    g.draw.base_instance = 1;
    geometries.push_back(g);
  }
  {
    Geometry g = restarted(geometries[1], 7, "strip restarted, 3 instances, divisor 2");
    g.draw.instances = {vec4(0, 0, 5, 0), vec4(0, 90, 6, 0)};
    g.draw.instance_count = 3;
    g.draw.divisor = 2;
    geometries.push_back(g);
  }
  for (Geometry& g : geometries)
    for (uint32_t k = 0; k < g.draw.vertices.size(); ++k) {
      const float w = float(rng.range(-1, 1)), z = float(rng.range(-1, 1));  // w, z, y as first
      const float y = float(rng.range(-1, 1));
      g.draw.vertices[k].flat = vec4(float(k + 1), y, z, w);
    }

  std::vector<ProvokingScene> scenes;
  for (const Geometry& g : geometries)
    for (sl::ProvokingVertex pv : {sl::ProvokingVertex::First, sl::ProvokingVertex::Last}) {
      ProvokingScene s{{}, g.exact_coverage};
      s.scene.name = g.name + (pv == sl::ProvokingVertex::First ? " FIRST" : " LAST");
      DrawCall draw = g.draw;
      draw.provoking = pv;
      s.scene.draws.push_back(draw);
      scenes.push_back(s);
    }
  return scenes;
}

class ProvokingVertex : public Conformance, public ::testing::WithParamInterface<ProvokingScene> {
 protected:
  ProvokingVertex() : Conformance(Case::ProvokingVertex) {}
};

TEST_P(ProvokingVertex, FlatValuesComeFromTheTablesVertex) {
  const Scene& scene = GetParam().scene;
  const DrawCall& draw = scene.draws.front();
  const Rendered r = render_both(scene);
  const std::vector<uint32_t> provoking = table_provoking_vertices(draw);
  const auto off_table = [&](int prim, int vertex) {
    return prim < 0 || size_t(prim) >= provoking.size() || uint32_t(vertex) != provoking[prim];
  };
  Row flat;
  flat.name = scene.name + ": flat value";
  uint64_t gl_off_table = 0, sl_off_table = 0, mismatches = 0;
  std::map<int, std::pair<int, int>> per_primitive;  // primitive -> (GL vertex, SL vertex)
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      if (r.gl.covered(x, y)) {
        const int prim = r.gl.primitive(x, y);
        const int vert = int(r.gl.at(2, x, y).x) - 1;
        gl_off_table += off_table(prim, vert);
        per_primitive[prim].first = vert;
      }
      if (r.sl.covered(x, y)) {
        const int prim = r.sl.primitive(x, y);
        const int vert = int(r.sl.at(2, x, y).x) - 1;
        sl_off_table += off_table(prim, vert);
        per_primitive[prim].second = vert;
      }
      if (!same_primitive(r, x, y)) continue;
      ++flat.compared;
      const vec4 gf = r.gl.at(2, x, y), sf = r.sl.at(2, x, y);
      if (std::memcmp(&gf, &sf, sizeof gf) != 0 && mismatches++ < report_limit_)
        flat.details.push_back(fmt("pixel (%d,%d) primitive %d: GL %s SL %s", x, y,
                                   r.gl.primitive(x, y), str(gf).c_str(), str(sf).c_str()));
    }
  flat.measure =
      fmt("off the GL table: GL %" PRIu64 " px, SL %" PRIu64 " px", gl_off_table, sl_off_table);
  if (mismatches)
    flat.violate(fmt("flat values differ from GL's bit for bit on %" PRIu64 " pixels", mismatches));
  if (sl_off_table) flat.violate("shadelab's flat values are not the table's vertex's");
  if (gl_off_table)
    flat.violate("GL's flat values are not the table's vertex's: the table is wrong");
  std::string pvs = "provoking vertex per primitive (GL/SL): ";
  int shown = 0;
  for (const auto& [prim, v] : per_primitive)
    if (shown++ < 8) pvs += fmt("%d:%d/%d ", prim, v.first, v.second);
  flat.details.push_back(pvs + (per_primitive.size() > 8 ? "..." : ""));
  check_rows(scene.name, {coverage_row(scene.name, r, GetParam().exact_coverage ? 0 : kUnbounded,
                                       report_limit_),
                          flat});
}

INSTANTIATE_TEST_SUITE_P(Scenes, ProvokingVertex, ::testing::ValuesIn(provoking_scenes()),
                         [](const auto& p) { return test_name(p.param.scene.name); });

class ProvokingVertexExpectations : public Conformance {
 protected:
  ProvokingVertexExpectations() : Conformance(Case::ProvokingVertex) {}
};

TEST_F(ProvokingVertexExpectations, EveryLineNamesAScene) {
  std::vector<std::string> names;
  for (const ProvokingScene& s : provoking_scenes()) names.push_back(s.scene.name);
  expect_lines_name_scenes(names);
}

}  // namespace
}  // namespace shadelab::conformance
