// Plugins that must be refused, one per compile definition (tests/CMakeLists.txt builds
// each): NO_ENTRY_POINT (a shared object without shadelab_plugin_entry), WRONG_ABI (an
// entry point from another plugin ABI), NAME_CLASH (lists a built-in shader's name, after
// a name of its own that must then not be registered either), WRONG_UNIFORMS (a kernel
// that reads other uniforms than the scene's ShadingUniforms).
#include "shadelab/scene/plugin.h"
#include "shadelab/shaders/debug_views.h"
#include "shadelab/shaders/unlit.h"

namespace {

[[maybe_unused]] const shadelab::scene::PluginShader kClashing[] = {
    {"clash.depth", &shadelab::shader_kernel<shadelab::shaders::DepthShader>(), {}},
    {"phong.per-fragment", &shadelab::shader_kernel<shadelab::shaders::DepthShader>(), {}},
};

[[maybe_unused]] const shadelab::scene::PluginShader kWrongUniforms[] = {
    {"unlit.constant", &shadelab::shader_kernel<shadelab::shaders::ConstantColorShader>(), {}},
};

}  // namespace

#if defined(NO_ENTRY_POINT)
extern "C" __attribute__((visibility("default"))) int not_a_shadelab_plugin() {
  return 1;
}
#elif defined(WRONG_ABI)
extern "C" __attribute__((visibility("default"))) const shadelab::scene::PluginInfo*
shadelab_plugin_entry() {
  static const shadelab::scene::PluginInfo info{shadelab::scene::kPluginAbiVersion + 1,
                                                SHADELAB_VERSION_MAJOR,
                                                SHADELAB_VERSION_MINOR,
                                                "from the future",
                                                kClashing,
                                                2};
  return &info;
}
#elif defined(NAME_CLASH)
SHADELAB_PLUGIN("clashing names", kClashing)
#elif defined(WRONG_UNIFORMS)
SHADELAB_PLUGIN("other uniforms", kWrongUniforms)
#endif
