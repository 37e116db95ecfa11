// Shaders by name: the run-time boundary between a scene file, which names a shader, and
// the pipeline, which draws a shader's kernel (core/kernel.h). A ShaderProgram is a
// name, a kernel and what the shader needs besides; the built-in shaders' kernels are
// compiled into this library, a plugin's into the plugin.
#pragma once

#include <map>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "shadelab/api.h"
#include "shadelab/core/kernel.h"
#include "shadelab/pipeline/renderer.h"
#include "shadelab/scene/built_in_shaders.h"
#include "shadelab/scene/scene.h"
#include "shadelab/shaders/lighting.h"

SHADELAB_API_BEGIN

namespace shadelab::scene {

// A shader a scene can name. Its kernel reads shaders::ShadingUniforms, which a scene fills
// for every object; the kernel outlives the program (a built-in's is static, a plugin's
// lives in the plugin, which stays loaded).
class ShaderProgram {
 public:
  // Throws shadelab::Error naming the shader when the kernel cannot be drawn (kernel_problem)
  // or reads uniforms of another size than ShadingUniforms.
  ShaderProgram(std::string name, const ShaderKernel& kernel, ProgramTraits traits = {});
  // The program keeps a pointer to the kernel: a temporary one would dangle.
  ShaderProgram(std::string name, const ShaderKernel&& kernel, ProgramTraits traits = {}) = delete;

  const std::string& name() const { return name_; }
  const ShaderKernel& kernel() const { return *kernel_; }
  // The shader's declared varyings (overrides in scene files name them).
  std::span<const Varying> varyings() const { return kernel_->varying_list(); }
  // The shader reads attribute 2, per-corner barycentrics: meshes are drawn unwelded.
  bool needs_corner_barycentrics() const { return traits_.corner_barycentrics; }
  // Draw state the shader needs: the overdraw counter adds every fragment, so it blends
  // additively with the depth test off.
  void adjust_state(PipelineState& state) const { apply_traits(traits_, state); }
  // `trace`: record the fragments on trace->request's pixels (core/trace.h), or null.
  DrawStatistics draw(Renderer& renderer, Framebuffer& framebuffer, const PipelineState& state,
                      const DrawInput& input, const shaders::ShadingUniforms& uniforms,
                      DrawTrace* trace) const {
    return renderer.draw(framebuffer, state, input, *kernel_, UniformBlock::of(uniforms), trace);
  }

 private:
  std::string name_;
  const ShaderKernel* kernel_;
  ProgramTraits traits_;
};

class ShaderRegistry {
 public:
  // Every shader in shaders_cpp/ under its registry name.
  static const ShaderRegistry& built_in();

  // A new registry holding every built-in shader, for a program that adds its own (or a
  // plugin's) to them.
  static ShaderRegistry with_built_ins();

  // Throws shadelab::Error when the name is taken.
  void add(ShaderProgram program);
  // Moves every program of `other` here; throws shadelab::Error naming the first name
  // both hold, before moving any.
  void add_all(ShaderRegistry&& other);
  const ShaderProgram* find(std::string_view name) const;
  // Throws shadelab::Error naming the shader and listing the known ones.
  const ShaderProgram& get(std::string_view name) const;
  std::vector<std::string> names() const;

 private:
  // Node-based: a program's address stays valid while the registry lives.
  std::map<std::string, ShaderProgram, std::less<>> programs_;
};

// The registry name a scene's shader selection stands for: the lighting models are
// "MODEL.per-vertex" or "MODEL.per-fragment" (the default), then ".two-sided" and, for
// per-vertex evaluation, ".flat" (flat implies per-vertex); other names are used as they
// are, with ".two-sided" or ".flat" appended when asked for.
std::string registry_name(const ShaderSpec& shader);

}  // namespace shadelab::scene

SHADELAB_API_END
