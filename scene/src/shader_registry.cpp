// The built-in shaders by name: every model in each of its variants, and the debugging
// views. Adding a shader to shaders_cpp/ means adding its line here.
#include "shadelab/scene/shader_registry.h"

#include "shadelab/pipeline/types.h"
#include "shadelab/shaders/debug_views.h"
#include "shadelab/shaders/diffuse.h"
#include "shadelab/shaders/gooch.h"
#include "shadelab/shaders/phong.h"

namespace shadelab::scene {
namespace {

using shaders::Sides;

template <class S>
void add(ShaderRegistry& registry, std::string name, ProgramTraits traits = {}) {
  registry.add(std::make_unique<ShaderProgramFor<S>>(std::move(name), traits));
}

// MODEL.per-vertex[.two-sided][.flat] and MODEL.per-fragment[.two-sided].
template <template <Sides, Qualifier> class PerVertex, template <Sides> class PerFragment>
void add_model(ShaderRegistry& registry, const std::string& model) {
  add<PerVertex<Sides::One, Qualifier::Smooth>>(registry, model + ".per-vertex");
  add<PerVertex<Sides::One, Qualifier::Flat>>(registry, model + ".per-vertex.flat");
  add<PerVertex<Sides::Two, Qualifier::Smooth>>(registry, model + ".per-vertex.two-sided");
  add<PerVertex<Sides::Two, Qualifier::Flat>>(registry, model + ".per-vertex.two-sided.flat");
  add<PerFragment<Sides::One>>(registry, model + ".per-fragment");
  add<PerFragment<Sides::Two>>(registry, model + ".per-fragment.two-sided");
}

constexpr std::array<const char*, 3> kModels{"diffuse", "phong", "gooch"};

ShaderRegistry make_built_in() {
  ShaderRegistry registry;
  add_model<shaders::DiffusePerVertexShader, shaders::DiffusePerFragmentShader>(registry,
                                                                                "diffuse");
  add_model<shaders::PhongPerVertexShader, shaders::PhongPerFragmentShader>(registry, "phong");
  add_model<shaders::GoochPerVertexShader, shaders::GoochPerFragmentShader>(registry, "gooch");
  add<shaders::NormalColorShader>(registry, "normal");
  add<shaders::PositionAsNormalShader>(registry, "position-as-normal");
  add<shaders::BarycentricShader<Qualifier::Smooth>>(registry, "barycentric",
                                                     {.corner_barycentrics = true});
  add<shaders::BarycentricShader<Qualifier::NoPerspective>>(registry, "screen-barycentric",
                                                            {.corner_barycentrics = true});
  add<shaders::PrimitiveIdShader>(registry, "primitive-id");
  add<shaders::DepthShader>(registry, "depth");
  add<shaders::OverdrawShader>(registry, "overdraw", {.additive_blending = true});
  return registry;
}

}  // namespace

const ShaderRegistry& ShaderRegistry::built_in() {
  static const ShaderRegistry registry = make_built_in();
  return registry;
}

void ShaderRegistry::add(std::unique_ptr<ShaderProgram> program) {
  const std::string name = program->name();
  if (!programs_.emplace(name, std::move(program)).second)
    throw Error("shader \"" + name + "\" is already registered");
}

const ShaderProgram* ShaderRegistry::find(std::string_view name) const {
  const auto found = programs_.find(name);
  return found == programs_.end() ? nullptr : found->second.get();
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
  const bool model = std::find(kModels.begin(), kModels.end(), shader.name) != kModels.end();
  if (shader.evaluation)
    name += *shader.evaluation == Evaluation::PerVertex ? ".per-vertex" : ".per-fragment";
  else if (model)
    name += shader.flat ? ".per-vertex" : ".per-fragment";
  if (shader.two_sided) name += ".two-sided";
  if (shader.flat) name += ".flat";
  return name;
}

}  // namespace shadelab::scene
