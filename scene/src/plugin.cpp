// Loading shader plugins: dlopen, the entry point, the version checks, then registration
// into a registry of the plugin's own, merged only when no name clashes.
#include "shadelab/scene/plugin.h"

#include <dlfcn.h>

#include <set>
#include <string>

#include "shadelab/core/types.h"

namespace shadelab::scene {
namespace {

[[noreturn]] void fail(const std::filesystem::path& path, const std::string& problem) {
  throw Error(path.string() + ": " + problem);
}

std::string version(uint32_t major, uint32_t minor) {
  return std::to_string(major) + "." + std::to_string(minor);
}

}  // namespace

void load_plugin(const std::filesystem::path& path, ShaderRegistry& registry) {
  // dlopen searches the library path for a bare name; a plugin is a file the user names.
  const std::filesystem::path file =
      path.has_parent_path() ? path : std::filesystem::path(".") / path;
  if (!std::filesystem::is_regular_file(file)) fail(path, "no such plugin file");
  // RTLD_NOW: an unresolved symbol is an error here rather than in the middle of a draw.
  // Never closed: the programs it registers live in its code.
  void* library = dlopen(file.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!library) {
    const char* problem = dlerror();
    fail(path, std::string("cannot load the plugin: ") + (problem ? problem : "unknown error"));
  }
  using Entry = const PluginInfo* (*)();
  const auto entry = reinterpret_cast<Entry>(dlsym(library, kPluginEntryPoint));
  if (!entry)
    fail(path, std::string("not a shadelab plugin: it has no ") + kPluginEntryPoint +
                   " entry point (define one with SHADELAB_PLUGIN, shadelab/scene/plugin.h)");
  const PluginInfo* info = entry();
  if (!info) fail(path, "the plugin's entry point returned nothing");
  if (info->abi_version != kPluginAbiVersion)
    fail(path, "built for plugin ABI " + std::to_string(info->abi_version) + "; this shadelab (" +
                   SHADELAB_VERSION_STRING + ") loads ABI " + std::to_string(kPluginAbiVersion) +
                   ": rebuild the plugin against it");
  if (info->version_major != SHADELAB_VERSION_MAJOR ||
      info->version_minor != SHADELAB_VERSION_MINOR)
    fail(path, "built against shadelab " + version(info->version_major, info->version_minor) +
                   "; this is " + SHADELAB_VERSION_STRING + ": rebuild the plugin against it");
  if (info->shader_count > 0 && !info->shaders) fail(path, "the plugin lists no shaders");
  ShaderRegistry own;
  try {
    for (uint32_t i = 0; i < info->shader_count; ++i) {
      const PluginShader& shader = info->shaders[i];
      if (!shader.name || !shader.kernel)
        throw Error("shaders[" + std::to_string(i) + "] has no name or no kernel");
      own.add(ShaderProgram(shader.name, *shader.kernel, shader.traits));
    }
    registry.add_all(std::move(own));
  } catch (const Error& error) {
    fail(path, std::string("plugin \"") + printable(info->name ? info->name : "") +
                   "\": " + error.what());
  }
}

namespace {

// Loads `plugin` into `registry` unless `loaded` holds it already.
void load_once(const std::filesystem::path& plugin, ShaderRegistry& registry,
               std::set<std::filesystem::path>& loaded) {
  std::error_code error;
  const std::filesystem::path canonical = std::filesystem::weakly_canonical(plugin, error);
  if (loaded.insert(error ? plugin : canonical).second) load_plugin(plugin, registry);
}

}  // namespace

ShaderRegistry registry_with_plugins(std::span<const std::filesystem::path> plugins) {
  ShaderRegistry registry = ShaderRegistry::with_built_ins();
  std::set<std::filesystem::path> loaded;
  for (const std::filesystem::path& plugin : plugins) load_once(plugin, registry, loaded);
  return registry;
}

ShaderRegistry scene_registry(const Scene& scene,
                              std::span<const std::filesystem::path> extra_plugins) {
  ShaderRegistry registry = ShaderRegistry::with_built_ins();
  std::set<std::filesystem::path> loaded;
  for (const std::filesystem::path& plugin : extra_plugins) load_once(plugin, registry, loaded);
  for (size_t i = 0; i < scene.plugins.size(); ++i) {
    try {
      load_once(scene.plugins[i], registry, loaded);
    } catch (const Error& error) {
      throw Error(scene.source + ": plugins[" + std::to_string(i) + "]: " + error.what());
    }
  }
  return registry;
}

}  // namespace shadelab::scene
