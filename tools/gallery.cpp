#include "gallery.h"

#include <algorithm>
#include <chrono>
#include <cstdio>

#include "shadelab/core/types.h"
#include "shadelab/mesh/assets.h"
#include "shadelab/scene/image_io.h"
#include "shadelab/scene/render.h"
#include "shadelab/scene/scene_file.h"

namespace shadelab::tools {

std::filesystem::path default_gallery_scenes() {
  return data_dir() / "scenes" / "gallery";
}

std::vector<std::filesystem::path> render_gallery(const GalleryOptions& options) {
  if (!std::filesystem::is_directory(options.scenes))
    throw Error(options.scenes.string() + ": no such folder of gallery scenes");
  std::vector<std::filesystem::path> scene_files;
  for (const auto& entry : std::filesystem::directory_iterator(options.scenes))
    if (entry.path().extension() == ".json") scene_files.push_back(entry.path());
  std::sort(scene_files.begin(), scene_files.end());
  if (scene_files.empty()) throw Error(options.scenes.string() + ": no scene files (*.json)");

  std::error_code error;
  std::filesystem::create_directories(options.output, error);
  if (error)
    throw Error(options.output.string() + ": cannot create the folder: " + error.message());

  Renderer renderer({.threads = options.threads});
  std::vector<scene::ContactSheetEntry> sheet;
  std::vector<std::filesystem::path> written;
  for (size_t i = 0; i < scene_files.size(); ++i) {
    const auto start = std::chrono::steady_clock::now();
    const scene::Scene figure = scene::load_scene(scene_files[i]);
    const std::filesystem::path image = options.output / (scene_files[i].stem().string() + ".png");
    scene::render_and_write(figure, renderer, &image);
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    if (options.progress)
      std::fprintf(stderr, "[%zu/%zu] %s (%.0f ms)\n", i + 1, scene_files.size(),
                   image.string().c_str(), ms);
    sheet.push_back(
        {image, figure.caption.empty() ? scene_files[i].stem().string() : figure.caption});
    written.push_back(image);
  }
  const std::filesystem::path contact_sheet = options.output / "contact-sheet.png";
  scene::write_contact_sheet(sheet, contact_sheet);
  written.push_back(contact_sheet);
  return written;
}

}  // namespace shadelab::tools
