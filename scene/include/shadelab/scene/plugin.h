// Shader plugins: a shared object, built against an installed shadelab, that offers shaders
// by name, so that scene files and `shadelab render --plugin` use them like the built-in
// ones. What crosses the boundary is plain data behind one C entry point: the plugin's name
// and a list of shaders, each a name, a kernel (core/kernel.h) and its traits. The
// kernel runs the plugin's own compiled loops, so its shaders run as fast as built-in ones,
// and everything else (the pipeline, the ray cast, traces, statistics) is the library's,
// so a plugin's shaders are drawn, cross-checked and probed like any other.
//
//   const shadelab::scene::PluginShader kShaders[] = {
//       {"my-shader", &shadelab::shader_kernel<MyShader>(), {}},
//   };
//   SHADELAB_PLUGIN("my shaders", kShaders)
//
// A plugin's kernels read shaders::ShadingUniforms, which a scene fills for every object.
// The entry point returns the plugin's PluginInfo, which load_plugin checks before using
// anything else in it.
#pragma once

#include <cstdint>
#include <filesystem>
#include <iterator>
#include <span>
#include <type_traits>

#include "shadelab/api.h"
#include "shadelab/core/kernel.h"
#include "shadelab/core/shader.h"
#include "shadelab/scene/built_in_shaders.h"
#include "shadelab/scene/scene.h"
#include "shadelab/scene/shader_registry.h"
#include "shadelab/version.h"

SHADELAB_API_BEGIN

namespace shadelab::scene {

// What a plugin and the program loading it must agree on: the layout of PluginInfo and
// PluginShader, and the kernel's (kKernelAbiVersion, which every kernel carries too).
// Bumped with every change to either; load_plugin also requires the same shadelab major
// and minor version, since before 1.0 a minor version may change any of it.
// 5: a plugin lists kernels instead of instantiating the pipeline for its shaders.
// 6: kernel ABI 2 (centroid weights in FragmentKernelInput).
// 7: kernel ABI 3 (sample shading, interpolateAt*, gl_SampleMask).
// 8: kernel ABI 4 (instanced draws and multi-draws, gl_InstanceID and gl_DrawID).
inline constexpr uint32_t kPluginAbiVersion = 8;

// The entry point's name, as SHADELAB_PLUGIN defines it.
inline constexpr const char* kPluginEntryPoint = "shadelab_plugin_entry";

// One shader a plugin offers.
struct PluginShader {
  const char* name;
  const ShaderKernel* kernel;  // reads shaders::ShadingUniforms
  ProgramTraits traits;
};

struct PluginInfo {
  uint32_t abi_version;                   // kPluginAbiVersion as the plugin was built
  uint32_t version_major, version_minor;  // the shadelab it was built against
  const char* name;                       // for messages
  const PluginShader* shaders;
  uint32_t shader_count;
};

static_assert(std::is_standard_layout_v<PluginShader> && std::is_standard_layout_v<PluginInfo>,
              "a plugin's description crosses its C entry point");

// Loads the plugin at `path` (dlopen) and adds its shaders to `registry`. The shared object
// stays loaded for the rest of the process: the kernels it lists live in its code. Throws
// shadelab::Error naming the file when it cannot be opened, has no entry point, was built
// against another ABI or shadelab version, lists a shader whose kernel cannot be drawn, or
// a name `registry` already has (then none of its shaders are added).
void load_plugin(const std::filesystem::path& path, ShaderRegistry& registry);

// The built-in shaders and those of every plugin in `plugins`, each file loaded once
// however many times it is named.
ShaderRegistry registry_with_plugins(std::span<const std::filesystem::path> plugins);

// The built-in shaders, those of `extra_plugins` (a command line's --plugin), then those of
// the scene's own plugins, each file once. An error in one of the scene's plugins names
// the scene file and the key: "scene.json: plugins[1]: toon.so: cannot load ...".
ShaderRegistry scene_registry(const Scene& scene,
                              std::span<const std::filesystem::path> extra_plugins = {});

}  // namespace shadelab::scene

SHADELAB_API_END

// Defines the plugin's entry point: `name` (a string) and `shaders`, an array of
// PluginShader with static storage.
#define SHADELAB_PLUGIN(name, shaders)                                                    \
  extern "C" __attribute__((visibility("default"))) const ::shadelab::scene::PluginInfo*  \
  shadelab_plugin_entry() {                                                               \
    static const ::shadelab::scene::PluginInfo info{::shadelab::scene::kPluginAbiVersion, \
                                                    SHADELAB_VERSION_MAJOR,               \
                                                    SHADELAB_VERSION_MINOR,               \
                                                    name,                                 \
                                                    std::data(shaders),                   \
                                                    uint32_t(std::size(shaders))};        \
    return &info;                                                                         \
  }
