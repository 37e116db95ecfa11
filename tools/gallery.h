// The gallery: every figure of the cookbook's shading chapter, one scene file each in
// scenes/gallery/, rendered to DIR/<scene name>.png (the scene's name is its caption in
// words) and laid out with captions in DIR/contact-sheet.png.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace shadelab::tools {

struct GalleryOptions {
  std::filesystem::path scenes;  // the folder of scene files
  std::filesystem::path output;  // created when missing
  uint32_t threads = 0;
  bool progress = true;  // a line per figure on stderr
};

// The folder of gallery scenes in the source tree this program was built from.
std::filesystem::path default_gallery_scenes();

// Renders every *.json in options.scenes, in name order; returns the images written,
// the contact sheet last. Throws shadelab::Error naming the scene that failed.
std::vector<std::filesystem::path> render_gallery(const GalleryOptions& options);

}  // namespace shadelab::tools
