// libFuzzer target: the scene-file parser. Any input either parses or throws
// shadelab::Error; anything else (another exception, a crash, a sanitizer report, a hang)
// is a finding. Mesh files a scene names are not opened: parsing only checks the scene.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "shadelab/core/types.h"
#include "shadelab/scene/scene_file.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const shadelab::scene::Scene scene =
        shadelab::scene::parse_scene(text, "fuzz.json", "/nonexistent-fuzz-folder");
    // What the parser promises of a scene it accepts.
    if (scene.width < 1 || scene.height < 1) __builtin_trap();
  } catch (const shadelab::Error&) {
    // The expected way to refuse an input.
  }
  return 0;
}
