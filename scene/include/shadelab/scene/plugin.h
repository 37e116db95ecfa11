// Shader plugins: a shared object, built against an installed shadelab, that defines shaders
// in C++ and registers them by name, so that scene files and `shadelab render --plugin`
// use them like the built-in ones. The plugin instantiates the pipeline for its own shader
// types (ShaderProgramFor<S>), so its shaders run as fast as built-in ones.
//
// A plugin defines one entry point with SHADELAB_PLUGIN:
//
//   void register_my_shaders(shadelab::scene::ShaderRegistry& registry) {
//     registry.add(std::make_unique<shadelab::scene::ShaderProgramFor<MyShader>>("my-shader"));
//   }
//   SHADELAB_PLUGIN("my shaders", register_my_shaders)
//
// The entry point returns the plugin's PluginInfo, which load_plugin checks before calling
// anything else in it.
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>

#include "shadelab/api.h"
#include "shadelab/scene/scene.h"
#include "shadelab/scene/shader_registry.h"
#include "shadelab/version.h"

SHADELAB_API_BEGIN

namespace shadelab::scene {

// What a plugin and the program loading it must agree on: the layout of everything the
// pipeline's templates and ShaderProgram touch. Bumped with every change to that layout;
// load_plugin also requires the same shadelab major and minor version, since before 1.0 a
// minor version may change any of it.
// 2: DrawStatistics (which a plugin's draws return) gained raster_idle_ns.
// 3: DrawStatistics gained multi_triangle_batch_lanes.
// 4: Renderer::draw and ThreadPool::for_each_index, inline in a plugin's draws, set the
//    pipeline's floating-point mode (a plugin built before would compute a loop of one
//    index, and every loop on one thread, with IEEE denormals).
inline constexpr uint32_t kPluginAbiVersion = 4;

// The entry point's name, as SHADELAB_PLUGIN defines it.
inline constexpr const char* kPluginEntryPoint = "shadelab_plugin_entry";

struct PluginInfo {
  uint32_t abi_version;                   // kPluginAbiVersion as the plugin was built
  uint32_t version_major, version_minor;  // the shadelab it was built against
  const char* name;                       // for messages
  void (*register_shaders)(ShaderRegistry& registry);
};

// Loads the plugin at `path` (dlopen) and adds its shaders to `registry`. The shared object
// stays loaded for the rest of the process: the programs it registered live in its code.
// Throws shadelab::Error naming the file when it cannot be opened, has no entry point, was
// built against another ABI or shadelab version, or registers a name `registry` already has
// (then none of its shaders are added).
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

// Defines the plugin's entry point: `name` (a string) and `register_function`, a
// void(shadelab::scene::ShaderRegistry&) that adds the plugin's shaders.
#define SHADELAB_PLUGIN(name, register_function)                                              \
  extern "C" __attribute__((visibility("default"))) const ::shadelab::scene::PluginInfo*      \
  shadelab_plugin_entry() {                                                                   \
    static const ::shadelab::scene::PluginInfo info{                                          \
        ::shadelab::scene::kPluginAbiVersion, SHADELAB_VERSION_MAJOR, SHADELAB_VERSION_MINOR, \
        name, register_function};                                                             \
    return &info;                                                                             \
  }
