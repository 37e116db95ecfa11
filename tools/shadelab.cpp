// shadelab: the command line.
//   shadelab render SCENE.json -o OUT.png [--set key=value]... [--aov name=file]... [--stats]
//   shadelab crosscheck SCENE.json [--tolerance REL] [--heatmap OUT.png] [--json OUT.json]
//   shadelab probe SCENE.json --pixel X,Y [--json] [--varying NAME]...
//   shadelab gallery [-o DIR]
//   shadelab shaders
// Resource options, before or after the command: --memory-budget SIZE (framebuffers and
// meshes past it are refused up front), --allow-references DIR (more folders mesh files
// may refer to), --import-time-limit SECONDS (an import running longer is stopped).
// Errors are one line on stderr ("shadelab: FILE: key: problem") and exit status 1;
// usage errors exit with CLI11's status; a cross-check that fails exits with status 2.
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "gallery.h"
#include "shadelab/core/memory_budget.h"
#include "shadelab/crosscheck/heat_map.h"
#include "shadelab/crosscheck/probe.h"
#include "shadelab/crosscheck/scene_crosscheck.h"
#include "shadelab/scene/image_io.h"
#include "shadelab/scene/plugin.h"
#include "shadelab/scene/render.h"
#include "shadelab/scene/scene_file.h"

namespace {

using namespace shadelab;

double ms(uint64_t ns) {
  return double(ns) * 1e-6;
}

void print_statistics(const DrawStatistics& s) {
  const auto line = [](const char* name, uint64_t value) {
    std::printf("  %-28s %llu\n", name, (unsigned long long)value);
  };
  line("vertices submitted", s.vertices_submitted);
  line("primitives submitted", s.primitives_submitted);
  line("vertex shader invocations", s.vertex_shader_invocations);
  line("clipping input primitives", s.clipping_input_primitives);
  line("clipping output primitives", s.clipping_output_primitives);
  line("clipped primitives", s.clipped_primitives);
  line("non-finite primitives", s.nonfinite_primitives);
  line("culled primitives", s.culled_primitives);
  line("degenerate primitives", s.degenerate_primitives);
  line("primitives outside the viewport", s.outside_viewport_primitives);
  line("primitives between pixel centres", s.between_pixel_centers_primitives);
  line("primitives outside the scissor", s.outside_scissor_primitives);
  line("rasterized primitives", s.rasterized_primitives);
  line("tiles touched", s.tiles_touched);
  line("fragment shader invocations", s.fragment_shader_invocations);
  line("helper invocations", s.helper_invocations);
  line("early depth rejects", s.early_depth_rejects);
  line("late depth rejects", s.late_depth_rejects);
  line("discarded fragments", s.discarded_fragments);
  line("samples passed", s.samples_passed);
  line("multi-triangle batch lanes", s.multi_triangle_batch_lanes);
  std::printf("  %-28s %.3f ms\n", "vertex stage", ms(s.vertex_stage_ns));
  std::printf("  %-28s %.3f ms\n", "setup and binning", ms(s.setup_and_binning_ns));
  std::printf("  %-28s %.3f ms\n", "rasterization and fragments", ms(s.raster_and_fragment_ns));
  std::printf("  %-28s %.3f ms\n", "  rasterization", ms(s.rasterization_ns));
  std::printf("  %-28s %.3f ms\n", "  fragment shading", ms(s.fragment_shading_ns));
  std::printf("  %-28s %.3f ms\n", "  output", ms(s.output_ns));
  std::printf("  %-28s %.3f ms\n", "  idle (outside the tiles)", ms(s.raster_idle_ns));
}

// The built-in shaders and those of the plugins the command line and the scene name.
scene::ShaderRegistry shaders_of(const std::vector<std::string>& plugins,
                                 const scene::Scene* scene = nullptr) {
  const std::vector<std::filesystem::path> files(plugins.begin(), plugins.end());
  return scene ? scene::scene_registry(*scene, files) : scene::registry_with_plugins(files);
}

int render(const std::string& scene_path, const std::string& output, std::vector<std::string> sets,
           const std::vector<std::string>& aovs, const std::vector<std::string>& plugins,
           int threads, int tile_size, bool stats, bool quiet,
           const MeshLoadOptions& mesh_loading) {
  // --aov and --threads are scene fields too: they become overrides, checked like any.
  for (const std::string& aov : aovs) {
    const size_t equals = aov.find('=');
    if (equals == std::string::npos || equals == 0 || equals + 1 == aov.size())
      throw Error("--aov " + aov + ": expected name=file (e.g. depth=depth.exr)");
    sets.push_back("outputs.aovs." + aov.substr(0, equals) + "=" +
                   nlohmann::json(aov.substr(equals + 1)).dump());
  }
  if (threads >= 0) sets.push_back("threads=" + std::to_string(threads));
  if (tile_size >= 0) sets.push_back("tile_size=" + std::to_string(tile_size));
  scene::Scene scene = scene::load_scene(scene_path, sets);
  scene.mesh_loading = mesh_loading;
  if (output.empty() && !scene.outputs.color && scene.outputs.aovs.empty())
    throw Error(scene_path + ": nothing to write: give -o OUT.png or outputs.color");

  const scene::ShaderRegistry registry = shaders_of(plugins, &scene);
  Renderer renderer({.threads = scene.threads,
                     .tile_size = scene.tile_size ? scene.tile_size : kDefaultTileSize,
                     .time_stages = stats});
  const bool progress = !quiet && isatty(STDERR_FILENO);
  const std::filesystem::path output_path = output;
  const auto start = std::chrono::steady_clock::now();
  const scene::RenderResult result = scene::render_and_write(
      scene, renderer, output.empty() ? nullptr : &output_path, registry,
      progress ? scene::Progress([](std::string_view line) {
        std::fprintf(stderr, "  drawing %.*s\n", int(line.size()), line.data());
      })
               : scene::Progress());
  const double total_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  const DrawStatistics& s = result.statistics;
  const std::string written =
      output.empty() ? (scene.outputs.color ? scene.outputs.color->string() : "no colour image")
                     : output;
  if (!quiet)
    std::printf(
        "%s: %ux%u, %zu draws, %llu triangles, %llu vertex invocations, %llu fragments "
        "(+%llu helpers), %u threads, %.1f ms (draws %.1f: vertex %.1f, setup %.1f, raster and "
        "fragments %.1f) -> %s\n",
        scene_path.c_str(), scene.width, scene.height, scene.objects.size(),
        (unsigned long long)s.primitives_submitted, (unsigned long long)s.vertex_shader_invocations,
        (unsigned long long)s.fragment_shader_invocations, (unsigned long long)s.helper_invocations,
        renderer.threads(), total_ms,
        ms(s.vertex_stage_ns + s.setup_and_binning_ns + s.raster_and_fragment_ns),
        ms(s.vertex_stage_ns), ms(s.setup_and_binning_ns), ms(s.raster_and_fragment_ns),
        written.c_str());
  if (result.interpolation_error && !quiet) {
    const scene::InterpolationError& error = *result.interpolation_error;
    const auto where = [&](const scene::InterpolationErrorAt& at) {
      return scene.objects[at.object].name + " primitive " + std::to_string(at.primitive_id) +
             ", " + at.component + ", pixel (" + std::to_string(at.x) + ", " +
             std::to_string(int32_t(scene.height) - 1 - at.y) + ")";
    };
    if (error.largest_ulps.ulps == 0)
      std::printf("interpolation error over %llu fragments: none, every varying exact\n",
                  (unsigned long long)error.fragments);
    else
      std::printf(
          "interpolation error over %llu fragments: largest %.3g (%s); most ulps %lld (%s)\n",
          (unsigned long long)error.fragments, error.largest_error.error,
          where(error.largest_error).c_str(), (long long)error.largest_ulps.ulps,
          where(error.largest_ulps).c_str());
  }
  if (stats) {
    for (size_t i = 0; i < result.per_object.size(); ++i) {
      std::printf("%s (%s):\n", scene.objects[i].name.c_str(),
                  scene::registry_name(scene.objects[i].shader).c_str());
      print_statistics(result.per_object[i]);
    }
    if (result.per_object.size() > 1) {
      std::printf("all draws:\n");
      print_statistics(s);
    }
  }
  return 0;
}

// JSON is UTF-8, and a file name need not be: a report shows its other bytes as U+FFFD.
constexpr auto kInvalidUtf8 = nlohmann::json::error_handler_t::replace;

// Exit status of a cross-check that ran and found disagreements the rules do not explain.
constexpr int kCrosscheckFailed = 2;

struct CrosscheckOptions {
  std::string scene_path;
  std::vector<std::string> sets;
  std::vector<std::string> plugins;
  crosscheck::Tolerance tolerance;
  std::string heatmap, json;
  int threads = -1;
  bool quiet = false;
};

int crosscheck_command(CrosscheckOptions options, const MeshLoadOptions& mesh_loading) {
  if (!(options.tolerance.relative >= 0) || !(options.tolerance.absolute >= 0))
    throw Error("--tolerance and --absolute-tolerance must be numbers >= 0");
  if (options.threads >= 0) options.sets.push_back("threads=" + std::to_string(options.threads));
  scene::Scene scene = scene::load_scene(options.scene_path, options.sets);
  scene.mesh_loading = mesh_loading;
  // Outputs are checked before the work, as render does.
  if (!options.heatmap.empty()) scene::check_image_path(options.heatmap, false, "the heat map");
  if (!options.json.empty()) {
    const std::filesystem::path folder = std::filesystem::path(options.json).parent_path();
    if (!folder.empty() && !std::filesystem::is_directory(folder))
      throw Error(options.json + ": the report's folder " + folder.string() + " does not exist");
  }
  // Plugins load as render loads them: their shaders are cast like the built-in ones.
  const scene::ShaderRegistry registry = shaders_of(options.plugins, &scene);
  Renderer renderer({.threads = scene.threads,
                     .tile_size = scene.tile_size ? scene.tile_size : kDefaultTileSize});
  scene::SceneMeshes meshes = scene::build_meshes(scene);
  const bool progress = !options.quiet && isatty(STDERR_FILENO);
  const crosscheck::SceneCrosscheck result = crosscheck::crosscheck_scene(
      scene, renderer, meshes, options.tolerance,
      progress ? scene::Progress([](std::string_view line) {
        std::fprintf(stderr, "  %.*s\n", int(line.size()), line.data());
      })
               : scene::Progress(),
      nullptr, registry);
  if (!options.heatmap.empty())
    scene::write_color_image(crosscheck::heat_map_with_legend(result.comparison), options.heatmap);
  if (!options.json.empty()) {
    scene::write_text_file(options.json, crosscheck::report_json(scene, result, options.tolerance)
                                                 .dump(2, ' ', false, kInvalidUtf8) +
                                             "\n");
  }
  if (!options.quiet) std::fputs(crosscheck::report_text(scene, result).c_str(), stdout);
  return result.comparison.report.passed() ? 0 : kCrosscheckFailed;
}

struct ProbeOptions {
  std::string scene_path;
  std::string pixel;  // "X,Y", image coordinates
  std::vector<std::string> sets, varyings, plugins;
  bool json = false;
};

int probe_command(const ProbeOptions& options, const MeshLoadOptions& mesh_loading) {
  unsigned x = 0, y = 0;
  char rest = 0;
  if (std::sscanf(options.pixel.c_str(), "%u,%u%c", &x, &y, &rest) != 2)
    throw Error("--pixel " + options.pixel + ": expected X,Y (image coordinates, e.g. 120,80)");
  scene::Scene scene = scene::load_scene(options.scene_path, options.sets);
  scene.mesh_loading = mesh_loading;
  const scene::ShaderRegistry registry = shaders_of(options.plugins, &scene);
  Renderer renderer({.threads = scene.threads,
                     .tile_size = scene.tile_size ? scene.tile_size : kDefaultTileSize});
  scene::SceneMeshes meshes = scene::build_meshes(scene);
  crosscheck::ProbeResult probe = crosscheck::probe_scene(scene, renderer, meshes, x, y, registry);
  nlohmann::json json = crosscheck::probe_json(scene, probe);
  if (!options.varyings.empty()) {
    // Only the named varyings (a name covers its components: "eye_normal" -> .x, .y, .z).
    auto named = [&](const std::string& component) {
      for (const std::string& name : options.varyings)
        if (component == name || component.rfind(name + ".", 0) == 0) return true;
      return false;
    };
    for (const std::string& name : options.varyings) {
      bool declared = false;
      for (const auto& components : probe.component_names)
        for (const std::string& component : components)
          declared = declared || component == name || component.rfind(name + ".", 0) == 0;
      if (!declared)
        throw Error(options.scene_path + ": --varying " + name +
                    ": no shader in the scene declares a varying of that name");
    }
    for (nlohmann::json& draw : json["draws"])
      for (nlohmann::json& fragment : draw["fragments"]) {
        nlohmann::json kept = nlohmann::json::array();
        for (const nlohmann::json& varying : fragment["varyings"])
          if (named(varying["name"].get<std::string>())) kept.push_back(varying);
        fragment["varyings"] = kept;
      }
  }
  if (options.json) {
    std::printf("%s\n", json.dump(2, ' ', false, kInvalidUtf8).c_str());
  } else {
    // The text is made from the same JSON, filtered or not.
    std::fputs(crosscheck::probe_text(scene, probe, json).c_str(), stdout);
  }
  return 0;
}

// The options every command reads, given before or after the command's name.
struct ResourceOptions {
  std::string memory_budget;
  std::vector<std::string> reference_folders;
  double import_time_limit_s = 60;
};

void add_resource_options(CLI::App& app, ResourceOptions& options) {
  app.add_option("--memory-budget", options.memory_budget,
                 "Most memory a framebuffer or a scene may need, e.g. 4GiB (default: half the "
                 "machine's)")
      ->type_name("SIZE");
  app.add_option("--allow-references", options.reference_folders,
                 "Let mesh files refer to files in this folder too (default: the mesh's own)")
      ->type_name("DIR");
  app.add_option("--import-time-limit", options.import_time_limit_s,
                 "Stop a mesh import that runs longer")
      ->type_name("SECONDS")
      ->capture_default_str();
}

// Applies the options: sets the memory budget and returns how meshes load.
MeshLoadOptions apply(const ResourceOptions& options) {
  if (!options.memory_budget.empty()) set_memory_budget(parse_bytes(options.memory_budget));
  if (!(options.import_time_limit_s > 0 && options.import_time_limit_s <= 86400))
    throw Error("--import-time-limit " + std::to_string(options.import_time_limit_s) +
                ": expected seconds in (0, 86400]");
  MeshLoadOptions loading;
  for (const std::string& folder : options.reference_folders) {
    if (!std::filesystem::is_directory(folder))
      throw Error("--allow-references " + folder + ": no such folder");
    loading.reference_folders.emplace_back(folder);
  }
  loading.time_limit = std::chrono::milliseconds(std::llround(options.import_time_limit_s * 1000));
  return loading;
}

// CLI11 reads an argument that starts with '-' as an option; when such an argument names
// an existing file, the user most likely meant the file, and is told how to write it.
void explain_dash_leading_files(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    const std::string argument = argv[i];
    if (argument == "--") return;
    std::error_code error;
    if (argument.size() > 1 && argument[0] == '-' && std::filesystem::exists(argument, error))
      std::fprintf(stderr,
                   "shadelab: '%s' is a file whose name starts with '-'; write it as ./%s, or "
                   "put -- before it\n",
                   argument.c_str(), argument.c_str());
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"shadelab: a GL-exact software rendering pipeline", "shadelab"};
  app.require_subcommand(1);
  // Options of the app are accepted after a command's name too.
  app.fallthrough();
  ResourceOptions resources;
  add_resource_options(app, resources);

  CLI::App* render_command = app.add_subcommand("render", "Render a scene file to images");
  std::string scene_path, output;
  std::vector<std::string> sets, aovs, plugins;
  int threads = -1, tile_size = -1;
  bool stats = false, quiet = false;
  render_command->add_option("scene", scene_path, "Scene file (JSON, docs/scene-format.md)")
      ->required();
  render_command->add_option("-o,--output", output, "Colour image (.png 8-bit, .exr float)");
  render_command->add_option("--set", sets, "Override a scene field: key.path=value")
      ->type_name("KEY=VALUE");
  render_command
      ->add_option("--aov", aovs,
                   "Also write an output variable (EXR; docs/probe.md lists them), e.g. "
                   "depth=d.exr")
      ->type_name("NAME=FILE");
  render_command->add_option("--plugin", plugins, "Load shaders from a plugin (docs/api.md)")
      ->type_name("FILE");
  render_command->add_option("--threads", threads, "Threads (0: one per hardware thread)");
  render_command->add_option("--tile-size", tile_size, "Tile size in pixels (even, 8 to 1024)");
  render_command->add_flag("--stats", stats, "Print each draw's pipeline statistics");
  render_command->add_flag("-q,--quiet", quiet, "No summary line and no progress");

  CLI::App* crosscheck_command_line = app.add_subcommand(
      "crosscheck", "Rasterize a scene and ray cast it with Embree, and compare the two");
  CrosscheckOptions check;
  crosscheck_command_line->add_option("scene", check.scene_path, "Scene file (JSON)")->required();
  crosscheck_command_line
      ->add_option("--tolerance", check.tolerance.relative,
                   "Relative colour tolerance on pixels of the same primitive")
      ->capture_default_str();
  crosscheck_command_line
      ->add_option("--absolute-tolerance", check.tolerance.absolute, "Absolute colour tolerance")
      ->capture_default_str();
  crosscheck_command_line->add_option(
      "--heatmap", check.heatmap,
      "Heat map of the pixel classes and differences, with a legend (PNG)");
  crosscheck_command_line->add_option("--json", check.json, "Report (JSON)");
  crosscheck_command_line->add_option("--plugin", check.plugins,
                                      "Load shaders from a plugin (docs/api.md)");
  crosscheck_command_line->add_option("--set", check.sets, "Override a scene field: key.path=value")
      ->type_name("KEY=VALUE");
  crosscheck_command_line->add_option("--threads", check.threads,
                                      "Threads (0: one per hardware thread)");
  crosscheck_command_line->add_flag("-q,--quiet", check.quiet, "No summary and no progress");

  CLI::App* probe_command_line = app.add_subcommand(
      "probe", "The history of one pixel: every fragment, exactly, and what the ray cast sees");
  ProbeOptions probe;
  probe_command_line->add_option("scene", probe.scene_path, "Scene file (JSON)")->required();
  probe_command_line
      ->add_option("--pixel", probe.pixel, "Image coordinates: x right, y down, origin top-left")
      ->type_name("X,Y")
      ->required();
  probe_command_line->add_flag("--json", probe.json, "Print the history as JSON (docs/probe.md)");
  probe_command_line->add_option("--varying", probe.varyings, "Show only this varying")
      ->type_name("NAME");
  probe_command_line->add_option("--plugin", probe.plugins,
                                 "Load shaders from a plugin (docs/api.md)");
  probe_command_line->add_option("--set", probe.sets, "Override a scene field: key.path=value")
      ->type_name("KEY=VALUE");

  CLI::App* gallery_command =
      app.add_subcommand("gallery", "Render every figure of the shading chapter, no input needed");
  tools::GalleryOptions gallery;
  gallery.scenes = tools::default_gallery_scenes();
  gallery.output = "gallery";
  gallery_command->add_option("-o,--output", gallery.output, "Folder for the images")
      ->capture_default_str();
  gallery_command->add_option("--scenes", gallery.scenes, "Folder of scene files")
      ->capture_default_str();
  gallery_command->add_option("--threads", gallery.threads, "Threads (0: one per hardware thread)");

  CLI::App* shaders_command =
      app.add_subcommand("shaders", "List the shaders scene files can name");
  std::vector<std::string> shader_plugins;
  shaders_command->add_option("--plugin", shader_plugins, "Also list a plugin's shaders")
      ->type_name("FILE");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& error) {
    if (error.get_exit_code() != 0) explain_dash_leading_files(argc, argv);
    return app.exit(error);
  }
  try {
    const MeshLoadOptions mesh_loading = apply(resources);
    if (*render_command)
      return render(scene_path, output, sets, aovs, plugins, threads, tile_size, stats, quiet,
                    mesh_loading);
    if (*crosscheck_command_line) return crosscheck_command(check, mesh_loading);
    if (*probe_command_line) return probe_command(probe, mesh_loading);
    if (*gallery_command) {
      const auto images = tools::render_gallery(gallery);
      std::printf("shadelab gallery: wrote %zu figures and %s\n", images.size() - 1,
                  images.back().string().c_str());
      return 0;
    }
    if (*shaders_command) {
      for (const std::string& name : shaders_of(shader_plugins).names())
        std::printf("%s\n", name.c_str());
      return 0;
    }
  } catch (const std::exception& error) {
    std::fprintf(stderr, "shadelab: %s\n", error.what());
    return 1;
  }
  return 0;
}
