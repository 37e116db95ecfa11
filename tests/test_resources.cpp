// Resource limits: the memory budget (sizes written by hand from the attachments' and the
// mesh arrays' element sizes), refusals before allocation with what the request needs,
// the isolated mesh import (a process of its own whose crash, hang or unbounded allocation
// ends in an error while this process and its threads carry on), and the folders a
// mesh's references may reach.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "isolated_import.h"  // mesh/src: the import process, tested directly
#include "shadelab/core/memory_budget.h"
#include "shadelab/mesh/assets.h"
#include "shadelab/mesh/load_mesh.h"
#include "shadelab/mesh/procedural.h"
#include "shadelab/scene/render.h"
#include "shadelab/scene/scene_file.h"
#include "test_support.h"

namespace shadelab {
namespace {

using ::testing::AllOf;
using ::testing::AnyOf;
using testing::error_message;
using ::testing::HasSubstr;
using ::testing::Not;

// Sets the memory budget for one scope and restores the default after it.
class BudgetScope {
 public:
  explicit BudgetScope(uint64_t bytes) { set_memory_budget(bytes); }
  ~BudgetScope() { set_memory_budget(0); }
  BudgetScope(const BudgetScope&) = delete;
  BudgetScope& operator=(const BudgetScope&) = delete;
};

std::filesystem::path scratch(const std::string& name) {
  const std::filesystem::path folder =
      std::filesystem::path(::testing::TempDir()) / "shadelab_resources";
  std::filesystem::create_directories(folder);
  return folder / name;
}

// An OBJ grid of n x n quads (2n^2 triangles), as text.
std::string grid_obj(int n) {
  std::ostringstream text;
  for (int y = 0; y <= n; ++y)
    for (int x = 0; x <= n; ++x) text << "v " << x << " " << y << " 0\n";
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const int a = y * (n + 1) + x + 1, b = a + 1, c = a + n + 2, d = a + n + 1;
      text << "f " << a << " " << b << " " << c << "\nf " << a << " " << c << " " << d << "\n";
    }
  return text.str();
}

std::filesystem::path write_file(const std::filesystem::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

// ---- Sizes as users write them ----

TEST(MemoryBudget, SizesParseAndPrintInBinaryUnits) {
  EXPECT_EQ(parse_bytes("100"), 100u);
  EXPECT_EQ(parse_bytes("4GiB"), uint64_t(4) << 30);
  EXPECT_EQ(parse_bytes("512M"), uint64_t(512) << 20);
  EXPECT_EQ(parse_bytes("1.5G"), uint64_t(3) << 29);
  EXPECT_EQ(parse_bytes("2 kib"), 2048u);
  EXPECT_EQ(parse_bytes("1TB"), uint64_t(1) << 40);
  for (const char* bad : {"", "abc", "4 PB", "0", "-5M", "1e30G", "nanG"})
    EXPECT_THAT(error_message([&] { parse_bytes(bad); }),
                HasSubstr(std::string("memory size '") + bad + "'"));
  EXPECT_EQ(format_bytes(1), "1 byte");
  EXPECT_EQ(format_bytes(640), "640 bytes");
  EXPECT_EQ(format_bytes(1536), "1.50 KiB");
  EXPECT_EQ(format_bytes(uint64_t(20) << 20), "20.0 MiB");
  EXPECT_EQ(format_bytes(uint64_t(6) << 30), "6.00 GiB");
  EXPECT_EQ(format_bytes(uint64_t(300) << 30), "300 GiB");
}

TEST(MemoryBudget, DefaultIsHalfThePhysicalMemoryAndZeroRestoresIt) {
  const uint64_t physical = uint64_t(sysconf(_SC_PHYS_PAGES)) * uint64_t(sysconf(_SC_PAGE_SIZE));
  EXPECT_EQ(memory_budget(), physical / 2);
  {
    BudgetScope scope(12345);
    EXPECT_EQ(memory_budget(), 12345u);
  }
  EXPECT_EQ(memory_budget(), physical / 2);
}

// ---- Framebuffers ----

TEST(MemoryBudget, FramebufferSizeIsItsAttachmentsAndOverBudgetIsRefusedUpFront) {
  // Per pixel: 16 bytes per RGBA float colour attachment, 4 for depth, 4 each for the
  // primitive id, draw id and overdraw, 1 each for the two quad masks.
  EXPECT_EQ(Framebuffer::bytes_needed(1920, 1080, {}), 1920u * 1080u * 20u);
  EXPECT_EQ(Framebuffer::bytes_needed(16384, 16384,
                                      {.color_attachments = 4,
                                       .depth = true,
                                       .primitive_id = true,
                                       .draw_id = true,
                                       .overdraw = true,
                                       .quad_masks = true}),
            uint64_t(16384) * 16384 * (64 + 4 + 4 + 4 + 4 + 2));
  EXPECT_EQ(Framebuffer::bytes_needed(7, 3, {.color_attachments = 0, .depth = false}), 0u);

  BudgetScope scope(uint64_t(1) << 20);  // 1 MiB
  // 1024 x 1024 x (16 + 4) bytes = 20 MiB.
  EXPECT_EQ(error_message([] { Framebuffer(1024, 1024); }),
            "a 1024x1024 framebuffer (1 colour attachment, depth) needs 20.0 MiB, more than the "
            "memory budget of 1.00 MiB (shadelab --memory-budget, set_memory_budget)");
  EXPECT_THAT(
      error_message([] { Framebuffer(256, 256, {.color_attachments = 2, .primitive_id = true}); }),
      HasSubstr("a 256x256 framebuffer (2 colour attachments, depth, primitive id) needs "
                "2.50 MiB"));
  // 228 x 230 x 20 bytes = 1,048,800 > 1,048,576; 229 x 229 x 20 = 1,048,820 too; 228 x 229
  // x 20 = 1,044,240 fits.
  EXPECT_THAT(error_message([] { Framebuffer(228, 230); }), HasSubstr("needs 1.00 MiB"));
  const Framebuffer fits(228, 229);
  EXPECT_EQ(fits.pixel_count(), 228u * 229u);
}

// ---- Meshes ----

TEST(MemoryBudget, MeshBytesArePositionsNormalsAndIndices) {
  EXPECT_EQ(mesh_bytes(10, 4), 10u * 24u + 4u * 12u);
  EXPECT_EQ(mesh_bytes(10, 4, true), 10u * 36u + 4u * 12u);
  // A UV sphere of s stacks and l slices is (s + 1)(l + 1) vertices and 2 s l triangles
  // less the 2 l degenerate ones at the poles (procedural.h); 100,000 x 100,000 is past
  // 2^28 vertices, so a smaller one shows the budget.
  BudgetScope scope(uint64_t(1) << 20);
  EXPECT_THAT(error_message([] { make_uv_sphere(1.0f, 300, 300); }),
              AllOf(HasSubstr("UV sphere with 300 stacks and 300 slices"),
                    HasSubstr("more than the memory budget of 1.00 MiB")));
  EXPECT_NO_THROW(make_uv_sphere(1.0f, 32, 32));
  const Mesh big = make_plane(1, 1, 100, 100);  // 101^2 vertices, 20,000 triangles: 480 KiB
  EXPECT_THAT(error_message([&] { unweld(big); }),
              HasSubstr("unweld of a mesh with 20000 triangles (60000 vertices) needs 2.29 MiB"));
}

TEST(MemoryBudget, MeshFileIsRefusedBeforeItsImportFromTheCountsItDeclares) {
  // The bunny's OBJ: Assimp makes one vertex per face corner; the face lines say how many.
  const std::filesystem::path bunny = asset_path("bunny.obj");
  std::ifstream in(bunny);
  std::string line;
  uint64_t faces = 0;
  while (std::getline(in, line))
    if (line.rfind("f ", 0) == 0) ++faces;
  ASSERT_GT(faces, 3000u);
  BudgetScope scope(uint64_t(64) << 10);
  const std::string message = error_message([&] { load_mesh(bunny); });
  EXPECT_THAT(message,
              HasSubstr(bunny.string() + ": the import of its " + std::to_string(3 * faces) +
                        " vertices and " + std::to_string(faces) + " triangles needs " +
                        format_bytes(3 * faces * 24 + faces * 12)));
  EXPECT_THAT(message, HasSubstr("more than the memory budget of 64.0 KiB"));
}

TEST(MemoryBudget, SceneCountsItsFramebufferThenEachMeshInOrder) {
  // A 64 x 32 frame (colour, depth, primitive id, draw id: 28 bytes a pixel) and two planes
  // of 10 x 10 cells (121 vertices, 200 triangles: 5,304 bytes each).
  const std::filesystem::path path = write_file(scratch("budget_scene.json"), R"({
    "resolution": [64, 32],
    "objects": [
      {"name": "first", "mesh": {"procedural": "plane", "subdivisions": [10, 10]}},
      {"name": "second", "mesh": {"procedural": "plane", "subdivisions": [10, 10]}}]})");
  const scene::Scene scene = scene::load_scene(path);
  const uint64_t framebuffer = 64 * 32 * 28, plane = 121 * 24 + 200 * 12;
  {
    BudgetScope scope(framebuffer - 1);
    EXPECT_THAT(error_message([&] { scene::build_meshes(scene); }),
                HasSubstr(path.string() + ": a 64x32 framebuffer (1 colour attachment, depth, "
                                          "primitive id, draw id) needs 56.0 KiB"));
  }
  {
    BudgetScope scope(framebuffer + 2 * plane - 1);
    EXPECT_THAT(error_message([&] { scene::build_meshes(scene); }),
                HasSubstr(path.string() + ": second.mesh: with second.mesh, the scene needs " +
                          format_bytes(framebuffer + 2 * plane)));
  }
  BudgetScope scope(framebuffer + 2 * plane);
  EXPECT_EQ(scene::build_meshes(scene).meshes.size(), 2u);
}

// ---- The isolated import ----

// A process that ran imports beside its thread pool keeps drawing on it.
void expect_renderer_still_draws(Renderer& renderer) {
  Framebuffer framebuffer(16, 16);
  const std::vector<glm::vec4> quad = {{-1, -1, 0, 1}, {1, -1, 0, 1}, {1, 1, 0, 1},
                                       {-1, -1, 0, 1}, {1, 1, 0, 1},  {-1, 1, 0, 1}};
  const DrawStatistics stats = testing::draw_counting(renderer, framebuffer, quad);
  EXPECT_EQ(stats.fragment_shader_invocations, 256u);
}

// The import process replaced by programs that misbehave as a hostile file could make it:
// each ends in an error naming the file, and this process and its threads carry on.
TEST(IsolatedImport, CrashesHangsRunawayAllocationsAndGarbageEndInErrors) {
  Renderer renderer({.threads = 2});
  const auto run = [](const std::vector<std::string>& command, std::chrono::milliseconds time,
                      uint64_t memory) {
    return error_message([&] {
      detail::run_import_process(command, {.time = time, .memory = memory}, "hostile.ply");
    });
  };
  const std::chrono::seconds generous(20);
  const uint64_t gib = uint64_t(1) << 30;
  EXPECT_EQ(run({"/bin/sh", "-c", "kill -SEGV $$"}, generous, gib),
            "hostile.ply: the import crashed (signal 11, Segmentation fault); Assimp cannot read "
            "this file");
  EXPECT_THAT(run({"/bin/sh", "-c", "kill -ABRT $$"}, generous, gib),
              HasSubstr("hostile.ply: the import crashed (signal 6, Aborted)"));
  EXPECT_THAT(run({"/bin/sh", "-c", "exit 7"}, generous, gib),
              HasSubstr("hostile.ply: the import ended with exit status 7 and no result"));
  EXPECT_EQ(run({"/bin/sleep", "30"}, std::chrono::milliseconds(300), gib),
            "hostile.ply: the import did not finish within 0.3 s and was stopped (the import "
            "time limit: MeshLoadOptions::time_limit, shadelab --import-time-limit)");
  // /dev/zero has no line end, so tail holds ever more of it.
  EXPECT_THAT(run({"/usr/bin/tail", "/dev/zero"}, generous, uint64_t(64) << 20),
              HasSubstr("hostile.ply: the import used more than 64.0 MiB of memory and was "
                        "stopped"));
  EXPECT_EQ(run({"/bin/echo", "this is not the reply of a mesh import"}, generous, gib),
            "hostile.ply: the import's reply is garbled");
  EXPECT_THAT(run({"/no/such/program"}, generous, gib),
              HasSubstr("hostile.ply: cannot start the import (/no/such/program)"));
  expect_renderer_still_draws(renderer);
}

TEST(IsolatedImport, HelperIsFoundOrNamedWhereItWasLookedFor) {
  EXPECT_TRUE(std::filesystem::is_regular_file(detail::import_helper_path("x.obj")));
  setenv("SHADELAB_IMPORT_HELPER", "/no/such/helper", 1);
  const std::string message = error_message([] { load_mesh(asset_path("bunny.obj")); });
  unsetenv("SHADELAB_IMPORT_HELPER");
  EXPECT_THAT(message, HasSubstr("bunny.obj: SHADELAB_IMPORT_HELPER is /no/such/helper, which is "
                                 "not a file"));
}

TEST(IsolatedImport, LoadMeshGivesTheInProcessMeshAndStopsPastItsTimeLimit) {
  const std::filesystem::path bunny = asset_path("bunny.obj");
  Renderer renderer({.threads = 2});  // threads running beside the import do not matter
  const Mesh isolated = load_mesh(bunny);
  expect_renderer_still_draws(renderer);
  const Mesh in_process = load_mesh(bunny, {.reference_folders = {}, .isolate_import = false});
  EXPECT_EQ(isolated.positions, in_process.positions);
  EXPECT_EQ(isolated.normals, in_process.normals);
  EXPECT_EQ(isolated.indices, in_process.indices);
  // 500 x 500 quads (1.6 MB of vertex text, 500,000 triangles) take Assimp far more than
  // a millisecond.
  const std::filesystem::path grid = write_file(scratch("grid.obj"), grid_obj(500));
  EXPECT_THAT(error_message([&] {
                load_mesh(grid, {.reference_folders = {},
                                 .isolate_import = true,
                                 .time_limit = std::chrono::milliseconds(1)});
              }),
              HasSubstr(grid.string() + ": the import did not finish within 0.001 s"));
}

TEST(IsolatedImport, ImportHoldingMoreThanTheBudgetIsStopped) {
  // The grid declares (500^2 * 2 faces) * 3 corners = 1.5 M vertices and 500 k triangles:
  // 42 MiB as a Mesh. Assimp's import holds several times that (its faces, the parsed
  // file), so a budget of 48 MiB lets the import start and stops it on the way.
  const std::filesystem::path grid = write_file(scratch("grid_budget.obj"), grid_obj(500));
  BudgetScope scope(uint64_t(48) << 20);
  EXPECT_THAT(error_message([&] { load_mesh(grid); }),
              AnyOf(HasSubstr(grid.string() + ": the import used more than 48.0 MiB"),
                    HasSubstr(grid.string() + ": the import needed more than its memory limit"),
                    HasSubstr(grid.string() + ": the import ran out of memory")));
}

// ---- References ----

TEST(MeshReferences, FoldersTheUserAllowsAreReadAndOthersStillRefused) {
  const std::filesystem::path root = scratch("references");
  std::filesystem::remove_all(root);
  std::filesystem::create_directories(root / "models");
  std::filesystem::create_directories(root / "materials");
  std::filesystem::create_directories(root / "elsewhere");
  const std::string triangle = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
  write_file(root / "materials" / "shared.mtl", "newmtl red\nKd 1 0 0\n");
  write_file(root / "elsewhere" / "other.mtl", "newmtl blue\nKd 0 0 1\n");
  const std::filesystem::path model = write_file(
      root / "models" / "model.obj", "mtllib ../materials/shared.mtl\nusemtl red\n" + triangle);
  const std::filesystem::path other = write_file(
      root / "models" / "other.obj", "mtllib ../elsewhere/other.mtl\nusemtl blue\n" + triangle);

  EXPECT_THAT(error_message([&] { load_mesh(model); }),
              AllOf(HasSubstr("materials/shared.mtl, which is outside the model's folder"),
                    HasSubstr("shadelab --allow-references")));
  const MeshLoadOptions allowed{.reference_folders = {root / "materials"}};
  EXPECT_EQ(load_mesh(model, allowed).triangle_count(), 1u);
  EXPECT_THAT(error_message([&] { load_mesh(other, allowed); }),
              HasSubstr("elsewhere/other.mtl, which is outside the model's folder"));
  // "/" allows every file.
  EXPECT_EQ(load_mesh(other, {.reference_folders = {"/"}}).triangle_count(), 1u);
  std::filesystem::remove_all(root);
}

}  // namespace
}  // namespace shadelab
