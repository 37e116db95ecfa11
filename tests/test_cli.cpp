// The shadelab command: renders and writes what the scene asks for, the files read back
// as written (orientation, 8-bit encoding, exact primitive ids), and bad input ends in a
// one-line error, exit status 1 and no file written.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <OpenImageIO/imagebuf.h>
#include <nlohmann/json.hpp>

#include "shadelab/crosscheck/heat_map.h"
#include "shadelab/crosscheck/scene_crosscheck.h"
#include "shadelab/scene/image_io.h"
#include "shadelab/scene/plugin.h"
#include "shadelab/scene/render.h"
#include "shadelab/scene/scene_file.h"
#include "shadelab/shaders/unlit.h"

namespace shadelab {
namespace {

namespace fs = std::filesystem;

struct RunResult {
  int status;
  std::string output;  // stdout and stderr together
};

// How long one command may run before the test kills it: a hang fails its test here
// instead of stalling the suite (under ASan the slowest of these commands takes seconds).
constexpr int kCommandTimeLimitSeconds = 120;

// Runs `shadelab ARGUMENTS` through the shell, so that a test reads like the command a
// user types (quoting included). tests/command_runner.h runs a program without a shell,
// for file names the shell would mangle.
RunResult run(const std::string& arguments) {
  const std::string command = "timeout --kill-after=5 " + std::to_string(kCommandTimeLimitSeconds) +
                              " " + SHADELAB_COMMAND + " " + arguments + " 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return {-1, "popen failed"};
  std::string output;
  std::array<char, 4096> buffer;
  size_t n;
  while ((n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0) output.append(buffer.data(), n);
  const int status = pclose(pipe);
  const int exit_status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  if (exit_status == 124 || exit_status == 137)  // timeout's: killed at the limit
    output += "(killed after " + std::to_string(kCommandTimeLimitSeconds) + " s: " + command + ")";
  return {exit_status, output};
}

class CommandLine : public ::testing::Test {
 protected:
  void SetUp() override {
    folder_ = fs::temp_directory_path() /
              ("shadelab-cli-" + std::to_string(getpid()) + "-" +
               ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(folder_);
    fs::create_directories(folder_);
  }
  void TearDown() override { fs::remove_all(folder_); }

  fs::path write(const std::string& name, const std::string& text) {
    const fs::path path = folder_ / name;
    std::ofstream(path) << text;
    return path;
  }
  size_t files() const {
    return size_t(std::distance(fs::directory_iterator(folder_), fs::directory_iterator()));
  }
  fs::path folder_;
};

// A sphere in the upper half of the frame, lit by ambient light only: one colour.
const char* kUpperSphere = R"({
  "resolution": [64, 48],
  "camera": {"eye": [0, 0, 5], "target": [0, 0, 0], "fovy": 40},
  "lights": [{"La": [0.5, 0.5, 0.5]}],
  "objects": [{"mesh": {"procedural": "sphere", "radius": 0.5},
               "transform": {"translate": [0, 0.9, 0]},
               "material": {"Ka": [0.4, 0.8, 1.0]},
               "shader": {"name": "phong", "terms": {"diffuse": false, "specular": false}}}]
})";

TEST_F(CommandLine, RenderWritesAnImageTopRowFirstInLinear8Bit) {
  const fs::path scene = write("scene.json", kUpperSphere);
  const fs::path image = folder_ / "out.png";
  const RunResult result = run("render " + scene.string() + " -o " + image.string());
  ASSERT_EQ(result.status, 0) << result.output;
  EXPECT_NE(result.output.find("64x48, 1 draws"), std::string::npos) << result.output;

  OIIO::ImageBuf buffer(image.string());
  ASSERT_TRUE(buffer.read(0, 0, true, OIIO::TypeDesc::UINT8)) << buffer.geterror();
  ASSERT_EQ(buffer.spec().width, 64);
  ASSERT_EQ(buffer.spec().height, 48);
  // The sphere is in the upper half of the window, so in the image's first rows.
  std::array<uint8_t, 4> pixel;
  buffer.get_pixels(OIIO::ROI(32, 33, 12, 13, 0, 1, 0, 4), OIIO::TypeDesc::UINT8, pixel.data());
  // La * Ka = (0.2, 0.4, 0.5): linear, rounded to 8 bits: 51, 102, 128.
  EXPECT_EQ(pixel[0], 51);
  EXPECT_EQ(pixel[1], 102);
  EXPECT_EQ(pixel[2], 128);
  EXPECT_EQ(pixel[3], 255);
  buffer.get_pixels(OIIO::ROI(32, 33, 40, 41, 0, 1, 0, 4), OIIO::TypeDesc::UINT8, pixel.data());
  EXPECT_EQ(pixel[0], 0);  // the background, near the bottom
}

TEST_F(CommandLine, AovsHoldTheFramebufferExactly) {
  const fs::path scene = write("scene.json", kUpperSphere);
  const RunResult result = run("render " + scene.string() + " -o " + (folder_ / "c.exr").string() +
                               " --aov depth=" + (folder_ / "d.exr").string() +
                               " --aov primitive_id=" + (folder_ / "id.exr").string() +
                               " --aov normal=" + (folder_ / "n.exr").string());
  ASSERT_EQ(result.status, 0) << result.output;

  // The same scene through the library, to compare with.
  const scene::Scene parsed = scene::load_scene(scene);
  Renderer renderer({.threads = 1});
  scene::SceneMeshes meshes = scene::build_meshes(parsed);
  const scene::RenderResult reference = scene::render_scene(parsed, renderer, meshes);
  const Framebuffer& fb = reference.framebuffer;

  OIIO::ImageBuf ids((folder_ / "id.exr").string());
  ASSERT_TRUE(ids.read(0, 0, true, OIIO::TypeDesc::UINT32)) << ids.geterror();
  EXPECT_EQ(ids.spec().format, OIIO::TypeDesc::UINT32);
  OIIO::ImageBuf depth((folder_ / "d.exr").string());
  ASSERT_TRUE(depth.read(0, 0, true, OIIO::TypeDesc::FLOAT));
  OIIO::ImageBuf normal((folder_ / "n.exr").string());
  ASSERT_TRUE(normal.read(0, 0, true, OIIO::TypeDesc::FLOAT));
  size_t covered = 0;
  for (uint32_t row = 0; row < fb.height(); ++row)
    for (uint32_t x = 0; x < fb.width(); ++x) {
      const uint32_t y = fb.height() - 1 - row;  // image row 0 is window row height - 1
      uint32_t id;
      ids.get_pixels(OIIO::ROI(int(x), int(x) + 1, int(row), int(row) + 1, 0, 1, 0, 1),
                     OIIO::TypeDesc::UINT32, &id);
      ASSERT_EQ(id, fb.primitive_id(x, y)) << x << "," << y;
      float z;
      depth.get_pixels(OIIO::ROI(int(x), int(x) + 1, int(row), int(row) + 1, 0, 1, 0, 1),
                       OIIO::TypeDesc::FLOAT, &z);
      ASSERT_EQ(z, fb.depth(x, y));
      if (id == kNoPrimitive) continue;
      ++covered;
      std::array<float, 3> n;
      normal.get_pixels(OIIO::ROI(int(x), int(x) + 1, int(row), int(row) + 1, 0, 1, 0, 3),
                        OIIO::TypeDesc::FLOAT, n.data());
      const double length =
          std::sqrt(double(n[0]) * n[0] + double(n[1]) * n[1] + double(n[2]) * n[2]);
      ASSERT_NEAR(length, 1.0, 1e-5);
      ASSERT_GT(n[2], 0.0f);  // a visible front face of a sphere faces the eye (+z in eye space)
    }
  EXPECT_GT(covered, 50u);
}

TEST_F(CommandLine, InterpolationErrorOutputPrintsTheFramesMaximum) {
  const fs::path scene = write("scene.json", kUpperSphere);
  const fs::path errors = folder_ / "err.exr";
  const RunResult result = run("render " + scene.string() + " -o " + (folder_ / "c.png").string() +
                               " --aov interpolation_error=" + errors.string());
  ASSERT_EQ(result.status, 0) << result.output;
  // Every shaded fragment is measured: as many as the render's fragment invocations.
  const size_t fragments = result.output.find(" fragments (+");
  ASSERT_NE(fragments, std::string::npos) << result.output;
  const size_t number = result.output.rfind(", ", fragments) + 2;
  const std::string count = result.output.substr(number, fragments - number);
  EXPECT_NE(result.output.find("interpolation error over " + count + " fragments: largest "),
            std::string::npos)
      << result.output;
  OIIO::ImageBuf image(errors.string());
  ASSERT_TRUE(image.read(0, 0, true, OIIO::TypeDesc::FLOAT)) << image.geterror();
  ASSERT_EQ(image.spec().nchannels, 2);
  EXPECT_EQ(image.spec().channelnames, (std::vector<std::string>{"error", "ulps"}));
  // The sphere's per-fragment lighting interpolates eye-space positions and normals; the
  // float path is off by a few ulps somewhere, and the largest of them is in the file.
  float largest_ulps = 0;
  for (int y = 0; y < image.spec().height; ++y)
    for (int x = 0; x < image.spec().width; ++x)
      largest_ulps = std::max(largest_ulps, image.getchannel(x, y, 0, 1));
  EXPECT_GT(largest_ulps, 0.0f);
  const std::string most = "most ulps " + std::to_string(int64_t(largest_ulps)) + " (";
  EXPECT_NE(result.output.find(most), std::string::npos) << result.output;
}

#if defined(SHADELAB_EXAMPLE_PLUGIN)
// A sphere seen and lit from the eye (the default light is at the eye): its centre faces
// the light, so the example's toon shader gives it Kd * Ld * 1 = 0.8 -> 204.
const char* kToonSphere = R"({
  "resolution": [64, 64],
  "camera": {"eye": [0, 0, 3], "target": [0, 0, 0], "fovy": 40},
  "objects": [{"mesh": {"procedural": "sphere", "radius": 1, "stacks": 32, "slices": 32},
               "shader": {"name": "example.toon"}}]
})";

uint8_t red_at(const fs::path& image, int x, int y) {
  OIIO::ImageBuf buffer(image.string());
  EXPECT_TRUE(buffer.read(0, 0, true, OIIO::TypeDesc::UINT8)) << buffer.geterror();
  std::array<uint8_t, 4> pixel{};
  buffer.get_pixels(OIIO::ROI(x, x + 1, y, y + 1, 0, 1, 0, 4), OIIO::TypeDesc::UINT8, pixel.data());
  return pixel[0];
}

TEST_F(CommandLine, PluginShadersAreUsedByNameFromTheCommandLineOrTheScene) {
  const fs::path scene = write("toon.json", kToonSphere);
  const fs::path image = folder_ / "toon.png";
  const std::string plugin = SHADELAB_EXAMPLE_PLUGIN;
  RunResult result =
      run("render " + scene.string() + " -o " + image.string() + " --plugin " + plugin);
  ASSERT_EQ(result.status, 0) << result.output;
  EXPECT_EQ(red_at(image, 32, 32), 204);
  EXPECT_EQ(red_at(image, 0, 0), 0);  // the background
  // The same from the scene's own plugin list, named twice (loaded once).
  const fs::path listed =
      write("listed.json", std::string(kToonSphere)
                               .insert(1, "\"plugins\": [" + nlohmann::json(plugin).dump() + ", " +
                                              nlohmann::json(plugin).dump() + "],"));
  fs::remove(image);
  result = run("render " + listed.string() + " -o " + image.string() + " --plugin " + plugin);
  ASSERT_EQ(result.status, 0) << result.output;
  EXPECT_EQ(red_at(image, 32, 32), 204);
  // Without it the name is unknown.
  result = run("render " + scene.string() + " -o " + image.string());
  EXPECT_EQ(result.status, 1);
  EXPECT_NE(result.output.find("unknown shader \"example.toon\""), std::string::npos)
      << result.output;
  result = run("shaders --plugin " + plugin);
  ASSERT_EQ(result.status, 0) << result.output;
  EXPECT_NE(result.output.find("example.toon\n"), std::string::npos) << result.output;
  EXPECT_NE(result.output.find("phong.per-fragment\n"), std::string::npos) << result.output;
}

// The plugin's kernel is drawn by the library on both paths: rasterized and ray cast, the
// toon sphere passes the cross-check, and the probe shows its pixel's fragment with the
// toon shader's colour (Kd * Ld * 1 = 0.8 at the centre, which faces the light).
TEST_F(CommandLine, PluginShadersAreCrossCheckedAndProbed) {
  const fs::path scene = write("toon.json", kToonSphere);
  const fs::path report = folder_ / "toon-report.json";
  const std::string plugin = SHADELAB_EXAMPLE_PLUGIN;
  RunResult result =
      run("crosscheck " + scene.string() + " --json " + report.string() + " --plugin " + plugin);
  ASSERT_EQ(result.status, 0) << result.output;
  std::ifstream in(report);
  const nlohmann::json json = nlohmann::json::parse(in);
  EXPECT_TRUE(json["passed"].get<bool>());
  EXPECT_EQ(json["draws"][0]["shader"], "example.toon");
  EXPECT_GT(json["compared_pixels"].get<uint64_t>(), 1000u);
  EXPECT_GT(json["draws"][0]["samples_passed"].get<uint64_t>(), 1000u);

  result = run("probe " + scene.string() + " --pixel 32,32 --json --plugin " + plugin);
  ASSERT_EQ(result.status, 0) << result.output;
  const nlohmann::json probe = nlohmann::json::parse(result.output);
  const nlohmann::json& fragments = probe["draws"][0]["fragments"];
  ASSERT_FALSE(fragments.empty()) << result.output;
  bool written = false;
  for (const nlohmann::json& fragment : fragments) {
    if (!fragment["written"].get<bool>()) continue;
    written = true;
    EXPECT_FLOAT_EQ(fragment["shader_color"][0].get<float>(), 0.8f);
    EXPECT_EQ(fragment["varyings"].size(), 6u);  // eye_position and eye_normal
  }
  EXPECT_TRUE(written) << result.output;
  // Without the plugin its name is unknown to both commands.
  for (const std::string& command :
       {"crosscheck " + scene.string(), "probe " + scene.string() + " --pixel 32,32"}) {
    result = run(command);
    EXPECT_EQ(result.status, 1) << command;
    EXPECT_NE(result.output.find("unknown shader \"example.toon\""), std::string::npos)
        << result.output;
  }
}

TEST_F(CommandLine, BrokenPluginsAreRefusedWithTheReason) {
  const fs::path scene = write("toon.json", kToonSphere);
  const std::string out = (folder_ / "out.png").string();
  struct Case {
    std::string plugin, expected;
  };
  const std::vector<Case> cases = {
      {(folder_ / "missing.so").string(), "missing.so: no such plugin file"},
      {scene.string(), "toon.json: cannot load the plugin: "},
      {SHADELAB_PLUGIN_NO_ENTRY_POINT,
       ": not a shadelab plugin: it has no shadelab_plugin_entry entry point"},
      // The broken plugin claims the ABI after this one (tests/plugins/broken_plugins.cpp).
      {SHADELAB_PLUGIN_WRONG_ABI, ": built for plugin ABI " +
                                      std::to_string(scene::kPluginAbiVersion + 1) +
                                      "; this shadelab (" SHADELAB_VERSION_STRING ") loads ABI " +
                                      std::to_string(scene::kPluginAbiVersion)},
      {SHADELAB_PLUGIN_NAME_CLASH,
       ": plugin \"clashing names\": shader \"phong.per-fragment\" is already registered"},
      {SHADELAB_PLUGIN_WRONG_UNIFORMS,
       ": plugin \"other uniforms\": shader \"unlit.constant\" reads " +
           std::to_string(sizeof(shaders::ConstantColorShader::Uniforms)) +
           " bytes of uniforms; a scene's shaders read shaders::ShadingUniforms (" +
           std::to_string(sizeof(shaders::ShadingUniforms)) + " bytes)"},
  };
  for (const Case& c : cases) {
    const RunResult result =
        run("render " + scene.string() + " -o " + out + " --plugin " + c.plugin);
    EXPECT_EQ(result.status, 1) << c.plugin;
    EXPECT_NE(result.output.find(c.expected), std::string::npos) << result.output;
    EXPECT_EQ(std::count(result.output.begin(), result.output.end(), '\n'), 1) << result.output;
    EXPECT_FALSE(fs::exists(out));
  }
  // A clash registers none of the plugin's shaders, not even its own new name.
  const RunResult listing = run(std::string("shaders --plugin ") + SHADELAB_PLUGIN_NAME_CLASH);
  EXPECT_EQ(listing.status, 1);
  EXPECT_EQ(listing.output.find("clash.depth\n"), std::string::npos) << listing.output;
}
#endif

TEST_F(CommandLine, BadInputIsOneLineExitOneAndNoFile) {
  const fs::path good = write("good.json", kUpperSphere);
  const fs::path bad_mesh = write("bad.obj", "v 0 0 0\nv 1 0 0\nf 1 2 7\n");
  const fs::path uses_bad_mesh =
      write("uses_bad_mesh.json", R"({"objects": [{"mesh": {"file": "bad.obj"}}]})");
  const fs::path truncated = write("truncated.json", R"({"objects": [{"mesh": )");
  const std::string out = (folder_ / "out.png").string();
  struct Case {
    std::string arguments;
    std::string expected;
  };
  const std::vector<Case> cases = {
      {"render " + (folder_ / "missing.json").string() + " -o " + out,
       "missing.json: cannot open the scene file"},
      {"render " + truncated.string() + " -o " + out, "truncated.json: parse error"},
      {"render " + good.string() + " -o " + out + " --set objects[0].shader.name=toon",
       "good.json: objects[0].shader: unknown shader \"toon\""},
      {"render " + good.string() + " -o " + out + " --set lights[0].Ld=[1,2]",
       "good.json: lights[0].Ld: expected 3 numbers, got 2 values"},
      {"render " + good.string() + " -o " + out + " --set 'objects[0].material.Kd=[1,\"x\",0]'",
       "objects[0].material.Kd: expected 3 numbers, element 1 is a string"},
      {"render " + uses_bad_mesh.string() + " -o " + out, "bad.obj"},
      {"render " + good.string() + " -o " + (folder_ / "no" / "such" / "out.png").string(),
       "does not exist"},
      {"render " + good.string() + " -o " + (folder_ / "out.xyz").string(),
       "unknown image format \".xyz\""},
      {"render " + good.string() + " -o " + out + " --aov depth=" + (folder_ / "d.png").string(),
       "depth is float data: write it as .exr"},
      {"render " + good.string() + " -o " + out + " --aov albedo=" + (folder_ / "a.exr").string(),
       "outputs.aovs: unknown output variable \"albedo\""},
  };
  for (const Case& c : cases) {
    const size_t before = files();
    const RunResult result = run(c.arguments);
    EXPECT_EQ(result.status, 1) << c.arguments << "\n" << result.output;
    EXPECT_NE(result.output.find(c.expected), std::string::npos)
        << c.arguments << "\nexpected: " << c.expected << "\ngot: " << result.output;
    EXPECT_EQ(std::count(result.output.begin(), result.output.end(), '\n'), 1) << result.output;
    EXPECT_EQ(files(), before) << c.arguments << ": a file was left behind";
  }
}

TEST_F(CommandLine, CrosscheckPassesAndWritesItsReportAndHeatMap) {
  // The sphere, lit with a highlight: every pixel one of the classes, and the report's
  // counts add up to the image.
  const fs::path scene = write("scene.json", kUpperSphere);
  const fs::path report = folder_ / "report.json", heat = folder_ / "heat.png";
  const RunResult result =
      run("crosscheck " + scene.string() + " --set objects[0].shader.terms.specular=true" +
          " --set objects[0].shader.terms.diffuse=true --json " + report.string() + " --heatmap " +
          heat.string());
  ASSERT_EQ(result.status, 0) << result.output;
  EXPECT_NE(result.output.find("PASSED"), std::string::npos) << result.output;
  std::ifstream in(report);
  const nlohmann::json json = nlohmann::json::parse(in);
  EXPECT_TRUE(json["passed"].get<bool>());
  uint64_t total = 0;
  for (const auto& [name, count] : json["pixels"].items()) total += count.get<uint64_t>();
  EXPECT_EQ(total, 64u * 48u);
  EXPECT_GT(json["compared_pixels"].get<uint64_t>(), 100u);
  // The map is the frame's size, with the legend's band below it (its own test checks it).
  OIIO::ImageBuf image(heat.string());
  ASSERT_TRUE(image.read()) << image.geterror();
  EXPECT_GE(image.spec().width, 64);
  EXPECT_GT(image.spec().height, 48);
}

// An 8-bit image read back whole, RGB, top row first.
struct Rgb8Image {
  int width = 0, height = 0;
  std::vector<std::array<uint8_t, 3>> pixels;
  const std::array<uint8_t, 3>& at(int x, int y) const { return pixels[size_t(y) * width + x]; }
};

Rgb8Image read_rgb8(const fs::path& path) {
  OIIO::ImageBuf buffer(path.string());
  EXPECT_TRUE(buffer.read(0, 0, true, OIIO::TypeDesc::UINT8)) << buffer.geterror();
  Rgb8Image image{buffer.spec().width, buffer.spec().height, {}};
  image.pixels.resize(size_t(image.width) * image.height);
  buffer.get_pixels(OIIO::ROI(0, image.width, 0, image.height, 0, 1, 0, 3), OIIO::TypeDesc::UINT8,
                    image.pixels.data());
  return image;
}

// Text is drawn light on the band: a pixel of a glyph's core is near white.
bool has_ink(const Rgb8Image& image, int x0, int y0, int x1, int y1) {
  for (int y = std::max(y0, 0); y < std::min(y1, image.height); ++y)
    for (int x = std::max(x0, 0); x < std::min(x1, image.width); ++x)
      if (std::min({image.at(x, y)[0], image.at(x, y)[1], image.at(x, y)[2]}) >= 200) return true;
  return false;
}

TEST_F(CommandLine, CrosscheckHeatMapExplainsItselfInABandBelowTheMap) {
  const fs::path scene = write("scene.json", kUpperSphere);
  const std::vector<std::string> sets = {"objects[0].shader.terms.specular=true",
                                         "objects[0].shader.terms.diffuse=true"};
  const fs::path heat = folder_ / "heat.png";
  const RunResult result = run("crosscheck " + scene.string() + " -q --set " + sets[0] + " --set " +
                               sets[1] + " --heatmap " + heat.string());
  ASSERT_EQ(result.status, 0) << result.output;

  // The same cross-check through the library, its map alone written as the command writes
  // images: the file's map region must be that, pixel for pixel.
  const scene::Scene parsed = scene::load_scene(scene, sets);
  Renderer renderer({.threads = 1});
  scene::SceneMeshes meshes = scene::build_meshes(parsed);
  const crosscheck::SceneCrosscheck reference =
      crosscheck::crosscheck_scene(parsed, renderer, meshes, crosscheck::Tolerance{});
  const fs::path map_file = folder_ / "map.png";
  scene::write_color_image(crosscheck::heat_map(reference.comparison), map_file);
  const Rgb8Image map = read_rgb8(map_file), image = read_rgb8(heat);
  ASSERT_EQ(map.width, 64);
  ASSERT_EQ(map.height, 48);
  ASSERT_GE(image.width, map.width);
  ASSERT_GT(image.height, map.height + 40) << "no legend band below the map";
  for (int y = 0; y < map.height; ++y)
    for (int x = 0; x < map.width; ++x) ASSERT_EQ(image.at(x, y), map.at(x, y)) << x << "," << y;

  // Every class but agree has a swatch in the band: a 10x10 block of exactly its colour
  // (docs/crosscheck.md's, linear, rounded to 8 bits), with its name written to its right.
  struct ClassColor {
    const char* name;
    std::array<uint8_t, 3> rgb;
  };
  const ClassColor documented[] = {
      {"background", {20, 20, 20}},                  // dark grey, 0.08
      {"shading_differs", {255, 0, 255}},            // magenta
      {"other_primitive_interior", {255, 0, 0}},     // red
      {"one_method_interior", {255, 128, 0}},        // orange, (1, 0.5, 0)
      {"other_primitive_near_edge", {128, 115, 0}},  // dark yellow, (0.5, 0.45, 0)
      {"one_method_near_edge", {115, 64, 0}},        // brown, (0.45, 0.25, 0)
      {"layer_near_edge", {77, 77, 0}},              // olive, (0.3, 0.3, 0)
      {"other_primitive_depth_tie", {0, 128, 128}},  // teal, (0, 0.5, 0.5)
  };
  constexpr int kBlock = 10;
  for (const ClassColor& c : documented) {
    std::optional<std::array<int, 2>> found;
    for (int y = map.height; y + kBlock <= image.height && !found; ++y)
      for (int x = 0; x + kBlock <= image.width && !found; ++x) {
        bool solid = true;
        for (int dy = 0; dy < kBlock && solid; ++dy)
          for (int dx = 0; dx < kBlock && solid; ++dx) solid = image.at(x + dx, y + dy) == c.rgb;
        if (solid) found = std::array{x, y};
      }
    ASSERT_TRUE(found) << "no swatch of " << c.name;
    const auto [x, y] = *found;
    EXPECT_TRUE(has_ink(image, x + kBlock + 2, y - 4, x + kBlock + 120, y + kBlock + 4))
        << "no name beside the swatch of " << c.name << " at " << x << "," << y;
  }

  // Agree's colour is the ramp: a run along a row from black to white through blue, each
  // pixel at its place on it, black at the left end and white at the right.
  const auto ramp = [](double t) -> std::array<uint8_t, 3> {
    const auto byte = [](double v) { return uint8_t(std::lround(std::clamp(v, 0.0, 1.0) * 255)); };
    return t < 0.5 ? std::array{uint8_t(0), uint8_t(0), byte(2 * t)}
                   : std::array{byte(2 * t - 1), byte(2 * t - 1), uint8_t(255)};
  };
  const std::array<uint8_t, 3> black{0, 0, 0}, white{255, 255, 255};
  std::optional<std::array<int, 3>> run_found;  // left end, right end, row
  for (int y = map.height; y < image.height && !run_found; ++y)
    for (int x = 0; x + 1 < image.width && !run_found; ++x) {
      if (image.at(x, y) != black || image.at(x + 1, y) == black) continue;
      int end = x;
      while (end < image.width && image.at(end, y) != white) ++end;
      if (end < image.width) run_found = std::array{x, end, y};
    }
  ASSERT_TRUE(run_found) << "no colour ramp in the band";
  const auto [left, right, row] = *run_found;
  ASSERT_GE(right - left + 1, 64);
  for (int x = left; x <= right; ++x) {
    const std::array<uint8_t, 3> expected = ramp(double(x - left) / double(right - left));
    for (int c = 0; c < 3; ++c)
      ASSERT_NEAR(image.at(x, row)[c], expected[c], 1) << "ramp pixel " << x - left;
  }
  int bottom = row;
  while (bottom + 1 < image.height && image.at(left, bottom + 1) == black) ++bottom;
  // Its title above it, its end labels (10^-6 and 1) below each end.
  EXPECT_TRUE(has_ink(image, left, row - 20, right + 1, row));
  EXPECT_TRUE(has_ink(image, left, bottom + 1, left + 40, bottom + 22));
  EXPECT_TRUE(has_ink(image, right - 40, bottom + 1, right + 1, bottom + 22));
}

TEST_F(CommandLine, CrosscheckThatFailsExitsWithTwo) {
  // Without any tolerance for float error, the cube's Phong highlight differs in a few
  // pixels by more than snapping explains.
  const fs::path scene = fs::path(SHADELAB_GALLERY_SCENES) / "13-cube-per-fragment-highlight.json";
  const fs::path report = folder_ / "report.json";
  const RunResult result = run("crosscheck " + scene.string() +
                               " --tolerance 0 --absolute-tolerance 0 --json " + report.string());
  EXPECT_EQ(result.status, 2) << result.output;
  EXPECT_NE(result.output.find("FAILED"), std::string::npos) << result.output;
  std::ifstream in(report);
  const nlohmann::json json = nlohmann::json::parse(in);
  EXPECT_FALSE(json["passed"].get<bool>());
  EXPECT_GT(json["pixels"]["shading_differs"].get<uint64_t>(), 0u);
  EXPECT_EQ(json["first_failure"]["class"], "shading_differs");
}

TEST_F(CommandLine, CrosscheckBadInputIsOneLineAndExitOne) {
  const fs::path good = write("good.json", kUpperSphere);
  struct Case {
    std::string arguments;
    std::string expected;
  };
  for (const Case& c : std::vector<Case>{
           {"crosscheck " + (folder_ / "missing.json").string(),
            "missing.json: cannot open the scene file"},
           {"crosscheck " + good.string() + " --tolerance -1", "must be numbers >= 0"},
           {"crosscheck " + good.string() + " --heatmap " + (folder_ / "no" / "h.png").string(),
            "does not exist"},
           {"crosscheck " + good.string() + " --json " + (folder_ / "no" / "r.json").string(),
            "does not exist"},
       }) {
    const RunResult result = run(c.arguments);
    EXPECT_EQ(result.status, 1) << c.arguments << "\n" << result.output;
    EXPECT_NE(result.output.find(c.expected), std::string::npos)
        << c.arguments << "\nexpected: " << c.expected << "\ngot: " << result.output;
    EXPECT_EQ(std::count(result.output.begin(), result.output.end(), '\n'), 1) << result.output;
  }
}

// A flat varying's three vertex values are the vertices' own (the same as the smooth
// draw's of the same scene shows), and the probe names the one taken: the provoking
// vertex's, which is the fragment's value.
TEST_F(CommandLine, ProbeShowsAFlatVaryingsThreeRealVertexValues) {
  const std::string scene =
      std::string(SHADELAB_GALLERY_SCENES) + "/21-flat-bunny-last-provoking-vertex.json";
  const auto written_fragment = [&](const std::string& extra) {
    const RunResult result = run("probe " + scene + " --pixel 256,300 --json" + extra);
    EXPECT_EQ(result.status, 0) << result.output;
    const nlohmann::json json = nlohmann::json::parse(result.output);
    for (const nlohmann::json& f : json["draws"][0]["fragments"])
      if (f["written"].get<bool>()) return f;
    ADD_FAILURE() << "no fragment written at the pixel";
    return nlohmann::json();
  };
  const nlohmann::json flat = written_fragment("");
  const nlohmann::json smooth = written_fragment(" --set objects[0].shader.flat=false");
  ASSERT_EQ(flat["primitive_id"], smooth["primitive_id"]);
  ASSERT_EQ(flat["varyings"].size(), 3u);
  // The last vertex provokes: the set-up vertex that is element 2 of the primitive.
  EXPECT_EQ(flat["convention"], "last");
  EXPECT_EQ(flat["provoking"], 2);
  int provoking_setup = -1;
  for (int v = 0; v < 3; ++v)
    if (flat["setup_vertices"][v] == flat["provoking"]) provoking_setup = v;
  ASSERT_GE(provoking_setup, 0);
  for (size_t c = 0; c < 3; ++c) {
    const nlohmann::json& varying = flat["varyings"][c];
    EXPECT_EQ(varying["qualifier"], "flat");
    EXPECT_EQ(varying["vertices"], smooth["varyings"][c]["vertices"]) << varying.dump();
    EXPECT_EQ(varying["taken_from"].get<int>(), provoking_setup);
    EXPECT_EQ(varying["value"], varying["vertices"][provoking_setup]);
    // The three are different colours: a real triple, not one value three times.
    EXPECT_NE(varying["vertices"][0], varying["vertices"][1]);
    EXPECT_EQ(smooth["varyings"][c]["taken_from"], nullptr);
  }
}

TEST_F(CommandLine, ProbeShowsThePixelHistoryAsTextAndJson) {
  // The sphere covers the image centre: (32, 24) in image coordinates is window (32, 23).
  const fs::path scene = write("scene.json", kUpperSphere);
  const RunResult text = run("probe " + scene.string() + " --pixel 32,8");
  ASSERT_EQ(text.status, 0) << text.output;
  EXPECT_NE(text.output.find("image pixel (32, 8) = window (32, 39)"), std::string::npos)
      << text.output;
  EXPECT_NE(text.output.find("ray cast: primitive"), std::string::npos) << text.output;
  const RunResult json_run = run("probe " + scene.string() + " --pixel 32,8 --json");
  ASSERT_EQ(json_run.status, 0) << json_run.output;
  const nlohmann::json json = nlohmann::json::parse(json_run.output);
  EXPECT_EQ(json["pixel"]["window"][1].get<int>(), 39);
  ASSERT_EQ(json["draws"].size(), 1u);
  const nlohmann::json& draw = json["draws"][0];
  ASSERT_GE(draw["fragments"].size(), 1u);
  // The written fragment: its exact barycentrics' numerators sum to the denominator, and
  // its primitive is the one the ray cast hit and the framebuffer holds.
  const nlohmann::json* written = nullptr;
  for (const nlohmann::json& f : draw["fragments"])
    if (f["written"].get<bool>()) written = &f;
  ASSERT_NE(written, nullptr);
  int64_t sum = 0;
  for (const nlohmann::json& ratio : (*written)["screen_barycentrics"]["exact"]) {
    sum += ratio[0].get<int64_t>();
    EXPECT_EQ(ratio[1].get<int64_t>(), (*written)["twice_area"].get<int64_t>());
  }
  EXPECT_EQ(sum, (*written)["twice_area"].get<int64_t>());
  EXPECT_EQ((*written)["primitive_id"], json["final"]["primitive_id"]);
  ASSERT_GE(draw["ray_cast"].size(), 1u);
  EXPECT_EQ(draw["ray_cast"][0]["primitive_id"], json["final"]["primitive_id"]);
  EXPECT_EQ((*written)["varyings"].size(), 6u);  // eye_position and eye_normal, x y z each
  // --varying keeps the named one.
  const RunResult only =
      run("probe " + scene.string() + " --pixel 32,8 --json --varying eye_normal");
  ASSERT_EQ(only.status, 0) << only.output;
  const nlohmann::json filtered = nlohmann::json::parse(only.output);
  for (const nlohmann::json& f : filtered["draws"][0]["fragments"])
    EXPECT_EQ(f["varyings"].size(), 3u);
}

TEST_F(CommandLine, ProbeShowsEverySampleOfAMultisampleScene) {
  const fs::path scene = write("scene.json", kUpperSphere);
  const RunResult json_run =
      run("probe " + scene.string() + " --pixel 32,8 --json --set samples=4");
  ASSERT_EQ(json_run.status, 0) << json_run.output;
  const nlohmann::json json = nlohmann::json::parse(json_run.output);
  EXPECT_EQ(json["samples"], 4);
  EXPECT_EQ(json["crosscheck_class"], nullptr);
  // Each fragment lists the pixel's 4 samples, covered exactly where every edge value there
  // passes the tie rule; inside the sphere, some fragment covers each sample and writes it.
  const double positions[4][2] = {{0.375, 0.125}, {0.875, 0.375}, {0.125, 0.625}, {0.625, 0.875}};
  std::array<bool, 4> covered{}, written{};
  for (const nlohmann::json& f : json["draws"][0]["fragments"]) {
    const nlohmann::json& samples = f["samples"];
    ASSERT_EQ(samples.size(), 4u);
    for (size_t s = 0; s < 4; ++s) {
      EXPECT_EQ(samples[s]["position"][0].get<double>(), 32 + positions[s][0]);
      EXPECT_EQ(samples[s]["position"][1].get<double>(), 39 + positions[s][1]);
      bool inside = true;
      for (int e = 0; e < 3; ++e) {
        const int64_t value = samples[s]["edges"][e].get<int64_t>();
        inside = inside && (value > 0 || (value == 0 && f["edges"][e]["inclusive"].get<bool>()));
      }
      EXPECT_EQ(samples[s]["covered"].get<bool>(), inside) << f.dump();
      covered[s] = covered[s] || inside;
      written[s] = written[s] || samples[s]["written"].get<bool>();
    }
  }
  EXPECT_EQ(covered, (std::array<bool, 4>{true, true, true, true}));
  EXPECT_EQ(written, (std::array<bool, 4>{true, true, true, true}));
  const RunResult text = run("probe " + scene.string() + " --pixel 32,8 --set samples=4");
  ASSERT_EQ(text.status, 0) << text.output;
  EXPECT_NE(text.output.find("4 samples, not cross-checked"), std::string::npos) << text.output;
  EXPECT_NE(text.output.find("sample 3 at [32.625,39.875]: edges"), std::string::npos)
      << text.output;
  // The cross-check casts it sample by sample.
  const RunResult crosscheck = run("crosscheck " + scene.string() + " --set samples=4");
  EXPECT_EQ(crosscheck.status, 0) << crosscheck.output;
  EXPECT_NE(crosscheck.output.find("4 samples, each cast through and compared: 0 passed 1 passed "
                                   "2 passed 3 passed"),
            std::string::npos)
      << crosscheck.output;
}

// Shaded per sample, the probe lists a fragment per covered sample, each naming its sample,
// with every varying at that sample's window position.
TEST_F(CommandLine, ProbeShowsAFragmentPerSampleShadedPerSample) {
  const fs::path scene = write("scene.json", kUpperSphere);
  const std::string sets = " --set samples=4 --set pipeline.min_sample_shading=1";
  const RunResult json_run = run("probe " + scene.string() + " --pixel 32,8 --json" + sets);
  ASSERT_EQ(json_run.status, 0) << json_run.output;
  const nlohmann::json json = nlohmann::json::parse(json_run.output);
  const double positions[4][2] = {{0.375, 0.125}, {0.875, 0.375}, {0.125, 0.625}, {0.625, 0.875}};
  std::array<int, 4> shaded{};
  for (const nlohmann::json& f : json["draws"][0]["fragments"]) {
    ASSERT_TRUE(f["sample_id"].is_number()) << f.dump();
    const size_t s = f["sample_id"].get<size_t>();
    ASSERT_LT(s, 4u);
    // A helper lane of a quad shaded for sample s, or a fragment covering sample s.
    EXPECT_EQ(f["samples"][s]["covered"].get<bool>(), !f["helper"].get<bool>()) << f.dump();
    EXPECT_EQ(f["covered"], f["samples"][s]["covered"]);
    shaded[s] += f["helper"].get<bool>() ? 0 : 1;
    for (const nlohmann::json& v : f["varyings"]) {
      const nlohmann::json& at = v["interpolated_at"];
      EXPECT_EQ(at["site"], "sample");
      EXPECT_EQ(at["sample"], s);
      EXPECT_EQ(at["position"][0].get<double>(), 32 + positions[s][0]);
      EXPECT_EQ(at["position"][1].get<double>(), 39 + positions[s][1]);
    }
  }
  for (size_t s = 0; s < 4; ++s) EXPECT_GE(shaded[s], 1) << "sample " << s;
  const RunResult text = run("probe " + scene.string() + " --pixel 32,8" + sets);
  ASSERT_EQ(text.status, 0) << text.output;
  EXPECT_NE(text.output.find("shaded for sample 3 (per-sample shading)"), std::string::npos)
      << text.output;
  EXPECT_NE(text.output.find("at sample 3 [32.625,39.875]"), std::string::npos) << text.output;
}

TEST_F(CommandLine, ProbeBadInputAndEmptyPixels) {
  const fs::path scene = write("scene.json", kUpperSphere);
  struct Case {
    std::string arguments;
    std::string expected;
  };
  for (const Case& c : std::vector<Case>{
           {"--pixel 64,0", "pixel (64, 0) is outside the 64x48 image"},
           {"--pixel 3", "--pixel 3: expected X,Y"},
           {"--pixel 1,2,3", "expected X,Y"},
           {"--pixel 32,8 --varying albedo", "--varying albedo: no shader in the scene declares"},
       }) {
    const RunResult result = run("probe " + scene.string() + " " + c.arguments);
    EXPECT_EQ(result.status, 1) << c.arguments << "\n" << result.output;
    EXPECT_NE(result.output.find(c.expected), std::string::npos)
        << c.arguments << "\nexpected: " << c.expected << "\ngot: " << result.output;
  }
  // A background pixel is no error: the history says nothing was drawn there.
  const RunResult empty = run("probe " + scene.string() + " --pixel 0,47");
  EXPECT_EQ(empty.status, 0) << empty.output;
  EXPECT_NE(empty.output.find("no draw generated a fragment at this pixel"), std::string::npos)
      << empty.output;
}

// The value printed after `label` on a --stats line ("  label   value[ ms]"), or -1.
double stats_value(const std::string& output, const std::string& label) {
  std::istringstream lines(output);
  for (std::string line; std::getline(lines, line);) {
    const size_t at = line.find(label);
    if (at == std::string::npos || line.find_first_not_of(' ') != at) continue;
    std::istringstream rest(line.substr(at + label.size()));
    double value;
    if (rest >> value) return value;
  }
  return -1.0;
}

TEST_F(CommandLine, StatsPrintTheDrawsCountsAndTheTimeSplitThatAddsUp) {
  // A torus of 8 rings and 6 sides: 48 vertices and 96 triangles (procedural.h), so the
  // indexed draw submits 288 vertices and shades each of the 48 once.
  const fs::path scene = write("torus.json", R"({
    "resolution": [64, 48],
    "camera": {"eye": [0, 2, 4], "target": [0, 0, 0], "fovy": 40},
    "lights": [{"Position": [2, 3, 4]}],
    "objects": [{"mesh": {"procedural": "torus", "major_radius": 1, "minor_radius": 0.3,
                          "rings": 8, "sides": 6},
                 "shader": {"name": "diffuse"}}]
  })");
  const RunResult result =
      run("render " + scene.string() + " -o " + (folder_ / "t.png").string() + " --stats");
  ASSERT_EQ(result.status, 0) << result.output;
  EXPECT_EQ(stats_value(result.output, "vertices submitted"), 288) << result.output;
  EXPECT_EQ(stats_value(result.output, "primitives submitted"), 96) << result.output;
  EXPECT_EQ(stats_value(result.output, "vertex shader invocations"), 48) << result.output;
  // The fragment counts are the library's for the same scene, drawn with the command's
  // tile size (the default); they do not depend on its thread count.
  const scene::Scene parsed = scene::load_scene(scene);
  Renderer renderer({.threads = 1});
  scene::SceneMeshes meshes = scene::build_meshes(parsed);
  const DrawStatistics reference = scene::render_scene(parsed, renderer, meshes).statistics;
  ASSERT_GT(reference.fragment_shader_invocations, 0u);
  ASSERT_GT(reference.multi_triangle_batch_lanes, 0u);
  EXPECT_EQ(stats_value(result.output, "fragment shader invocations"),
            double(reference.fragment_shader_invocations))
      << result.output;
  EXPECT_EQ(stats_value(result.output, "helper invocations"), double(reference.helper_invocations))
      << result.output;
  EXPECT_EQ(stats_value(result.output, "multi-triangle batch lanes"),
            double(reference.multi_triangle_batch_lanes))
      << result.output;
  // The tile pass's four parts, each printed to the microsecond, add up to the pass.
  const double pass = stats_value(result.output, "rasterization and fragments");
  const double parts[] = {
      stats_value(result.output, "rasterization"), stats_value(result.output, "fragment shading"),
      stats_value(result.output, "output"), stats_value(result.output, "idle (outside the tiles)")};
  double sum = 0;
  for (const double part : parts) {
    EXPECT_GE(part, 0) << result.output;
    sum += part;
  }
  EXPECT_GT(pass, 0) << result.output;
  EXPECT_NEAR(sum, pass, 0.0025) << result.output;  // five roundings of at most 0.0005 ms
}

TEST_F(CommandLine, ShadersListsEveryRegisteredName) {
  const RunResult result = run("shaders");
  ASSERT_EQ(result.status, 0);
  for (const char* name : {"phong.per-vertex.two-sided.flat", "gooch.per-fragment", "overdraw"})
    EXPECT_NE(result.output.find(std::string(name) + "\n"), std::string::npos) << name;
}

TEST_F(CommandLine, GalleryWritesEveryFigureAndAContactSheet) {
  const fs::path scenes = folder_ / "scenes";
  fs::create_directories(scenes);
  std::ofstream(scenes / "01-one.json") << R"({"caption": "One", "resolution": [40, 30],
    "objects": [{"mesh": {"procedural": "cube"}}]})";
  std::ofstream(scenes / "02-two.json") << R"({"caption": "Two", "resolution": [30, 40],
    "objects": [{"mesh": {"procedural": "torus"}}]})";
  const RunResult result =
      run("gallery --scenes " + scenes.string() + " -o " + (folder_ / "g").string());
  ASSERT_EQ(result.status, 0) << result.output;
  EXPECT_TRUE(fs::exists(folder_ / "g" / "01-one.png"));
  EXPECT_TRUE(fs::exists(folder_ / "g" / "02-two.png"));
  OIIO::ImageBuf sheet((folder_ / "g" / "contact-sheet.png").string());
  ASSERT_TRUE(sheet.read());
  // Two cells of 256 pixels and their margins in one row; the captions below them.
  EXPECT_EQ(sheet.spec().width, 4 * (256 + 8) + 8);
}

}  // namespace
}  // namespace shadelab
