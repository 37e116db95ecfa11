// The built-in shaders by name (the list is built_in_shaders.h), and the registry's lookups.
#include "shadelab/scene/shader_registry.h"

#include <algorithm>

#include "shadelab/core/shader.h"
#include "shadelab/core/types.h"

namespace shadelab::scene {
namespace {

ShaderRegistry make_built_in() {
  ShaderRegistry registry;
  for_each_built_in_shader([&]<class S>(std::string name, ProgramTraits traits) {
    registry.add(ShaderProgram(std::move(name), shader_kernel<S>(), traits));
  });
  return registry;
}

}  // namespace

ShaderProgram::ShaderProgram(std::string name, const ShaderKernel& kernel, ProgramTraits traits)
    : name_(std::move(name)), kernel_(&kernel), traits_(traits) {
  if (const std::optional<std::string> problem = kernel_problem(kernel))
    throw Error("shader \"" + name_ + "\": " + *problem);
  if (kernel.uniforms_size != sizeof(shaders::ShadingUniforms))
    throw Error("shader \"" + name_ + "\" reads " + std::to_string(kernel.uniforms_size) +
                " bytes of uniforms; a scene's shaders read shaders::ShadingUniforms (" +
                std::to_string(sizeof(shaders::ShadingUniforms)) + " bytes)");
}

const ShaderRegistry& ShaderRegistry::built_in() {
  static const ShaderRegistry registry = make_built_in();
  return registry;
}

ShaderRegistry ShaderRegistry::with_built_ins() {
  return make_built_in();
}

void ShaderRegistry::add_all(ShaderRegistry&& other) {
  for (const auto& [name, program] : other.programs_)
    if (programs_.contains(name)) throw Error("shader \"" + name + "\" is already registered");
  programs_.merge(other.programs_);
}

void ShaderRegistry::add(ShaderProgram program) {
  const std::string name = program.name();
  if (!programs_.emplace(name, std::move(program)).second)
    throw Error("shader \"" + name + "\" is already registered");
}

const ShaderProgram* ShaderRegistry::find(std::string_view name) const {
  const auto found = programs_.find(name);
  return found == programs_.end() ? nullptr : &found->second;
}

const ShaderProgram& ShaderRegistry::get(std::string_view name) const {
  if (const ShaderProgram* program = find(name)) return *program;
  std::string known;
  for (const auto& [known_name, program] : programs_)
    known += (known.empty() ? "" : ", ") + known_name;
  throw Error("unknown shader \"" + std::string(name) + "\" (known: " + known + ")");
}

std::vector<std::string> ShaderRegistry::names() const {
  std::vector<std::string> names;
  for (const auto& [name, program] : programs_) names.push_back(name);
  return names;
}

std::string registry_name(const ShaderSpec& shader) {
  std::string name = shader.name;
  const bool model = std::find(kLightingModels.begin(), kLightingModels.end(), shader.name) !=
                     kLightingModels.end();
  if (shader.evaluation)
    name += *shader.evaluation == Evaluation::PerVertex ? ".per-vertex" : ".per-fragment";
  else if (model)
    name += shader.flat ? ".per-vertex" : ".per-fragment";
  if (shader.two_sided) name += ".two-sided";
  if (shader.flat) name += ".flat";
  return name;
}

}  // namespace shadelab::scene
