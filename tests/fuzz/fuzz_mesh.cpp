// libFuzzer target: the mesh loaders (OBJ, PLY, glTF, GLB), through load_mesh with the
// import in-process, so that libFuzzer sees Assimp's coverage and any crash where it
// happens (a program's load_mesh would report it as an error). The first byte picks the format; the
// rest is the file, written to a scratch folder of the process's own. Any input either loads into a
// mesh the loader's guarantees hold for (mesh/mesh.h: finite positions, indices in range, whole
// triangles) or throws shadelab::Error; anything else is a finding.
#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "shadelab/core/types.h"
#include "shadelab/mesh/load_mesh.h"

namespace {

const std::filesystem::path& scratch_folder() {
  static const std::filesystem::path folder = [] {
    std::filesystem::path path =
        std::filesystem::temp_directory_path() / ("shadelab-fuzz-mesh-" + std::to_string(getpid()));
    std::filesystem::create_directories(path);
    return path;
  }();
  return folder;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  constexpr const char* kExtensions[] = {".obj", ".ply", ".gltf", ".glb"};
  const std::filesystem::path file =
      scratch_folder() / (std::string("input") + kExtensions[data[0] % 4]);
  {
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data + 1), std::streamsize(size - 1));
  }
  try {
    const shadelab::Mesh mesh =
        shadelab::load_mesh(file, {.reference_folders = {}, .isolate_import = false});
    if (mesh.indices.empty() || mesh.indices.size() % 3 != 0) __builtin_trap();
    for (const uint32_t index : mesh.indices)
      if (index >= mesh.vertex_count()) __builtin_trap();
    for (const float p : mesh.positions)
      if (!std::isfinite(p)) __builtin_trap();
  } catch (const shadelab::Error&) {
    // The expected way to refuse an input.
  }
  return 0;
}
