// Scene files: nlohmann-json parses the text; this file walks the document with the key
// path of every value it reads, so any error can name it, and rejects keys it does not
// know (a typo must not silently fall back to a default).
#include "shadelab/scene/scene_file.h"

#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include <glm/ext/matrix_clip_space.hpp>
#include <glm/ext/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <nlohmann/json.hpp>

#include "shadelab/core/types.h"
#include "shadelab/pipeline/renderer.h"

namespace shadelab::scene {
namespace {

using nlohmann::json;

// Resolution bound: the framebuffer's limit.
constexpr int64_t kMaxResolution = kMaxFramebufferSize;
// Tessellation bound for procedural meshes: 4096 x 4096 quads is 33M triangles, more
// than any figure needs, and keeps index arithmetic far from 32-bit overflow.
constexpr int64_t kMaxTessellation = 4096;
// Threads bound: more than any machine this runs on, and it keeps a typo (1000000) from
// starting a million threads.
constexpr int64_t kMaxThreads = 1024;

std::string type_name(const json& value) {
  if (value.is_number()) return "a number";
  if (value.is_string()) return "a string";
  if (value.is_boolean()) return "a boolean";
  if (value.is_array()) return "an array";
  if (value.is_object()) return "an object";
  return "null";
}

// A value in the document and the key path that leads to it.
class Node {
 public:
  Node(const json& value, std::string path, const std::string& source)
      : value_(value), path_(std::move(path)), source_(source) {}

  [[noreturn]] void fail(const std::string& problem) const {
    throw Error(source_ + ": " + (path_.empty() ? std::string() : path_ + ": ") + problem);
  }
  const json& value() const { return value_; }
  const std::string& path() const { return path_; }

  bool has(const char* key) const { return value_.contains(key); }
  Node operator[](const char* key) const {
    return Node(value_.at(key), path_.empty() ? key : path_ + "." + key, source_);
  }
  Node at(size_t index) const {
    return Node(value_.at(index), path_ + "[" + std::to_string(index) + "]", source_);
  }
  size_t size() const { return value_.size(); }

  void expect_object(std::initializer_list<const char*> allowed) const {
    if (!value_.is_object()) fail("expected an object, got " + type_name(value_));
    for (const auto& [key, unused] : value_.items()) {
      bool known = false;
      for (const char* name : allowed) known = known || key == name;
      if (!known) {
        std::string list;
        for (const char* name : allowed) list += std::string(list.empty() ? "" : ", ") + name;
        Node(unused, path_.empty() ? key : path_ + "." + key, source_)
            .fail("unknown key (expected one of: " + list + ")");
      }
    }
  }
  void expect_array() const {
    if (!value_.is_array()) fail("expected an array, got " + type_name(value_));
  }

  double number() const {
    if (!value_.is_number()) fail("expected a number, got " + type_name(value_));
    const double x = value_.get<double>();
    if (!std::isfinite(x)) fail("expected a finite number");
    return x;
  }
  float finite_float() const {
    const double x = number();
    if (std::abs(x) > double(std::numeric_limits<float>::max()))
      fail("expected a number within float range, got " + value_.dump());
    return float(x);
  }
  float float_in(double low, double high) const {
    const double x = number();
    if (x < low || x > high) {
      std::ostringstream message;
      message << "expected a number from " << low << " to " << high << ", got " << value_.dump();
      fail(message.str());
    }
    return float(x);
  }
  int64_t integer(int64_t low, int64_t high) const {
    if (!value_.is_number_integer() && !value_.is_number_unsigned())
      fail("expected an integer, got " + (value_.is_number() ? value_.dump() : type_name(value_)));
    const int64_t x = value_.is_number_unsigned() && value_.get<uint64_t>() > uint64_t(INT64_MAX)
                          ? INT64_MAX
                          : value_.get<int64_t>();
    if (x < low || x > high)
      fail("expected an integer from " + std::to_string(low) + " to " + std::to_string(high) +
           ", got " + value_.dump());
    return x;
  }
  bool boolean() const {
    if (!value_.is_boolean()) fail("expected true or false, got " + type_name(value_));
    return value_.get<bool>();
  }
  std::string string() const {
    if (!value_.is_string()) fail("expected a string, got " + type_name(value_));
    return value_.get<std::string>();
  }
  template <class Enum, size_t K>
  Enum choice(const std::array<std::pair<const char*, Enum>, K>& choices) const {
    const std::string text = string();
    for (const auto& [name, value] : choices)
      if (text == name) return value;
    std::string list;
    for (const auto& [name, value] : choices) list += std::string(list.empty() ? "" : ", ") + name;
    fail("unknown value \"" + text + "\" (expected one of: " + list + ")");
  }
  // K numbers, each finite.
  template <size_t K>
  std::array<float, K> numbers() const {
    const std::string expected = "expected " + std::to_string(K) + " numbers";
    if (!value_.is_array() || value_.size() != K)
      fail(expected + ", got " +
           (value_.is_array() ? std::to_string(value_.size()) + " values" : type_name(value_)));
    std::array<float, K> out;
    for (size_t i = 0; i < K; ++i) {
      if (!value_[i].is_number())
        fail(expected + ", element " + std::to_string(i) + " is " + type_name(value_[i]));
      out[i] = at(i).finite_float();
    }
    return out;
  }
  glm::vec3 vec3() const {
    const auto v = numbers<3>();
    return {v[0], v[1], v[2]};
  }
  // A colour: 3 non-negative numbers.
  glm::vec3 color() const {
    const glm::vec3 c = vec3();
    if (c.x < 0 || c.y < 0 || c.z < 0) fail("expected 3 non-negative numbers");
    return c;
  }
  // 16 numbers, column-major as glm and GL store matrices.
  glm::mat4 matrix() const {
    const auto v = numbers<16>();
    return glm::make_mat4(v.data());
  }

 private:
  const json& value_;
  std::string path_;
  const std::string& source_;
};

constexpr std::array kEvaluations{std::pair{"per-vertex", Evaluation::PerVertex},
                                  std::pair{"per-fragment", Evaluation::PerFragment}};
constexpr std::array kNormalMatrices{
    std::pair{"inverse-transpose", shaders::NormalMatrixMode::InverseTranspose},
    std::pair{"upper-left", shaders::NormalMatrixMode::UpperLeft}};
constexpr std::array kTopologies{
    std::pair{"triangles", Topology::TriangleList},
    std::pair{"triangle_strip", Topology::TriangleStrip},
    std::pair{"triangle_fan", Topology::TriangleFan},
    std::pair{"triangles_adjacency", Topology::TrianglesAdjacency},
    std::pair{"triangle_strip_adjacency", Topology::TriangleStripAdjacency}};
constexpr std::array kProvoking{std::pair{"first", ProvokingVertex::First},
                                std::pair{"last", ProvokingVertex::Last}};
constexpr std::array kCull{std::pair{"none", CullMode::None}, std::pair{"back", CullMode::Back},
                           std::pair{"front", CullMode::Front},
                           std::pair{"front-and-back", CullMode::FrontAndBack}};
constexpr std::array kFrontFace{std::pair{"ccw", FrontFace::CounterClockwise},
                                std::pair{"cw", FrontFace::Clockwise}};
constexpr std::array kCompare{
    std::pair{"never", CompareFunc::Never},         std::pair{"less", CompareFunc::Less},
    std::pair{"equal", CompareFunc::Equal},         std::pair{"lequal", CompareFunc::LessEqual},
    std::pair{"greater", CompareFunc::Greater},     std::pair{"notequal", CompareFunc::NotEqual},
    std::pair{"gequal", CompareFunc::GreaterEqual}, std::pair{"always", CompareFunc::Always}};
constexpr std::array kQualifiers{
    std::pair{"smooth", Qualifier::Smooth},
    std::pair{"noperspective", Qualifier::NoPerspective},
    std::pair{"flat", Qualifier::Flat},
    std::pair{"centroid", Qualifier::Centroid},
    std::pair{"smooth centroid", Qualifier::Centroid},
    std::pair{"noperspective centroid", Qualifier::NoPerspectiveCentroid},
    std::pair{"sample", Qualifier::Sample},
    std::pair{"smooth sample", Qualifier::Sample},
    std::pair{"noperspective sample", Qualifier::NoPerspectiveSample}};
constexpr std::array kEncodings{std::pair{"linear", ColorEncoding::Linear},
                                std::pair{"srgb", ColorEncoding::Srgb}};
constexpr std::array kAovs{std::pair{"depth", AovKind::Depth},
                           std::pair{"primitive_id", AovKind::PrimitiveId},
                           std::pair{"normal", AovKind::Normal},
                           std::pair{"barycentrics", AovKind::Barycentrics},
                           std::pair{"screen_barycentrics", AovKind::ScreenBarycentrics},
                           std::pair{"provoking_vertex", AovKind::ProvokingVertex},
                           std::pair{"inverse_w", AovKind::InverseW},
                           std::pair{"overdraw", AovKind::Overdraw},
                           std::pair{"quad_coverage", AovKind::QuadCoverage},
                           std::pair{"helper_mask", AovKind::HelperMask},
                           std::pair{"interpolation_error", AovKind::InterpolationError},
                           std::pair{"sample_coverage", AovKind::SampleCoverage},
                           std::pair{"interpolation_position", AovKind::InterpolationPosition},
                           std::pair{"centroid_sample", AovKind::CentroidSample}};

// {"varying name": "smooth" | "noperspective" | "flat" | "centroid" | ..., ...}, in GLSL's
// words.
std::vector<std::pair<std::string, Qualifier>> parse_qualifiers(const Node& node) {
  if (!node.value().is_object()) node.fail("expected an object of varying: qualifier");
  std::vector<std::pair<std::string, Qualifier>> qualifiers;
  for (const auto& [name, value] : node.value().items()) {
    const Node qualifier = node[name.c_str()];
    for (const char* auxiliary : {"centroid", "sample"})
      if (value.is_string() &&
          (value == std::string("flat ") + auxiliary || value == std::string(auxiliary) + " flat"))
        qualifier.fail(std::string(auxiliary) +
                       " together with flat: a flat varying is the provoking vertex's "
                       "value, interpolated nowhere");
    qualifiers.emplace_back(name, qualifier.choice(kQualifiers));
  }
  return qualifiers;
}

shaders::PhongMaterial parse_material(const Node& node) {
  node.expect_object({"Ka", "Kd", "Ks", "Shininess"});
  shaders::PhongMaterial material;
  if (node.has("Ka")) material.Ka = node["Ka"].color();
  if (node.has("Kd")) material.Kd = node["Kd"].color();
  if (node.has("Ks")) material.Ks = node["Ks"].color();
  // GLSL's pow(x, f) is undefined for f < 0 and for x = 0, f = 0 ... keep f positive.
  if (node.has("Shininess")) material.shininess = node["Shininess"].float_in(1e-3, 1e4);
  return material;
}

ShaderSpec parse_shader(const Node& node) {
  node.expect_object(
      {"name", "evaluation", "two_sided", "flat", "terms", "gooch", "normal_matrix", "qualifiers"});
  ShaderSpec shader;
  if (node.has("name")) shader.name = node["name"].string();
  if (node.has("evaluation")) shader.evaluation = node["evaluation"].choice(kEvaluations);
  if (node.has("two_sided")) shader.two_sided = node["two_sided"].boolean();
  if (node.has("flat")) shader.flat = node["flat"].boolean();
  if (node.has("normal_matrix"))
    shader.normal_matrix = node["normal_matrix"].choice(kNormalMatrices);
  if (node.has("qualifiers")) shader.qualifiers = parse_qualifiers(node["qualifiers"]);
  if (node.has("terms")) {
    const Node terms = node["terms"];
    terms.expect_object({"ambient", "diffuse", "specular"});
    if (terms.has("ambient")) shader.terms.ambient = terms["ambient"].boolean();
    if (terms.has("diffuse")) shader.terms.diffuse = terms["diffuse"].boolean();
    if (terms.has("specular")) shader.terms.specular = terms["specular"].boolean();
  }
  if (node.has("gooch")) {
    const Node gooch = node["gooch"];
    gooch.expect_object({"cool", "warm", "alpha", "beta", "highlight", "highlight_color"});
    if (gooch.has("cool")) shader.gooch.cool = gooch["cool"].color();
    if (gooch.has("warm")) shader.gooch.warm = gooch["warm"].color();
    if (gooch.has("alpha")) shader.gooch.alpha = gooch["alpha"].float_in(0, 1e3);
    if (gooch.has("beta")) shader.gooch.beta = gooch["beta"].float_in(0, 1e3);
    if (gooch.has("highlight")) shader.gooch.highlight = gooch["highlight"].boolean();
    if (gooch.has("highlight_color"))
      shader.gooch.highlight_color = gooch["highlight_color"].color();
  }
  return shader;
}

uint32_t tessellation(const Node& node, int64_t minimum) {
  return uint32_t(node.integer(minimum, kMaxTessellation));
}

// An inline mesh's coordinates: x, y, z per vertex, finite and far from float overflow.
std::vector<float> parse_coordinates(const Node& node) {
  node.expect_array();
  if (node.size() % 3 != 0)
    node.fail("expected x, y, z per vertex, got " + std::to_string(node.size()) + " numbers");
  std::vector<float> values;
  for (size_t i = 0; i < node.size(); ++i) values.push_back(node.at(i).float_in(-1e6, 1e6));
  return values;
}

MeshSpec parse_inline_mesh(const Node& node) {
  node.expect_object({"positions", "normals", "indices"});
  MeshSpec mesh;
  mesh.kind = MeshSpec::Kind::Inline;
  mesh.positions = parse_coordinates(node["positions"]);
  if (mesh.positions.empty()) node["positions"].fail("expected at least one vertex");
  if (node.has("normals")) {
    mesh.normals = parse_coordinates(node["normals"]);
    if (mesh.normals.size() != mesh.positions.size())
      node["normals"].fail("expected one normal per vertex (" +
                           std::to_string(mesh.positions.size() / 3) + "), got " +
                           std::to_string(mesh.normals.size() / 3));
  }
  if (node.has("indices")) {
    const Node indices = node["indices"];
    indices.expect_array();
    for (size_t i = 0; i < indices.size(); ++i)
      mesh.indices.push_back(uint32_t(indices.at(i).integer(0, 0xFFFFFFFFll)));
  }
  return mesh;
}

// Every index of an inline mesh names one of its vertices, or is the object's restart index.
void check_inline_indices(const Node& mesh, const SceneObject& object) {
  const std::vector<uint32_t>& indices = object.mesh.indices;
  const size_t vertices = object.mesh.positions.size() / 3;
  const PrimitiveRestart& restart = object.primitive_restart;
  for (size_t i = 0; i < indices.size(); ++i) {
    const bool restarts =
        (restart.fixed_index && indices[i] == 0xFFFFFFFFu) || restart.index == indices[i];
    if (indices[i] >= vertices && !restarts)
      mesh["indices"].at(i).fail("vertex index " + std::to_string(indices[i]) +
                                 ", but the mesh has " + std::to_string(vertices) + " vertices");
  }
}

MeshSpec parse_mesh(const Node& node, const std::filesystem::path& base_folder) {
  if (!node.value().is_object()) node.fail("expected an object, got " + type_name(node.value()));
  MeshSpec mesh;
  if (node.has("file")) {
    node.expect_object({"file"});
    const std::string file = node["file"].string();
    if (file.empty()) node["file"].fail("expected a file name, got an empty string");
    mesh.kind = MeshSpec::Kind::File;
    mesh.file = std::filesystem::path(file).is_absolute() ? std::filesystem::path(file)
                                                          : base_folder / file;
    return mesh;
  }
  if (node.has("positions")) return parse_inline_mesh(node);
  if (!node.has("procedural")) node.fail("expected \"file\", \"procedural\" or \"positions\"");
  constexpr std::array kinds{
      std::pair{"cube", MeshSpec::Kind::Cube}, std::pair{"sphere", MeshSpec::Kind::Sphere},
      std::pair{"torus", MeshSpec::Kind::Torus}, std::pair{"plane", MeshSpec::Kind::Plane}};
  mesh.kind = node["procedural"].choice(kinds);
  constexpr double kMaxExtent = 1e6;  // model units; keeps positions far from float overflow
  switch (mesh.kind) {
    case MeshSpec::Kind::Cube:
      node.expect_object({"procedural", "size"});
      if (node.has("size")) mesh.size = node["size"].float_in(1e-6, kMaxExtent);
      break;
    case MeshSpec::Kind::Sphere:
      node.expect_object({"procedural", "radius", "stacks", "slices"});
      if (node.has("radius")) mesh.radius = node["radius"].float_in(1e-6, kMaxExtent);
      if (node.has("stacks")) mesh.stacks = tessellation(node["stacks"], 2);
      if (node.has("slices")) mesh.slices = tessellation(node["slices"], 3);
      break;
    case MeshSpec::Kind::Torus:
      node.expect_object({"procedural", "major_radius", "minor_radius", "rings", "sides"});
      if (node.has("major_radius"))
        mesh.major_radius = node["major_radius"].float_in(1e-6, kMaxExtent);
      if (node.has("minor_radius"))
        mesh.minor_radius = node["minor_radius"].float_in(1e-6, kMaxExtent);
      if (node.has("rings")) mesh.rings = tessellation(node["rings"], 3);
      if (node.has("sides")) mesh.sides = tessellation(node["sides"], 3);
      break;
    case MeshSpec::Kind::Plane:
      node.expect_object({"procedural", "width", "depth", "subdivisions"});
      if (node.has("width")) mesh.width = node["width"].float_in(1e-6, kMaxExtent);
      if (node.has("depth")) mesh.depth = node["depth"].float_in(1e-6, kMaxExtent);
      if (node.has("subdivisions")) {
        const Node subdivisions = node["subdivisions"];
        subdivisions.expect_array();
        if (subdivisions.size() != 2) subdivisions.fail("expected 2 integers");
        mesh.subdivisions_x = tessellation(subdivisions.at(0), 1);
        mesh.subdivisions_z = tessellation(subdivisions.at(1), 1);
      }
      break;
    case MeshSpec::Kind::File:
    case MeshSpec::Kind::Inline:
      break;
  }
  return mesh;
}

// translate * rotate * scale, or an explicit matrix.
glm::mat4 parse_transform(const Node& node) {
  node.expect_object({"translate", "rotate", "scale", "matrix"});
  if (node.has("matrix")) {
    if (node.has("translate") || node.has("rotate") || node.has("scale"))
      node.fail("\"matrix\" cannot be combined with translate, rotate or scale");
    return node["matrix"].matrix();
  }
  glm::mat4 model(1.0f);
  if (node.has("translate")) model = glm::translate(model, node["translate"].vec3());
  if (node.has("rotate")) {
    // One rotation, or a list applied as written: [R1, R2] gives T R1 R2 S.
    const Node rotations = node["rotate"];
    const auto rotate = [&](const Node& rotation) {
      rotation.expect_object({"angle", "axis"});
      if (!rotation.has("angle") || !rotation.has("axis"))
        rotation.fail("expected \"angle\" (degrees) and \"axis\"");
      const glm::vec3 axis = rotation["axis"].vec3();
      if (glm::length(axis) == 0.0f) rotation["axis"].fail("expected a non-zero axis");
      model =
          glm::rotate(model, glm::radians(rotation["angle"].finite_float()), glm::normalize(axis));
    };
    if (rotations.value().is_array())
      for (size_t i = 0; i < rotations.size(); ++i) rotate(rotations.at(i));
    else
      rotate(rotations);
  }
  if (node.has("scale")) {
    const Node scale = node["scale"];
    const glm::vec3 s = scale.value().is_number() ? glm::vec3(scale.finite_float()) : scale.vec3();
    if (s.x == 0 || s.y == 0 || s.z == 0) scale.fail("expected non-zero scale factors");
    model = glm::scale(model, s);
  }
  return model;
}

Camera parse_camera(const Node& node, uint32_t width, uint32_t height) {
  Camera camera;
  if (node.has("view") || node.has("projection")) {
    node.expect_object({"view", "projection"});
    if (!node.has("view") || !node.has("projection"))
      node.fail("explicit matrices need both \"view\" and \"projection\"");
    camera.view = node["view"].matrix();
    camera.projection = node["projection"].matrix();
    return camera;
  }
  node.expect_object({"eye", "target", "up", "fovy", "near", "far"});
  glm::vec3 eye(0, 0, 5), target(0), up(0, 1, 0);
  float fovy = 45.0f, near_plane = 0.1f, far_plane = 100.0f;
  if (node.has("eye")) eye = node["eye"].vec3();
  if (node.has("target")) target = node["target"].vec3();
  if (node.has("up")) up = node["up"].vec3();
  if (node.has("fovy")) fovy = node["fovy"].float_in(1e-3, 179.0);
  if (node.has("near")) near_plane = node["near"].float_in(1e-6, 1e9);
  if (node.has("far")) far_plane = node["far"].float_in(1e-6, 1e9);
  if (!(far_plane > near_plane)) node.fail("expected far > near");
  if (glm::length(target - eye) == 0.0f) node.fail("eye and target are the same point");
  if (glm::length(glm::cross(target - eye, up)) == 0.0f)
    node.fail("up is parallel to the view direction");
  camera.view = glm::lookAt(eye, target, up);
  camera.projection =
      glm::perspective(glm::radians(fovy), float(width) / float(height), near_plane, far_plane);
  return camera;
}

shaders::PointLight parse_light(const Node& node, const glm::mat4& view) {
  node.expect_object({"Position", "La", "Ld", "Ls", "space"});
  shaders::PointLight light;
  if (node.has("Position")) {
    const Node position = node["Position"];
    if (position.value().is_array() && position.size() == 3)
      light.position = glm::vec4(position.vec3(), 1.0f);
    else {
      const auto p = position.numbers<4>();
      light.position = glm::vec4(p[0], p[1], p[2], p[3]);
    }
  }
  if (node.has("La")) light.La = node["La"].color();
  if (node.has("Ld")) light.Ld = node["Ld"].color();
  if (node.has("Ls")) light.Ls = node["Ls"].color();
  // The cookbook gives the light in eye space; a world-space light moves with the view.
  if (node.has("space")) {
    constexpr std::array spaces{std::pair{"eye", false}, std::pair{"world", true}};
    if (node["space"].choice(spaces)) light.position = view * light.position;
  }
  return light;
}

void parse_pipeline(const Node& node, Scene& scene) {
  node.expect_object({"provoking", "cull", "front_face", "depth_test", "depth_func", "depth_write",
                      "sample_mask", "sample_coverage", "alpha_to_coverage", "min_sample_shading",
                      "qualifiers"});
  PipelineState& state = scene.pipeline;
  if (node.has("provoking")) state.provoking_vertex = node["provoking"].choice(kProvoking);
  if (node.has("cull")) state.rasterizer.cull = node["cull"].choice(kCull);
  if (node.has("front_face")) state.rasterizer.front_face = node["front_face"].choice(kFrontFace);
  if (node.has("depth_test")) state.depth.test = node["depth_test"].boolean();
  if (node.has("depth_func")) state.depth.func = node["depth_func"].choice(kCompare);
  if (node.has("depth_write")) state.depth.write = node["depth_write"].boolean();
  // glSampleMaski: bit s keeps sample s (GL_MAX_SAMPLE_MASK_WORDS is 1 at 8 samples).
  if (node.has("sample_mask"))
    state.multisample.sample_mask =
        uint32_t(node["sample_mask"].integer(0, (1 << kMaxSamples) - 1));
  if (node.has("sample_coverage")) {
    const Node coverage = node["sample_coverage"];
    coverage.expect_object({"value", "invert"});
    SampleCoverage& value = state.multisample.sample_coverage.emplace();
    if (coverage.has("value")) value.value = coverage["value"].float_in(0.0, 1.0);
    if (coverage.has("invert")) value.invert = coverage["invert"].boolean();
  }
  if (node.has("alpha_to_coverage"))
    state.multisample.alpha_to_coverage = node["alpha_to_coverage"].boolean();
  if (node.has("min_sample_shading"))
    state.multisample.min_sample_shading = node["min_sample_shading"].float_in(0.0, 1.0);
  if (node.has("qualifiers")) scene.qualifiers = parse_qualifiers(node["qualifiers"]);
}

void parse_outputs(const Node& node, Outputs& outputs) {
  node.expect_object({"color", "encoding", "scale", "aovs"});
  if (node.has("color")) outputs.color = node["color"].string();
  if (node.has("scale")) outputs.scale = node["scale"].float_in(1e-6, 1e6);
  if (node.has("encoding")) outputs.encoding = node["encoding"].choice(kEncodings);
  if (node.has("aovs")) {
    const Node aovs = node["aovs"];
    if (!aovs.value().is_object()) aovs.fail("expected an object of name: file");
    for (const auto& [name, kind] : kAovs)
      if (aovs.has(name)) outputs.aovs.push_back({kind, aovs[name].string()});
    for (const auto& [name, value] : aovs.value().items()) {
      bool known = false;
      std::string names;
      for (const auto& [known_name, kind] : kAovs) {
        known = known || name == known_name;
        names += std::string(names.empty() ? "" : ", ") + known_name;
      }
      if (!known)
        aovs.fail("unknown output variable \"" + name + "\" (expected one of: " + names + ")");
    }
  }
}

// Splits "a.b[2].c" into its keys and indices and sets that place in `document`,
// creating objects along the way.
void apply_override(json& document, const std::string& assignment, const std::string& source) {
  const size_t equals = assignment.find('=');
  if (equals == std::string::npos || equals == 0)
    throw Error(source + ": --set " + assignment + ": expected key=value");
  const std::string key = assignment.substr(0, equals), text = assignment.substr(equals + 1);
  json value = json::parse(text, nullptr, false);
  if (value.is_discarded()) value = text;
  json* place = &document;
  size_t position = 0;
  while (position < key.size()) {
    if (key[position] == '[') {
      const size_t close = key.find(']', position);
      if (close == std::string::npos) throw Error(source + ": --set " + key + ": missing ']'");
      const std::string digits = key.substr(position + 1, close - position - 1);
      if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos ||
          digits.size() > 9)
        throw Error(source + ": --set " + key + ": bad index [" + digits + "]");
      const size_t index = std::stoul(digits);
      if (!place->is_array() || index >= place->size())
        throw Error(source + ": --set " + key.substr(0, close + 1) + ": no such element");
      place = &(*place)[index];
      position = close + 1;
      if (position < key.size() && key[position] == '.') ++position;
      continue;
    }
    const size_t end = key.find_first_of(".[", position);
    const std::string name = key.substr(position, end == std::string::npos ? end : end - position);
    if (name.empty()) throw Error(source + ": --set " + key + ": empty key");
    if (place->is_null()) *place = json::object();
    if (!place->is_object())
      throw Error(source + ": --set " + key + ": " + name + " is not inside an object");
    place = &(*place)[name];
    position = end == std::string::npos ? key.size() : end + (key[end] == '.' ? 1 : 0);
  }
  *place = std::move(value);
}

}  // namespace

Scene parse_scene(std::string_view text, const std::string& source,
                  const std::filesystem::path& base_folder,
                  std::span<const std::string> overrides) {
  json document;
  try {
    document = json::parse(text);
  } catch (const json::exception& error) {
    // nlohmann's message is "[json.exception.parse_error.101] parse error at line 3, ...";
    // a number too large for a double is an out_of_range error of the same form, without
    // a position. The text it quotes is the file's, so made printable.
    std::string what = error.what();
    const size_t bracket = what.find("] ");
    if (bracket != std::string::npos) what = what.substr(bracket + 2);
    if (error.id == 406) what += " (numbers must be finite doubles)";
    throw Error(source + ": " + printable(what, 400));
  }
  for (const std::string& assignment : overrides) apply_override(document, assignment, source);

  Scene scene;
  scene.source = source;
  const Node root(document, "", scene.source);
  root.expect_object({"caption", "resolution", "samples", "threads", "tile_size", "background",
                      "camera", "lights", "materials", "shader", "objects", "pipeline", "outputs",
                      "plugins"});
  if (root.has("caption")) scene.caption = root["caption"].string();
  if (root.has("resolution")) {
    const Node resolution = root["resolution"];
    resolution.expect_array();
    if (resolution.size() != 2) resolution.fail("expected 2 integers (width, height)");
    scene.width = uint32_t(resolution.at(0).integer(1, kMaxResolution));
    scene.height = uint32_t(resolution.at(1).integer(1, kMaxResolution));
  }
  if (root.has("samples")) {
    const Node samples = root["samples"];
    scene.samples = uint32_t(samples.integer(1, kMaxSamples));
    if (!valid_sample_count(scene.samples))
      samples.fail("expected 1, 2, 4 or 8 samples per pixel, got " + samples.value().dump());
  }
  if (root.has("threads")) scene.threads = uint32_t(root["threads"].integer(0, kMaxThreads));
  if (root.has("tile_size")) {
    const Node tile = root["tile_size"];
    scene.tile_size = uint32_t(tile.integer(kMinTileSize, kMaxTileSize));
    if (scene.tile_size % 2 != 0) tile.fail("expected an even tile size");
  }
  if (root.has("background")) {
    const Node background = root["background"];
    if (background.value().is_array() && background.size() == 3)
      scene.background = glm::vec4(background.vec3(), 1.0f);
    else {
      const auto c = background.numbers<4>();
      scene.background = glm::vec4(c[0], c[1], c[2], c[3]);
    }
  }
  if (root.has("camera"))
    scene.camera = parse_camera(root["camera"], scene.width, scene.height);
  else
    scene.camera =
        parse_camera(Node(json::object(), "camera", scene.source), scene.width, scene.height);
  if (root.has("lights")) {
    const Node lights = root["lights"];
    lights.expect_array();
    // The cookbook's shading chapter uses one point light; so do the shaders here.
    if (lights.size() != 1)
      lights.fail("expected exactly 1 light, got " + std::to_string(lights.size()));
    scene.light = parse_light(lights.at(0), scene.camera.view);
  }
  scene.pipeline.depth.test = true;
  if (root.has("pipeline")) parse_pipeline(root["pipeline"], scene);

  // Materials by name; an object names one or gives its own.
  if (root.has("materials") && !root["materials"].value().is_object())
    root["materials"].fail("expected an object of name: material");
  const json default_shader = root.has("shader") ? root["shader"].value() : json::object();
  if (root.has("shader")) parse_shader(root["shader"]);  // report its errors at its own path

  if (!root.has("objects")) root.fail("expected \"objects\": a scene draws at least one object");
  const Node objects = root["objects"];
  objects.expect_array();
  if (objects.size() == 0) objects.fail("expected at least one object");
  for (size_t i = 0; i < objects.size(); ++i) {
    const Node node = objects.at(i);
    node.expect_object(
        {"name", "mesh", "topology", "primitive_restart", "transform", "material", "shader"});
    SceneObject object;
    object.name = node.has("name") ? node["name"].string() : node.path();
    if (!node.has("mesh")) node.fail("expected \"mesh\"");
    object.mesh = parse_mesh(node["mesh"], base_folder);
    if (node.has("topology")) {
      object.topology = node["topology"].choice(kTopologies);
      if (object.topology != Topology::TriangleList && object.mesh.kind != MeshSpec::Kind::Inline)
        node["topology"].fail(
            "a mesh file's or a procedural mesh's indices are a triangle list; "
            "other topologies need an inline mesh (\"positions\")");
    }
    if (node.has("primitive_restart")) {
      if (object.mesh.kind != MeshSpec::Kind::Inline)
        node["primitive_restart"].fail(
            "a mesh file's or a procedural mesh's indices have no "
            "restart index; restarts need an inline mesh");
      // true: GL_PRIMITIVE_RESTART_FIXED_INDEX; an integer: glPrimitiveRestartIndex.
      const Node restart = node["primitive_restart"];
      if (restart.value().is_boolean())
        object.primitive_restart.fixed_index = restart.boolean();
      else
        object.primitive_restart.index = uint32_t(restart.integer(0, 0xFFFFFFFFll));
    }
    if (object.mesh.kind == MeshSpec::Kind::Inline) check_inline_indices(node["mesh"], object);
    if (node.has("transform")) object.model = parse_transform(node["transform"]);
    if (node.has("material")) {
      const Node material = node["material"];
      if (material.value().is_string()) {
        const std::string name = material.string();
        if (!root.has("materials") || !root["materials"].has(name.c_str()))
          material.fail("no material named \"" + name + "\" in \"materials\"");
        object.material = parse_material(root["materials"][name.c_str()]);
      } else {
        object.material = parse_material(material);
      }
    }
    // The object's shader keys override the scene's.
    json shader = default_shader;
    if (node.has("shader")) {
      const Node own = node["shader"];
      if (!own.value().is_object()) own.fail("expected an object, got " + type_name(own.value()));
      shader.merge_patch(own.value());
    }
    object.shader = parse_shader(Node(shader, node.path() + ".shader", scene.source));
    scene.objects.push_back(std::move(object));
  }
  if (root.has("outputs")) parse_outputs(root["outputs"], scene.outputs);
  if (root.has("plugins")) {
    const Node plugins = root["plugins"];
    plugins.expect_array();
    for (size_t i = 0; i < plugins.size(); ++i) {
      const std::filesystem::path file = plugins.at(i).string();
      scene.plugins.push_back(file.is_absolute() ? file : base_folder / file);
    }
  }
  return scene;
}

Scene load_scene(const std::filesystem::path& file, std::span<const std::string> overrides) {
  std::ifstream stream(file, std::ios::binary);
  if (!stream) throw Error(file.string() + ": cannot open the scene file");
  std::ostringstream text;
  text << stream.rdbuf();
  if (stream.bad()) throw Error(file.string() + ": cannot read the scene file");
  return parse_scene(text.str(), file.string(), file.parent_path(), overrides);
}

}  // namespace shadelab::scene
