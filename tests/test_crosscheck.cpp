// The cross-check on whole scenes: every gallery figure under both provoking conventions,
// every built-in shader with every qualifier on a scene that clips against the near plane
// and on the 48k-triangle dragon, must show no interior disagreement and agree in colour
// within tolerance; and rasterizations broken on purpose (smooth varyings without
// perspective correction, the wrong provoking vertex, a viewport one pixel off) must fail.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <filesystem>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "shadelab/crosscheck/scene_crosscheck.h"
#include "shadelab/mesh/assets.h"
#include "shadelab/scene/scene_file.h"
#include "shadelab/shaders/lighting_shaders.h"
#include "test_support.h"

namespace shadelab::crosscheck {
namespace {

// A scene whose ground plane and torus reach behind the near plane, seen in perspective,
// with the bunny and a sphere: clipping, perspective and small triangles in one frame.
std::string clipped_scene_json(const std::string& mesh_file, uint32_t size) {
  std::ostringstream json;
  json << R"({
  "resolution": [)"
       << size << ", " << size << R"(],
  "camera": {"eye": [0, 0.6, 3], "target": [0, 0, 0], "up": [0, 1, 0], "fovy": 60,
             "near": 0.5, "far": 30},
  "lights": [{"Position": [2, 3, 2, 1], "La": [0.2, 0.2, 0.2], "Ld": [1, 1, 1], "Ls": [1, 1, 1]}],
  "objects": [
    {"name": "ground", "mesh": {"procedural": "plane", "width": 12, "depth": 12,
                                "subdivisions": [6, 6]},
     "transform": {"translate": [0, -0.6, 0]}},
    {"name": "torus", "mesh": {"procedural": "torus", "major_radius": 0.45, "minor_radius": 0.15,
                               "rings": 24, "sides": 12},
     "transform": {"translate": [-0.7, 0.1, 2.45], "rotate": {"angle": 70, "axis": [1, 0.3, 0]}}},
    {"name": "sphere", "mesh": {"procedural": "sphere", "radius": 0.45, "stacks": 12, "slices": 16},
     "transform": {"translate": [0.8, -0.1, 0.4]}},
    {"name": "mesh", "mesh": {"file": ")"
       << mesh_file << R"("},
     "transform": {"translate": [-0.2, -0.6, 0]}, "material": {"Shininess": 60}}
  ]
})";
  return json.str();
}

// The ShaderSpec a registry name stands for (the inverse of scene::registry_name).
scene::ShaderSpec shader_spec(const std::string& registry_name) {
  scene::ShaderSpec spec;
  std::istringstream parts(registry_name);
  std::getline(parts, spec.name, '.');
  for (std::string part; std::getline(parts, part, '.');) {
    if (part == "per-vertex") spec.evaluation = scene::Evaluation::PerVertex;
    if (part == "per-fragment") spec.evaluation = scene::Evaluation::PerFragment;
    if (part == "two-sided") spec.two_sided = true;
    if (part == "flat") spec.flat = true;
  }
  return spec;
}

SceneCrosscheck run(const scene::Scene& scene, scene::SceneMeshes& meshes) {
  Renderer renderer({.threads = 2});
  return crosscheck_scene(scene, renderer, meshes, Tolerance{});
}

SceneCrosscheck run(const scene::Scene& scene) {
  scene::SceneMeshes meshes = scene::build_meshes(scene);
  return run(scene, meshes);
}

void expect_agreement(const SceneCrosscheck& result, const std::string& what) {
  const ComparisonReport& report = result.comparison.report;
  EXPECT_TRUE(report.passed()) << what << ": first failure at window (" << report.failure_x << ", "
                               << report.failure_y << "): " << to_string(report.failure_class);
  EXPECT_EQ(report.count(PixelClass::OtherPrimitiveInterior), 0u) << what;
  EXPECT_EQ(report.count(PixelClass::OneMethodInterior), 0u) << what;
  EXPECT_EQ(report.count(PixelClass::ShadingDiffers), 0u) << what;
  EXPECT_LE(report.worst_ratio, 1.0) << what;
  // The check compared something: most covered pixels (samples, in a multisample frame)
  // are the same primitive in both.
  uint64_t classified = 0;
  for (const uint64_t count : report.counts) classified += count;
  const uint64_t covered = classified - report.count(PixelClass::Background);
  EXPECT_GT(report.compared_pixels, covered * 9 / 10) << what;
}

TEST(Crosscheck, EveryGalleryFigureAgreesUnderBothConventions) {
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(SHADELAB_GALLERY_SCENES))
    if (entry.path().extension() == ".json") files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  ASSERT_GE(files.size(), 30u);
  for (const std::filesystem::path& file : files) {
    // The checkerboard figures: see check_every_shader.
    if (file.filename().string().find("checkerboard") != std::string::npos) continue;
    // The meshes are the same under both conventions: loaded once per figure.
    std::optional<scene::SceneMeshes> meshes;
    for (const char* provoking : {"last", "first"}) {
      // Multisample figures at their own samples, cast through each.
      const std::string override = std::string("pipeline.provoking=") + provoking;
      const scene::Scene scene = scene::load_scene(file, std::span(&override, 1));
      if (!meshes) meshes = scene::build_meshes(scene);
      expect_agreement(run(scene, *meshes), file.filename().string() + ", " + provoking);
    }
  }
}

// Every built-in shader x {as declared, every varying smooth, noperspective, flat} x both
// provoking conventions, on `json`.
void check_every_shader(const std::string& json, const std::string& what) {
  const scene::Scene base = scene::parse_scene(json, what, ".");
  // Shaders and qualifiers change; the meshes do not, and are loaded once.
  scene::SceneMeshes meshes = scene::build_meshes(base);
  const scene::ShaderRegistry& registry = scene::ShaderRegistry::built_in();
  for (const std::string& name : registry.names()) {
    // The checkerboards step at every cell border, where the two renders' barycentrics
    // (which differ by rounding) can fall either side; the supersampled one calls
    // interpolateAtOffset, which the ray cast refuses (RefusesInterpolateAtShaders).
    if (name.starts_with("checkerboard")) continue;
    const std::span<const Varying> varyings = registry.get(name).varyings();
    for (const int qualifier :
         {-1, int(Qualifier::Smooth), int(Qualifier::NoPerspective), int(Qualifier::Flat)}) {
      for (const ProvokingVertex provoking : {ProvokingVertex::Last, ProvokingVertex::First}) {
        scene::Scene scene = base;
        scene.pipeline.provoking_vertex = provoking;
        for (scene::SceneObject& object : scene.objects) {
          object.shader = shader_spec(name);
          if (qualifier >= 0)
            for (const Varying& varying : varyings)
              object.shader.qualifiers.push_back({varying.name, Qualifier(qualifier)});
        }
        expect_agreement(run(scene, meshes),
                         what + ": " + name + ", qualifier " +
                             (qualifier < 0 ? "as declared" : to_string(Qualifier(qualifier))) +
                             ", provoking " + to_string(provoking));
      }
    }
  }
}

TEST(Crosscheck, EveryShaderQualifierAndConventionOnAClippedScene) {
  check_every_shader(clipped_scene_json(asset_path("bunny.obj").string(), 160),
                     "clipped scene with the bunny");
}

TEST(Crosscheck, RefusesInterpolateAtShaders) {
  scene::Scene scene = scene::parse_scene(clipped_scene_json(asset_path("bunny.obj").string(), 64),
                                          "bunny.json", ".");
  for (scene::SceneObject& object : scene.objects)
    object.shader = shader_spec("checkerboard-supersampled");
  scene::SceneMeshes meshes = scene::build_meshes(scene);
  const std::string message = testing::error_message([&] { run(scene, meshes); });
  EXPECT_NE(message.find("the shader calls interpolateAtCentroid, -Sample or -Offset, which the "
                         "ray cast cannot evaluate"),
            std::string::npos)
      << message;
}

TEST(Crosscheck, EveryShaderQualifierAndConventionOnTheDragon) {
  const std::optional<std::filesystem::path> dragon = find_dragon("res3");
  if (!dragon) GTEST_SKIP() << "the dragon is not fetched (tools/fetch_dragon.sh)";
  check_every_shader(clipped_scene_json(dragon->string(), 200), "clipped scene with the dragon");
}

// Rasterizes `raster_scene` and ray casts `ray_scene` (the same objects with something
// changed), each on a fresh renderer so both number their draws from 0, and compares.
ComparisonReport broken(const scene::Scene& raster_scene, const scene::Scene& ray_scene) {
  Renderer raster_renderer({.threads = 2});
  scene::SceneMeshes raster_meshes = scene::build_meshes(raster_scene);
  const scene::RenderResult raster =
      scene::render_scene(raster_scene, raster_renderer, raster_meshes);
  const SceneCrosscheck ray = run(ray_scene);
  return compare_frames(raster.framebuffer, ray.ray, ray.geometry, Tolerance{}).report;
}

scene::Scene clipped_scene(const std::string& shader) {
  scene::Scene scene = scene::parse_scene(clipped_scene_json(asset_path("bunny.obj").string(), 160),
                                          "clipped scene", ".");
  for (scene::SceneObject& object : scene.objects) object.shader = shader_spec(shader);
  return scene;
}

TEST(Crosscheck, DetectsSmoothVaryingsInterpolatedWithoutPerspective) {
  const scene::Scene right = clipped_scene("phong.per-fragment");
  scene::Scene wrong = right;
  for (scene::SceneObject& object : wrong.objects)
    for (const char* name : {"eye_position", "eye_normal"})
      object.shader.qualifiers.push_back({name, Qualifier::NoPerspective});
  const ComparisonReport report = broken(wrong, right);
  EXPECT_FALSE(report.passed());
  EXPECT_GT(report.count(PixelClass::ShadingDiffers), report.compared_pixels / 10);
  // The intact pair passes, so it is the change that failed the check.
  EXPECT_TRUE(run(right).comparison.report.passed());
}

TEST(Crosscheck, DetectsTheWrongProvokingVertex) {
  scene::Scene right = clipped_scene("phong.per-vertex.flat");
  scene::Scene wrong = right;
  wrong.pipeline.provoking_vertex = ProvokingVertex::First;
  const ComparisonReport report = broken(wrong, right);
  EXPECT_FALSE(report.passed());
  EXPECT_GT(report.count(PixelClass::ShadingDiffers), report.compared_pixels / 10);
}

TEST(Crosscheck, DetectsAViewportOnePixelOff) {
  scene::Scene right = clipped_scene("normal");
  scene::Scene wrong = right;
  wrong.pipeline.viewport = {1, 0, int32_t(right.width), int32_t(right.height)};
  const ComparisonReport report = broken(wrong, right);
  EXPECT_FALSE(report.passed());
  EXPECT_GT(report.count(PixelClass::OtherPrimitiveInterior) +
                report.count(PixelClass::OneMethodInterior),
            100u);
}

// A program's own shaders, registered under names of its own: the library rasterizes and
// ray casts their kernels like a built-in's. One writes the eye-space normal's z (smooth),
// the other also discards a checkerboard of pixels, which the ray cast must then cast
// every hit of (the nearest surface no longer wins).
struct EyeNormalShader {
  using Uniforms = shaders::ShadingUniforms;
  static constexpr std::array varyings{Varying{"eye_normal", 3, Qualifier::Smooth}};
  static void vertex(const VertexAttributes& in, const Uniforms& u, VertexOutput<3>& out) {
    out.write(0, shaders::transform_vertex(in, u, out).normal);
  }
  static void fragment(const Fragment<3>& in, const Uniforms&, FragmentOutput& out) {
    out.color[0] = glm::vec4(in.read<3>(0).z, 0.25f, 0.5f, 1.0f);
  }
};

struct CheckeredEyeNormalShader : EyeNormalShader {
  static constexpr bool discards = true;
  static void fragment(const Fragment<3>& in, const Uniforms& u, FragmentOutput& out) {
    EyeNormalShader::fragment(in, u, out);
    const glm::vec4 position = in.frag_coord();
    if ((int(position.x) + int(position.y)) % 2 == 0) out.discard();
  }
};

TEST(Crosscheck, AProgramsOwnShadersAreCrossCheckedThroughTheLibrary) {
  scene::ShaderRegistry registry = scene::ShaderRegistry::with_built_ins();
  registry.add(scene::ShaderProgram("test.eye-normal", shader_kernel<EyeNormalShader>()));
  registry.add(scene::ShaderProgram("test.checkered", shader_kernel<CheckeredEyeNormalShader>()));
  for (const char* name : {"test.eye-normal", "test.checkered"}) {
    scene::Scene scene = clipped_scene("phong");
    for (scene::SceneObject& object : scene.objects) object.shader.name = name;
    scene::SceneMeshes meshes = scene::build_meshes(scene);
    Renderer renderer({.threads = 2});
    const SceneCrosscheck result =
        crosscheck_scene(scene, renderer, meshes, Tolerance{}, {}, nullptr, registry);
    expect_agreement(result, name);
    ASSERT_EQ(result.objects.size(), scene.objects.size());
    for (const ObjectCast& cast : result.objects) {
      EXPECT_EQ(cast.shader, name);
      EXPECT_EQ(cast.statistics.every_hit, std::string(name) == "test.checkered");
    }
    // Half the covered pixels of the checkered frame are discarded: their colour is the
    // background's, which blue 0.5 is not.
    const Framebuffer& frame = result.raster.framebuffer;
    uint64_t shaded = 0, checkered = 0;
    for (uint32_t y = 0; y < frame.height(); ++y)
      for (uint32_t x = 0; x < frame.width(); ++x)
        if (frame.color(x, y).b == 0.5f) {
          ++shaded;
          checkered += (x + y) % 2;
        }
    EXPECT_GT(shaded, 1000u) << name;
    if (std::string(name) == "test.checkered") {
      EXPECT_EQ(checkered, shaded);
    }
  }
}

TEST(Crosscheck, ReportNamesEveryClassAndDraw) {
  const scene::Scene scene = clipped_scene("phong.per-fragment");
  const SceneCrosscheck result = run(scene);
  const nlohmann::json report = report_json(scene, result, Tolerance{});
  EXPECT_TRUE(report["passed"].get<bool>());
  uint64_t total = 0;
  for (size_t c = 0; c < kPixelClassCount; ++c)
    total += report["pixels"][to_string(PixelClass(c))].get<uint64_t>();
  EXPECT_EQ(total, uint64_t(scene.width) * scene.height);
  ASSERT_EQ(report["draws"].size(), scene.objects.size());
  for (size_t i = 0; i < scene.objects.size(); ++i) {
    EXPECT_EQ(report["draws"][i]["object"], scene.objects[i].name);
    EXPECT_EQ(report["draws"][i]["mode"], "nearest-hit");
    EXPECT_EQ(report["draws"][i]["rays"].get<uint64_t>(), uint64_t(scene.width) * scene.height);
  }
  EXPECT_EQ(report["worst_pixel"]["image"][1].get<uint32_t>(),
            scene.height - 1 - report["worst_pixel"]["window"][1].get<uint32_t>());
}

}  // namespace
}  // namespace shadelab::crosscheck
