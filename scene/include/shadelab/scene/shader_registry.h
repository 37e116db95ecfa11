// Shaders by name: the run-time boundary between a scene file, which names a shader, and
// the pipeline, which is instantiated per shader type at compile time. A ShaderProgram
// wraps one shader type behind a virtual draw(); the draw itself runs the fully
// templated pipeline, so a shader chosen by name is as fast as one named in code.
#pragma once

#include <map>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "shadelab/api.h"
#include "shadelab/pipeline/renderer.h"
#include "shadelab/scene/built_in_draws.h"
#include "shadelab/scene/built_in_shaders.h"
#include "shadelab/scene/scene.h"
#include "shadelab/shaders/lighting.h"

SHADELAB_API_BEGIN

namespace shadelab::scene {

class ShaderProgram {
 public:
  virtual ~ShaderProgram() = default;
  virtual const std::string& name() const = 0;
  // The shader's declared varyings (overrides in scene files name them).
  virtual std::span<const Varying> varyings() const = 0;
  // The shader reads attribute 2, per-corner barycentrics: meshes are drawn unwelded.
  virtual bool needs_corner_barycentrics() const = 0;
  // Draw state the shader needs: the overdraw counter adds every fragment, so it blends
  // additively with the depth test off.
  virtual void adjust_state(PipelineState& state) const = 0;
  // `trace`: record the fragments on trace->request's pixels (pipeline/trace.h), or null.
  virtual DrawStatistics draw(Renderer& renderer, Framebuffer& framebuffer,
                              const PipelineState& state, const DrawInput& input,
                              const shaders::ShadingUniforms& uniforms, DrawTrace* trace) const = 0;
};

template <Shader S>
requires std::same_as<typename S::Uniforms, shaders::ShadingUniforms>
class ShaderProgramFor final : public ShaderProgram {
 public:
  explicit ShaderProgramFor(std::string name, ProgramTraits traits = {})
      : name_(std::move(name)), traits_(traits) {}

  const std::string& name() const override { return name_; }
  std::span<const Varying> varyings() const override { return S::varyings; }
  bool needs_corner_barycentrics() const override { return traits_.corner_barycentrics; }
  void adjust_state(PipelineState& state) const override { apply_traits(traits_, state); }
  DrawStatistics draw(Renderer& renderer, Framebuffer& framebuffer, const PipelineState& state,
                      const DrawInput& input, const shaders::ShadingUniforms& uniforms,
                      DrawTrace* trace) const override {
    return renderer.draw<S>(framebuffer, state, input, uniforms, trace);
  }

 private:
  std::string name_;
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
  void add(std::unique_ptr<ShaderProgram> program);
  // Moves every program of `other` here; throws shadelab::Error naming the first name
  // both hold, before moving any.
  void add_all(ShaderRegistry&& other);
  const ShaderProgram* find(std::string_view name) const;
  // Throws shadelab::Error naming the shader and listing the known ones.
  const ShaderProgram& get(std::string_view name) const;
  std::vector<std::string> names() const;

 private:
  std::map<std::string, std::unique_ptr<ShaderProgram>, std::less<>> programs_;
};

// The registry name a scene's shader selection stands for: the lighting models are
// "MODEL.per-vertex" or "MODEL.per-fragment" (the default), then ".two-sided" and, for
// per-vertex evaluation, ".flat" (flat implies per-vertex); other names are used as they
// are, with ".two-sided" or ".flat" appended when asked for.
std::string registry_name(const ShaderSpec& shader);

}  // namespace shadelab::scene

SHADELAB_API_END
