// Plugins that must be refused, one per compile definition (tests/CMakeLists.txt builds
// each): NO_ENTRY_POINT (a shared object without shadelab_plugin_entry), WRONG_ABI (an
// entry point from another plugin ABI), NAME_CLASH (registers a built-in shader's name,
// after a name of its own that must then not be registered either).
#include <memory>

#include "shadelab/scene/plugin.h"
#include "shadelab/shaders/debug_views.h"
#include "shadelab/shaders/unlit.h"

namespace {

void register_clashing(shadelab::scene::ShaderRegistry& registry) {
  using shadelab::scene::ShaderProgramFor;
  registry.add(std::make_unique<ShaderProgramFor<shadelab::shaders::DepthShader>>("clash.depth"));
  registry.add(
      std::make_unique<ShaderProgramFor<shadelab::shaders::DepthShader>>("phong.per-fragment"));
}

}  // namespace

#if defined(NO_ENTRY_POINT)
extern "C" __attribute__((visibility("default"))) int not_a_shadelab_plugin() {
  return 1;
}
#elif defined(WRONG_ABI)
extern "C" __attribute__((visibility("default"))) const shadelab::scene::PluginInfo*
shadelab_plugin_entry() {
  static const shadelab::scene::PluginInfo info{shadelab::scene::kPluginAbiVersion + 1,
                                                SHADELAB_VERSION_MAJOR, SHADELAB_VERSION_MINOR,
                                                "from the future", register_clashing};
  return &info;
}
#elif defined(NAME_CLASH)
SHADELAB_PLUGIN("clashing names", register_clashing)
#endif
