// Where the project's data is: the committed meshes of assets/ (assets/README.md: provenance
// and licences) and the scenes of scenes/, in the source tree or installed with the
// library; and the Stanford dragon, which is too large to commit and is fetched by
// tools/fetch_dragon.sh into a cache folder.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "shadelab/api.h"

SHADELAB_API_BEGIN

namespace shadelab {

// The folder that holds assets/ and scenes/, from any working directory: $SHADELAB_DATA_DIR
// when set and not empty; else the source tree this library was built from, while it is
// there; else where `cmake --install` put them (PREFIX/share/shadelab). Both paths are
// compiled in (mesh/CMakeLists.txt).
std::filesystem::path data_dir();

// data_dir()/assets/NAME. Throws shadelab::Error naming the path when there is no such file.
std::filesystem::path asset_path(const std::string& name);

// Where find_dragon looks, in order: $SHADELAB_DRAGON_DIR when set and not empty, then
// tools/fetch_dragon.sh's default, ${XDG_CACHE_HOME:-$HOME/.cache}/shadelab/dragon.
std::vector<std::filesystem::path> dragon_search_dirs();

// The dragon PLY of one level, the first found in dragon_search_dirs(): "full"
// (dragon_vrip.ply: 437,645 vertices, 871,414 triangles), "res2" (100,250 / 202,520),
// "res3" (22,998 / 47,794) or "res4" (5,205 / 11,102). Nothing when it is not there (run
// tools/fetch_dragon.sh). Throws shadelab::Error for any other level.
std::optional<std::filesystem::path> find_dragon(const std::string& level);

}  // namespace shadelab

SHADELAB_API_END
