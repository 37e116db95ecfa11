// The built-in shaders, each with its registry name and what it needs besides its type,
// listed once: the scene's ShaderRegistry makes each one's kernel.
#pragma once

#include <array>
#include <string>

#include "shadelab/api.h"
#include "shadelab/core/state.h"
#include "shadelab/core/types.h"
#include "shadelab/shaders/debug_views.h"
#include "shadelab/shaders/diffuse.h"
#include "shadelab/shaders/gooch.h"
#include "shadelab/shaders/multisample_views.h"
#include "shadelab/shaders/phong.h"

SHADELAB_API_BEGIN

namespace shadelab::scene {

// What a shader needs besides its type.
struct ProgramTraits {
  bool corner_barycentrics = false;
  bool additive_blending = false;  // and no depth test: every fragment counts
};

// The lighting models; each has the variants add_lighting_model lists.
inline constexpr std::array<const char*, 3> kLightingModels{"diffuse", "phong", "gooch"};

namespace detail {

// MODEL.per-vertex[.two-sided][.flat] and MODEL.per-fragment[.two-sided].
template <template <shaders::Sides, Qualifier> class PerVertex,
          template <shaders::Sides> class PerFragment, class Add>
void add_lighting_model(Add& add, const std::string& model) {
  using shaders::Sides;
  add.template operator()<PerVertex<Sides::One, Qualifier::Smooth>>(model + ".per-vertex", {});
  add.template operator()<PerVertex<Sides::One, Qualifier::Flat>>(model + ".per-vertex.flat", {});
  add.template operator()<PerVertex<Sides::Two, Qualifier::Smooth>>(model + ".per-vertex.two-sided",
                                                                    {});
  add.template operator()<PerVertex<Sides::Two, Qualifier::Flat>>(
      model + ".per-vertex.two-sided.flat", {});
  add.template operator()<PerFragment<Sides::One>>(model + ".per-fragment", {});
  add.template operator()<PerFragment<Sides::Two>>(model + ".per-fragment.two-sided", {});
}

}  // namespace detail

// Calls add.template operator()<S>(name, traits) for every built-in shader S. Adding a
// shader to shaders_cpp/ means adding its line here.
template <class Add>
void for_each_built_in_shader(Add&& add) {
  detail::add_lighting_model<shaders::DiffusePerVertexShader, shaders::DiffusePerFragmentShader>(
      add, "diffuse");
  detail::add_lighting_model<shaders::PhongPerVertexShader, shaders::PhongPerFragmentShader>(
      add, "phong");
  detail::add_lighting_model<shaders::GoochPerVertexShader, shaders::GoochPerFragmentShader>(
      add, "gooch");
  add.template operator()<shaders::NormalColorShader>("normal", {});
  add.template operator()<shaders::PositionAsNormalShader>("position-as-normal", {});
  add.template operator()<shaders::BarycentricShader<Qualifier::Smooth>>(
      "barycentric", {.corner_barycentrics = true});
  add.template operator()<shaders::BarycentricShader<Qualifier::NoPerspective>>(
      "screen-barycentric", {.corner_barycentrics = true});
  add.template operator()<shaders::PrimitiveIdShader>("primitive-id", {});
  add.template operator()<shaders::DepthShader>("depth", {});
  add.template operator()<shaders::InverseWShader>("inverse-w", {});
  add.template operator()<shaders::ProvokingVertexShader>("provoking-vertex", {});
  add.template operator()<shaders::OverdrawShader>("overdraw", {.additive_blending = true});
  add.template operator()<shaders::BarycentricSqrtShader>("barycentric-sqrt",
                                                          {.corner_barycentrics = true});
  add.template operator()<shaders::CheckerboardShader>("checkerboard", {});
  add.template operator()<shaders::CheckerboardSupersampledShader>("checkerboard-supersampled", {});
}

// The draw state a shader's traits ask for: the overdraw counter adds every fragment, so
// it blends additively with the depth test off.
inline void apply_traits(const ProgramTraits& traits, PipelineState& state) {
  if (!traits.additive_blending) return;
  state.depth.test = false;
  state.blend.enabled = true;
  state.blend.src_rgb = state.blend.dst_rgb = BlendFactor::One;
  state.blend.src_alpha = state.blend.dst_alpha = BlendFactor::One;
}

}  // namespace shadelab::scene

SHADELAB_API_END
