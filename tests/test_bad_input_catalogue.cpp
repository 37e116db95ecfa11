// The bad-input catalogue: every file of tests/data/bad_input (written by make_inputs.py,
// which says in catalogue.json what is wrong with each and what its error must say), run
// through its loader and through the shadelab command, plus the cases made here (JSON
// nested 10^5 deep, non-UTF-8 and dash-leading file names). Each must end in one clear
// line that names the file and the problem: an Error from the library, and from the
// command one line on stderr, exit status 1 and no image, well before the hang guard's
// 60 s. A sanitizer build runs the same, so a report from one fails the one-line check.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "command_runner.h"
#include "shadelab/mesh/load_mesh.h"
#include "shadelab/scene/plugin.h"
#include "shadelab/scene/render.h"
#include "shadelab/scene/scene_file.h"
#include "test_support.h"

namespace shadelab {
namespace {

namespace fs = std::filesystem;
using testing::CommandResult;
using testing::error_message;
using ::testing::HasSubstr;
using testing::run_command;
using ::testing::StartsWith;

const fs::path kCatalogue = fs::path(SHADELAB_BAD_INPUT_DIR);
const std::chrono::seconds kHangGuard(60);

struct Case {
  std::string file, what;
  std::vector<std::string> error;     // parts of the message
  std::vector<std::string> commands;  // the shadelab commands run over it
};

std::vector<Case> catalogue() {
  std::ifstream in(kCatalogue / "catalogue.json");
  const nlohmann::json json = nlohmann::json::parse(in);
  std::vector<Case> cases;
  for (const auto& [file, entry] : json.items())
    cases.push_back({file, entry.at("what"), entry.at("error").get<std::vector<std::string>>(),
                     entry.at("commands").get<std::vector<std::string>>()});
  return cases;
}

bool is_mesh(const fs::path& path) {
  const std::string extension = path.extension().string();
  return extension == ".obj" || extension == ".ply" || extension == ".gltf" || extension == ".glb";
}

// A fresh folder for one test's files.
fs::path scratch_folder() {
  const fs::path folder =
      fs::temp_directory_path() / ("shadelab-bad-input-" + std::to_string(getpid()) + "-" +
                                   ::testing::UnitTest::GetInstance()->current_test_info()->name());
  fs::remove_all(folder);
  fs::create_directories(folder);
  return folder;
}

// The library's message for a scene file: loaded, its plugins and meshes loaded, rendered
// and written, as `shadelab render` does it.
std::string scene_error(const fs::path& path, const fs::path& image) {
  return error_message([&] {
    const scene::Scene scene = scene::load_scene(path);
    const scene::ShaderRegistry registry = scene::scene_registry(scene);
    Renderer renderer({.threads = 2});
    scene::render_and_write(scene, renderer, &image, registry);
  });
}

// A scene drawing the mesh file at `mesh`, for the command line.
fs::path scene_of_mesh(const fs::path& folder, const fs::path& mesh) {
  const fs::path path = folder / (mesh.filename().string() + ".scene.json");
  std::ofstream(path) << nlohmann::json{{"resolution", {16, 16}},
                                        {"objects", {{{"mesh", {{"file", mesh.string()}}}}}}}
                             .dump();
  return path;
}

// The command failed as bad input must make it: exit status 1, one line on stderr that
// starts "shadelab: " and contains every part, nothing written to `image`.
void expect_clean_failure(const CommandResult& result, const std::vector<std::string>& parts,
                          const fs::path& image, const std::string& label) {
  EXPECT_FALSE(result.timed_out) << label << ": still running after " << kHangGuard.count() << " s";
  EXPECT_EQ(result.signal, 0) << label << ": killed by signal " << result.signal;
  EXPECT_EQ(result.exit_status, 1) << label << "\n" << result.err;
  EXPECT_THAT(result.err, StartsWith("shadelab: ")) << label;
  EXPECT_EQ(std::count(result.err.begin(), result.err.end(), '\n'), 1) << label << "\n"
                                                                       << result.err;
  for (const std::string& part : parts) EXPECT_THAT(result.err, HasSubstr(part)) << label;
  EXPECT_FALSE(fs::exists(image)) << label << ": wrote " << image;
}

TEST(BadInputCatalogue, EveryFileIsCataloguedAndEveryEntryHasAFile) {
  std::set<std::string> files, entries;
  for (const fs::directory_entry& entry : fs::directory_iterator(kCatalogue))
    files.insert(entry.path().filename().string());
  files.erase("catalogue.json");
  files.erase("make_inputs.py");
  for (const Case& c : catalogue()) entries.insert(c.file);
  EXPECT_EQ(files, entries);
  EXPECT_GE(entries.size(), 40u);
  for (const Case& c : catalogue()) EXPECT_FALSE(c.commands.empty()) << c.file;
}

TEST(BadInputCatalogue, LoadersGiveOneLineNamingTheFileAndTheProblem) {
  const fs::path folder = scratch_folder();
  for (const Case& c : catalogue()) {
    const fs::path path = kCatalogue / c.file;
    const fs::path image = folder / "out.png";
    const std::string message =
        is_mesh(path) ? error_message([&] { load_mesh(path); }) : scene_error(path, image);
    EXPECT_THAT(message, StartsWith(path.string() + ": ")) << c.file << " (" << c.what << ")";
    EXPECT_EQ(message.find('\n'), std::string::npos) << c.file << ": " << message;
    for (const std::string& part : c.error)
      EXPECT_THAT(message, HasSubstr(part)) << c.file << " (" << c.what << ")";
    EXPECT_FALSE(fs::exists(image)) << c.file;
  }
  fs::remove_all(folder);
}

TEST(BadInputCatalogue, CommandsExitWithStatusOneAndOneLine) {
  const fs::path folder = scratch_folder();
  const fs::path image = folder / "out.png", heat_map = folder / "heat.png";
  for (const Case& c : catalogue()) {
    const fs::path path = kCatalogue / c.file;
    fs::remove(image);
    fs::remove(heat_map);
    std::vector<std::string> parts = c.error;
    parts.push_back(path.string());
    if (is_mesh(path)) {
      const fs::path scene = scene_of_mesh(folder, path);
      expect_clean_failure(
          run_command({SHADELAB_COMMAND, "render", scene.string(), "-o", image.string(), "-q"},
                      kHangGuard),
          parts, image, "render " + c.file);
      continue;
    }
    for (const std::string& command : c.commands) {
      std::vector<std::string> arguments = {SHADELAB_COMMAND, command, path.string()};
      if (command == "render") arguments.insert(arguments.end(), {"-o", image.string(), "-q"});
      if (command == "crosscheck")
        arguments.insert(arguments.end(), {"--heatmap", heat_map.string(), "-q"});
      if (command == "probe") arguments.insert(arguments.end(), {"--pixel", "1,1"});
      expect_clean_failure(run_command(arguments, kHangGuard), parts,
                           command == "crosscheck" ? heat_map : image, command + " " + c.file);
    }
  }
  fs::remove_all(folder);
}

TEST(BadInputCatalogue, DeeplyNestedJsonIsAnErrorNotAStackOverflow) {
  const fs::path folder = scratch_folder();
  const int depth = 100000;
  const fs::path scene = folder / "nested.json";
  std::ofstream(scene) << R"({"objects": [], "caption": )" << std::string(depth, '[')
                       << std::string(depth, ']') << "}";
  const fs::path image = folder / "out.png";
  expect_clean_failure(
      run_command({SHADELAB_COMMAND, "render", scene.string(), "-o", image.string()}, kHangGuard),
      {scene.string(), "caption"}, image, "nested scene");
  // glTF: Assimp's recursive parser would overflow the stack; the check refuses it.
  const fs::path gltf = folder / "nested.gltf";
  std::ofstream(gltf) << R"({"asset": {"version": "2.0"}, "extras": )" << std::string(depth, '[')
                      << std::string(depth, ']') << "}";
  EXPECT_THAT(error_message([&] { load_mesh(gltf); }), HasSubstr("nested more than 256"));
  expect_clean_failure(run_command({SHADELAB_COMMAND, "render",
                                    scene_of_mesh(folder, gltf).string(), "-o", image.string()},
                                   kHangGuard),
                       {gltf.string(), "nested more than 256"}, image, "nested glTF");
  fs::remove_all(folder);
}

TEST(BadInputCatalogue, NonUtf8NamesAreNamedByteForByte) {
  const fs::path folder = scratch_folder();
  const fs::path image = folder / "out.png";
  // Latin-1 bytes, as an old archive unpacks them: not UTF-8.
  const std::string odd = "caf\xE9_\xFF\xFE";
  const fs::path mesh = folder / (odd + ".obj");
  fs::copy_file(kCatalogue / "truncated.obj", mesh);
  EXPECT_THAT(error_message([&] { load_mesh(mesh); }), StartsWith(mesh.string() + ": line 4"));
  const fs::path broken_scene = folder / (odd + ".json");
  fs::copy_file(kCatalogue / "unknown_key.json", broken_scene);
  expect_clean_failure(
      run_command({SHADELAB_COMMAND, "render", broken_scene.string(), "-o", image.string()},
                  kHangGuard),
      {broken_scene.string(), "resolutoin"}, image, "non-UTF-8 scene");
  // A good scene under such a name renders, and its cross-check report is written.
  const fs::path good_scene = folder / (odd + "_good.json");
  std::ofstream(good_scene)
      << R"({"resolution": [16, 16], "objects": [{"mesh": {"procedural": "cube"}}]})";
  const CommandResult rendered = run_command(
      {SHADELAB_COMMAND, "render", good_scene.string(), "-o", image.string(), "-q"}, kHangGuard);
  EXPECT_EQ(rendered.exit_status, 0) << rendered.err;
  EXPECT_TRUE(fs::exists(image));
  const fs::path report = folder / "report.json";
  const CommandResult checked = run_command(
      {SHADELAB_COMMAND, "crosscheck", good_scene.string(), "--json", report.string(), "-q"},
      kHangGuard);
  EXPECT_EQ(checked.exit_status, 0) << checked.err;
  EXPECT_TRUE(fs::exists(report));
  fs::remove_all(folder);
}

TEST(BadInputCatalogue, DashLeadingNamesAreFilesAfterDoubleDashOrDotSlash) {
  const fs::path folder = scratch_folder();
  fs::copy_file(kCatalogue / "unknown_key.json", folder / "-scene.json");
  const fs::path image = folder / "out.png";
  for (const std::vector<std::string>& arguments :
       {std::vector<std::string>{SHADELAB_COMMAND, "render", "-o", "out.png", "--", "-scene.json"},
        std::vector<std::string>{SHADELAB_COMMAND, "render", "./-scene.json", "-o", "out.png"}})
    expect_clean_failure(run_command(arguments, kHangGuard, folder.string()),
                         {"-scene.json: resolutoin", "unknown key"}, image, arguments.back());
  // Without either, the name reads as an option; the error says what to write instead.
  const CommandResult bare = run_command(
      {SHADELAB_COMMAND, "render", "-scene.json", "-o", "out.png"}, kHangGuard, folder.string());
  EXPECT_NE(bare.exit_status, 0);
  EXPECT_THAT(bare.err, HasSubstr("'-scene.json' is a file whose name starts with '-'; write it as "
                                  "./-scene.json, or put -- before it"));
  EXPECT_FALSE(fs::exists(image));
  fs::remove_all(folder);
}

}  // namespace
}  // namespace shadelab
