// Scene files: every field lands where docs/scene-format.md says, the camera follows
// glm::lookAt and glm::perspective, overrides reach any field, and every kind of bad
// input is an error naming the file and the key path.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <glm/ext/matrix_clip_space.hpp>
#include <glm/ext/matrix_transform.hpp>

#include "shadelab/core/types.h"
#include "shadelab/scene/render.h"
#include "shadelab/scene/scene_file.h"
#include "shadelab/scene/shader_registry.h"
#include "shadelab/shaders/debug_views.h"
#include "shadelab/shaders/unlit.h"
#include "test_support.h"

namespace shadelab::scene {
namespace {

const char* kMinimal = R"({"objects": [{"mesh": {"procedural": "cube"}}]})";

Scene parse(const std::string& text, std::vector<std::string> overrides = {}) {
  return parse_scene(text, "test.json", "/scenes", overrides);
}

// The error message parsing `text` gives, or "" when it parses.
std::string error_of(const std::string& text, std::vector<std::string> overrides = {}) {
  try {
    parse(text, overrides);
  } catch (const Error& error) {
    return error.what();
  }
  return "";
}

TEST(SceneFile, DefaultsOfAMinimalScene) {
  const Scene scene = parse(kMinimal);
  EXPECT_EQ(scene.width, 512u);
  EXPECT_EQ(scene.height, 512u);
  EXPECT_TRUE(scene.pipeline.depth.test);  // a scene of solid objects wants depth testing
  EXPECT_EQ(scene.pipeline.provoking_vertex, ProvokingVertex::Last);  // GL's default
  ASSERT_EQ(scene.objects.size(), 1u);
  EXPECT_EQ(scene.objects[0].name, "objects[0]");
  EXPECT_EQ(registry_name(scene.objects[0].shader), "phong.per-fragment");
}

TEST(SceneFile, CameraIsLookAtAndPerspective) {
  const Scene scene = parse(R"({"resolution": [640, 480],
    "camera": {"eye": [1, 2, 3], "target": [0, 1, 0], "up": [0, 1, 0], "fovy": 50,
               "near": 0.5, "far": 20},
    "objects": [{"mesh": {"procedural": "cube"}}]})");
  const glm::mat4 view = glm::lookAt(glm::vec3(1, 2, 3), glm::vec3(0, 1, 0), glm::vec3(0, 1, 0));
  const glm::mat4 projection = glm::perspective(glm::radians(50.0f), 640.0f / 480.0f, 0.5f, 20.0f);
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) {
      EXPECT_FLOAT_EQ(scene.camera.view[c][r], view[c][r]);
      EXPECT_FLOAT_EQ(scene.camera.projection[c][r], projection[c][r]);
    }
}

TEST(SceneFile, ExplicitMatricesAreColumnMajor) {
  const Scene scene = parse(R"({"camera": {
      "view": [1,0,0,0, 0,1,0,0, 0,0,1,0, 5,6,7,1],
      "projection": [2,0,0,0, 0,3,0,0, 0,0,-1,-1, 0,0,-0.2,0]},
    "objects": [{"mesh": {"procedural": "cube"}}]})");
  EXPECT_EQ(scene.camera.view[3][0], 5.0f);  // the translation is the fourth column
  EXPECT_EQ(scene.camera.view[3][2], 7.0f);
  EXPECT_EQ(scene.camera.projection[2][3], -1.0f);
}

TEST(SceneFile, LightMaterialShaderAndPipeline) {
  const Scene scene = parse(R"({
    "lights": [{"Position": [1, 2, 3], "La": [0.1, 0.2, 0.3], "Ld": [0.4, 0.5, 0.6],
                "Ls": [0.7, 0.8, 0.9]}],
    "materials": {"gold": {"Ka": [0.2, 0.2, 0.1], "Kd": [0.8, 0.6, 0.2], "Ks": [1, 1, 1],
                           "Shininess": 20}},
    "shader": {"name": "gooch", "two_sided": true, "gooch": {"highlight": true, "alpha": 0.5}},
    "pipeline": {"provoking": "first", "cull": "back", "front_face": "cw", "depth_func": "lequal",
                 "qualifiers": {"eye_normal": "noperspective"}},
    "objects": [{"mesh": {"procedural": "sphere", "stacks": 5, "slices": 7}, "material": "gold",
                 "shader": {"evaluation": "per-vertex", "flat": true,
                            "terms": {"specular": false}}}]})");
  EXPECT_EQ(scene.light.position, glm::vec4(1, 2, 3, 1));  // a 3-vector is a point
  EXPECT_EQ(scene.light.Ld, glm::vec3(0.4f, 0.5f, 0.6f));
  const SceneObject& object = scene.objects[0];
  EXPECT_EQ(object.material.Kd, glm::vec3(0.8f, 0.6f, 0.2f));
  EXPECT_EQ(object.material.shininess, 20.0f);
  // The object's shader keys are merged over the scene's.
  EXPECT_EQ(registry_name(object.shader), "gooch.per-vertex.two-sided.flat");
  EXPECT_TRUE(object.shader.gooch.highlight);
  EXPECT_EQ(object.shader.gooch.alpha, 0.5f);
  EXPECT_FALSE(object.shader.terms.specular);
  EXPECT_TRUE(object.shader.terms.diffuse);
  EXPECT_EQ(object.mesh.stacks, 5u);
  EXPECT_EQ(scene.pipeline.provoking_vertex, ProvokingVertex::First);
  EXPECT_EQ(scene.pipeline.rasterizer.cull, CullMode::Back);
  EXPECT_EQ(scene.pipeline.rasterizer.front_face, FrontFace::Clockwise);
  EXPECT_EQ(scene.pipeline.depth.func, CompareFunc::LessEqual);
  ASSERT_EQ(scene.qualifiers.size(), 1u);
  EXPECT_EQ(scene.qualifiers[0].second, Qualifier::NoPerspective);
}

TEST(SceneFile, WorldSpaceLightIsTransformedByTheView) {
  const Scene scene = parse(R"({"camera": {"eye": [0, 0, 5], "target": [0, 0, 0]},
    "lights": [{"Position": [1, 0, 0, 1], "space": "world"}],
    "objects": [{"mesh": {"procedural": "cube"}}]})");
  // The view translates by -5 in z.
  EXPECT_FLOAT_EQ(scene.light.position.x, 1.0f);
  EXPECT_FLOAT_EQ(scene.light.position.z, -5.0f);
}

TEST(SceneFile, TransformIsTranslateRotateScale) {
  const Scene scene = parse(R"({"objects": [{"mesh": {"procedural": "cube"}, "transform": {
      "translate": [1, 2, 3], "rotate": [{"angle": 90, "axis": [0, 0, 1]}], "scale": 2}}]})");
  // (1, 0, 0) scaled to (2, 0, 0), turned to (0, 2, 0), moved to (1, 4, 3).
  const glm::vec4 p = scene.objects[0].model * glm::vec4(1, 0, 0, 1);
  EXPECT_NEAR(p.x, 1.0, 1e-6);
  EXPECT_NEAR(p.y, 4.0, 1e-6);
  EXPECT_NEAR(p.z, 3.0, 1e-6);
}

TEST(SceneFile, MeshPathsResolveAgainstTheSceneFolder) {
  const Scene scene = parse(R"({"objects": [{"mesh": {"file": "meshes/a.obj"}}]})");
  EXPECT_EQ(scene.objects[0].mesh.file, std::filesystem::path("/scenes/meshes/a.obj"));
}

TEST(SceneFile, OverridesReachAnyField) {
  const Scene scene =
      parse(kMinimal, {"pipeline.provoking=first", "resolution=[64,32]",
                       "objects[0].shader.name=diffuse", "lights=[{\"Ld\": [0.5, 0.5, 0.5]}]"});
  EXPECT_EQ(scene.pipeline.provoking_vertex, ProvokingVertex::First);
  EXPECT_EQ(scene.width, 64u);
  EXPECT_EQ(scene.height, 32u);
  EXPECT_EQ(registry_name(scene.objects[0].shader), "diffuse.per-fragment");
  EXPECT_EQ(scene.light.Ld, glm::vec3(0.5f));
}

TEST(SceneFile, OutputsAndAovs) {
  const Scene scene = parse(R"({"objects": [{"mesh": {"procedural": "cube"}}],
    "outputs": {"color": "a.png", "encoding": "srgb", "scale": 0.5,
                "aovs": {"depth": "d.exr", "primitive_id": "id.exr"}}})");
  EXPECT_EQ(*scene.outputs.color, std::filesystem::path("a.png"));
  EXPECT_EQ(scene.outputs.encoding, ColorEncoding::Srgb);
  EXPECT_EQ(scene.outputs.scale, 0.5f);
  ASSERT_EQ(scene.outputs.aovs.size(), 2u);
}

// Each bad input and the text its error must contain: the file, the key path, the problem.
struct BadScene {
  const char* text;
  std::vector<std::string> overrides;
  const char* expected;
};

TEST(SceneFile, BadInputNamesTheKeyPath) {
  const std::vector<BadScene> cases = {
      {R"({"objects": [)", {}, "test.json: parse error at line 1"},
      {R"({"objects": [{"mesh": {"procedural": "cube"}}], "lights": [{"Ld": [1, 2]}]})",
       {},
       "test.json: lights[0].Ld: expected 3 numbers, got 2 values"},
      {R"({"objects": [{"mesh": {"procedural": "cube"}}], "lights": [{"Ld": "red"}]})",
       {},
       "lights[0].Ld: expected 3 numbers, got a string"},
      {R"({"objects": [{"mesh": {"procedural": "cube"}}], "lights": [{"Lx": [1, 1, 1]}]})",
       {},
       "lights[0].Lx: unknown key"},
      {R"({"objects": [{"mesh": {"procedural": "cube"}}], "colour": 1})",
       {},
       "colour: unknown key"},
      {R"({"objects": [{"mesh": {"procedural": "cube"}, "material": {"Kd": [1, -1, 0]}}]})",
       {},
       "objects[0].material.Kd: expected 3 non-negative numbers"},
      {R"({"objects": [{"mesh": {"procedural": "cube"}, "material": {"Shininess": -2}}]})",
       {},
       "objects[0].material.Shininess: expected a number from"},
      {R"({"objects": [{"mesh": {"procedural": "cube"}, "material": "steel"}]})",
       {},
       "objects[0].material: no material named \"steel\""},
      {R"({"objects": [{"mesh": {"procedural": "cone"}}]})",
       {},
       "objects[0].mesh.procedural: unknown value \"cone\""},
      {R"({"objects": [{"mesh": {"procedural": "sphere", "stacks": 1}}]})",
       {},
       "objects[0].mesh.stacks: expected an integer from 2 to 4096, got 1"},
      {R"({"objects": [{"mesh": {"procedural": "sphere", "stacks": 2.5}}]})",
       {},
       "objects[0].mesh.stacks: expected an integer, got 2.5"},
      {R"({"objects": []})", {}, "objects: expected at least one object"},
      {R"({"resolution": [0, 10], "objects": [{"mesh": {"procedural": "cube"}}]})",
       {},
       "resolution[0]: expected an integer from 1 to 16384, got 0"},
      {R"({"objects": [{"mesh": {"procedural": "cube"}}], "pipeline": {"provoking": "middle"}})",
       {},
       "pipeline.provoking: unknown value \"middle\" (expected one of: first, last)"},
      {R"({"objects": [{"mesh": {"procedural": "cube"}}], "camera": {"near": 2, "far": 1}})",
       {},
       "camera: expected far > near"},
      {R"({"objects": [{"mesh": {"procedural": "cube"}}], "camera": {"eye": [0, 0, 0],
          "target": [0, 0, 0]}})",
       {},
       "camera: eye and target are the same point"},
      {R"({"objects": [{"mesh": {"procedural": "cube"}}], "lights": []})",
       {},
       "lights: expected exactly 1 light, got 0"},
      {R"({"objects": [{"mesh": {"procedural": "cube"}}], "shader": {"evaluation": "per-pixel"}})",
       {},
       "shader.evaluation: unknown value \"per-pixel\""},
      {R"({"objects": [{"mesh": {"procedural": "cube"}}], "outputs": {"aovs": {"albedo": "a.exr"}}})",
       {},
       "outputs.aovs: unknown output variable \"albedo\""},
      {R"({"objects": [{"mesh": {"file": ""}}]})",
       {},
       "objects[0].mesh.file: expected a file name"},
      {R"({"objects": [{"mesh": {"procedural": "cube"}, "topology": "triangle_strip"}]})",
       {},
       "objects[0].topology: a mesh file's or a procedural mesh's indices are a triangle list"},
      {R"({"objects": [{"mesh": {"positions": [0, 0, 0, 1]}}]})",
       {},
       "objects[0].mesh.positions: expected x, y, z per vertex, got 4 numbers"},
      {R"({"objects": [{"mesh": {"positions": [0, 0, 0], "normals": []}}]})",
       {},
       "objects[0].mesh.normals: expected one normal per vertex (1), got 0"},
      {R"({"objects": [{"mesh": {"positions": [0, 0, 0], "indices": [-1]}}]})",
       {},
       "objects[0].mesh.indices[0]: expected an integer from 0 to 4294967295, got -1"},
      {R"({"objects": [{"mesh": {"positions": [0, 0, 0, 1, 0, 0, 0, 1, 0], "indices": [0, 1, 5]}}]})",
       {},
       "test.json: objects[0].mesh.indices[2]: vertex index 5, but the mesh has 3 vertices"},
      {R"({"objects": [{"mesh": {"procedural": "sphere"}, "primitive_restart": 0}]})",
       {},
       "objects[0].primitive_restart: a mesh file's or a procedural mesh's indices have no "
       "restart index"},
      {R"({"objects": [{"mesh": {"positions": [0, 0, 0]}, "topology": "lines"}]})",
       {},
       "objects[0].topology: unknown value \"lines\""},
      {kMinimal, {"pipeline.provoking"}, "--set pipeline.provoking: expected key=value"},
      {kMinimal, {"objects[3].shader.name=x"}, "--set objects[3]: no such element"},
      {kMinimal, {"resolution=[64]"}, "resolution: expected 2 integers"},
      {kMinimal, {"threads=-1"}, "threads: expected an integer from 0 to 1024, got -1"},
      {kMinimal, {"tile_size=13"}, "tile_size: expected an even tile size"},
  };
  for (const BadScene& bad : cases) {
    const std::string message = error_of(bad.text, bad.overrides);
    EXPECT_NE(message.find(bad.expected), std::string::npos)
        << "input: " << bad.text << "\nexpected: " << bad.expected << "\ngot: " << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << "one line: " << message;
  }
}

TEST(SceneFile, NanAndInfinityAreNotNumbersInJson) {
  // JSON has no NaN; nlohmann rejects the literal, and a huge exponent overflows to an
  // error too, so no non-finite value reaches a material.
  EXPECT_NE(error_of(R"({"objects": [{"mesh": {"procedural": "cube"},
      "material": {"Kd": [NaN, 0, 0]}}]})")
                .find("test.json: parse error"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"objects": [{"mesh": {"procedural": "cube"},
      "material": {"Kd": [1e999, 0, 0]}}]})")
                .find("test.json"),
            std::string::npos);
}

TEST(SceneFile, MissingFileIsNamed) {
  try {
    load_scene("/nonexistent/scene.json");
    FAIL() << "no error";
  } catch (const Error& error) {
    EXPECT_STREQ(error.what(), "/nonexistent/scene.json: cannot open the scene file");
  }
}

TEST(ShaderRegistry, EveryModelInEveryVariant) {
  const ShaderRegistry& registry = ShaderRegistry::built_in();
  for (const char* model : {"diffuse", "phong", "gooch"})
    for (const char* variant :
         {".per-vertex", ".per-vertex.flat", ".per-vertex.two-sided", ".per-vertex.two-sided.flat",
          ".per-fragment", ".per-fragment.two-sided"})
      EXPECT_NE(registry.find(std::string(model) + variant), nullptr) << model << variant;
  for (const char* view : {"normal", "position-as-normal", "barycentric", "screen-barycentric",
                           "primitive-id", "depth", "overdraw"})
    EXPECT_NE(registry.find(view), nullptr) << view;
}

TEST(ShaderRegistry, UnknownNameListsTheKnownOnes) {
  try {
    ShaderRegistry::built_in().get("phong.per-pixel");
    FAIL() << "no error";
  } catch (const Error& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("unknown shader \"phong.per-pixel\""), std::string::npos);
    EXPECT_NE(message.find("phong.per-fragment"), std::string::npos);
  }
}

TEST(ShaderRegistry, NameClashIsAnError) {
  ShaderRegistry registry;
  registry.add(ShaderProgram("depth", shader_kernel<shaders::DepthShader>()));
  EXPECT_THROW(registry.add(ShaderProgram("depth", shader_kernel<shaders::DepthShader>())), Error);
}

// A scene's shaders read ShadingUniforms: a kernel of other uniforms is refused by name.
TEST(ShaderRegistry, KernelOfOtherUniformsIsAnError) {
  const std::string message = testing::error_message(
      [] { ShaderProgram("unlit", shader_kernel<shaders::ConstantColorShader>()); });
  EXPECT_EQ(message, "shader \"unlit\" reads " +
                         std::to_string(sizeof(shaders::ConstantColorShader::Uniforms)) +
                         " bytes of uniforms; a scene's shaders read shaders::ShadingUniforms (" +
                         std::to_string(sizeof(shaders::ShadingUniforms)) + " bytes)");
}

TEST(RenderScene, UnknownShaderAndUnknownVaryingAreErrorsBeforeDrawing) {
  Renderer renderer({.threads = 1});
  const auto error_rendering = [&](const std::string& text) -> std::string {
    try {
      const Scene scene = parse(text);
      SceneMeshes meshes = build_meshes(scene);
      render_scene(scene, renderer, meshes);
    } catch (const Error& error) {
      return error.what();
    }
    return "";
  };
  EXPECT_NE(error_rendering(R"({"objects": [{"mesh": {"procedural": "cube"},
                "shader": {"name": "toon"}}]})")
                .find("test.json: objects[0].shader: unknown shader \"toon\""),
            std::string::npos);
  EXPECT_NE(error_rendering(R"({"objects": [{"mesh": {"procedural": "cube"}}],
                "pipeline": {"qualifiers": {"colour": "flat"}}})")
                .find("pipeline.qualifiers.colour: no shader in the scene declares"),
            std::string::npos);
  EXPECT_NE(error_rendering(R"({"objects": [{"mesh": {"procedural": "cube"},
                "shader": {"name": "depth", "qualifiers": {"eye_normal": "flat"}}}]})")
                .find("objects[0].shader.qualifiers.eye_normal: shader depth declares no"),
            std::string::npos);
}

// An inline strip in clip space (identity camera): vertex 2j at x = -0.9 + 0.2 j, y = -0.5,
// vertex 2j + 1 0.1 to its right at y = 0.5 (window x = 32 (x + 1)); the indices restart
// after vertex 3.
const char* kInlineStrip = R"({"resolution": [64, 16],
  "camera": {"view": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1],
             "projection": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]},
  "objects": [{"mesh": {"positions": [-0.9, -0.5, 0, -0.8, 0.5, 0, -0.7, -0.5, 0, -0.6, 0.5, 0,
                                      -0.5, -0.5, 0, -0.4, 0.5, 0, -0.3, -0.5, 0, -0.2, 0.5, 0],
                        "indices": [0, 1, 2, 3, 99, 4, 5, 6, 7]},
               "topology": "triangle_strip", "primitive_restart": 99,
               "shader": {"name": "primitive-id"}}]})";

TEST(SceneFile, InlineMeshesTakeATopologyAndPrimitiveRestart) {
  const Scene scene = parse(kInlineStrip);
  const SceneObject& object = scene.objects.at(0);
  EXPECT_EQ(object.mesh.kind, MeshSpec::Kind::Inline);
  EXPECT_EQ(object.mesh.positions.size(), 24u);
  EXPECT_EQ(object.mesh.indices, (std::vector<uint32_t>{0, 1, 2, 3, 99, 4, 5, 6, 7}));
  EXPECT_EQ(object.topology, Topology::TriangleStrip);
  EXPECT_EQ(object.primitive_restart.index, std::optional<uint32_t>(99));
  EXPECT_FALSE(object.primitive_restart.fixed_index);
  const Scene fixed = parse(kInlineStrip, {"objects[0].primitive_restart=true",
                                           "objects[0].mesh.indices=[0,1,2,3,4294967295,4,5,6,7]"});
  EXPECT_TRUE(fixed.objects.at(0).primitive_restart.fixed_index);
  EXPECT_FALSE(fixed.objects.at(0).primitive_restart.index);
  // 99 is no restart index for the fixed index, and names no vertex.
  EXPECT_NE(error_of(kInlineStrip, {"objects[0].primitive_restart=true"})
                .find("objects[0].mesh.indices[4]: vertex index 99, but the mesh has 8 vertices"),
            std::string::npos);
}

TEST(RenderScene, DrawsAnInlineStripWithRestarts) {
  const Scene scene = parse(kInlineStrip);
  SceneMeshes meshes = build_meshes(scene);
  Renderer renderer({.threads = 1});
  const RenderResult result = render_scene(scene, renderer, meshes);
  // Two strips of two triangles, ids 0 to 3: the first run within pixels 3 to 12, the
  // second 16 to 25, and no triangle joins them across 13 to 15.
  EXPECT_EQ(result.statistics.primitives_submitted, 4u);
  std::map<uint32_t, std::pair<uint32_t, uint32_t>> columns;
  for (uint32_t y = 0; y < 16; ++y)
    for (uint32_t x = 0; x < 64; ++x) {
      const uint32_t id = result.framebuffer.primitive_id(x, y);
      if (id == kNoPrimitive) continue;
      const auto [it, fresh] = columns.try_emplace(id, x, x);
      it->second.first = std::min(it->second.first, x);
      it->second.second = std::max(it->second.second, x);
    }
  ASSERT_EQ(columns.size(), 4u);
  EXPECT_LE(columns.at(1).second, 12u);
  EXPECT_GE(columns.at(2).first, 16u);
  // The barycentric view unwelds triangle lists only.
  const Scene barycentric = parse(kInlineStrip, {"objects[0].shader.name=barycentric"});
  SceneMeshes barycentric_meshes = build_meshes(barycentric);
  try {
    render_scene(barycentric, renderer, barycentric_meshes);
    ADD_FAILURE() << "the barycentric view drew a strip";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("objects[0].shader: barycentric reads corner "
                                         "barycentrics, which need a triangle list"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace shadelab::scene
