// asset_path, dragon_search_dirs, find_dragon: see assets.h.
#include "shadelab/mesh/assets.h"

#include <cstdlib>

#include "shadelab/core/types.h"

namespace shadelab {
namespace {

// A variable's value, or empty when it is unset or empty.
std::string environment(const char* variable) {
  const char* value = std::getenv(variable);
  return value ? value : "";
}

}  // namespace

std::filesystem::path data_dir() {
  if (const std::string dir = environment("SHADELAB_DATA_DIR"); !dir.empty()) return dir;
  std::error_code error;
  const std::filesystem::path source_tree = SHADELAB_DATA_DIR_BUILD;
  if (std::filesystem::is_directory(source_tree / "assets", error)) return source_tree;
  return SHADELAB_DATA_DIR_INSTALL;
}

std::filesystem::path asset_path(const std::string& name) {
  const std::filesystem::path path = data_dir() / "assets" / name;
  std::error_code error;
  if (!std::filesystem::is_regular_file(path, error))
    throw Error("asset " + name + ": no file " + path.string());
  return path;
}

std::vector<std::filesystem::path> dragon_search_dirs() {
  std::vector<std::filesystem::path> dirs;
  if (const std::string dir = environment("SHADELAB_DRAGON_DIR"); !dir.empty())
    dirs.emplace_back(dir);
  // As the XDG base directory specification (and tools/fetch_dragon.sh) define the cache.
  if (const std::string cache = environment("XDG_CACHE_HOME"); !cache.empty())
    dirs.push_back(std::filesystem::path(cache) / "shadelab" / "dragon");
  else if (const std::string home = environment("HOME"); !home.empty())
    dirs.push_back(std::filesystem::path(home) / ".cache" / "shadelab" / "dragon");
  return dirs;
}

std::optional<std::filesystem::path> find_dragon(const std::string& level) {
  std::string file;
  if (level == "full")
    file = "dragon_vrip.ply";
  else if (level == "res2" || level == "res3" || level == "res4")
    file = "dragon_vrip_" + level + ".ply";
  else
    throw Error("dragon level '" + level + "'; the levels are full, res2, res3 and res4");
  for (const std::filesystem::path& dir : dragon_search_dirs()) {
    std::error_code error;
    if (std::filesystem::is_regular_file(dir / file, error)) return dir / file;
  }
  return std::nullopt;
}

}  // namespace shadelab
