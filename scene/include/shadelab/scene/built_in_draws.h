// Renderer::draw<S> for every built-in shader S, compiled once, in the scene library
// (scene/src/built_in_draws_*.cpp), instead of in every file that draws a built-in shader:
// each instantiation is the whole pipeline for one shader type, and the 27 of them were the
// longest compiles of the build (the shader registry's file, and the shaders' tests drawing
// the same types again). Including this header makes a draw of a built-in shader call the
// library's copy, compiled with the same flags; it runs as fast as a local instantiation,
// since a draw is one call per frame and everything per fragment is inside it.
#pragma once

#include "shadelab/api.h"
#include "shadelab/pipeline/renderer.h"
#include "shadelab/shaders/debug_views.h"
#include "shadelab/shaders/diffuse.h"
#include "shadelab/shaders/gooch.h"
#include "shadelab/shaders/lighting.h"
#include "shadelab/shaders/phong.h"

// The draw of shader type `...` (a macro argument may hold the commas of a template's), named
// inside namespace shadelab.
#define SHADELAB_BUILT_IN_DRAW(...)                                                                \
  DrawStatistics Renderer::draw<__VA_ARGS__>(Framebuffer&, const PipelineState&, const DrawInput&, \
                                             const shaders::ShadingUniforms&, DrawTrace*)

// Calls X(S) for each variant of one lighting model that the registry holds
// (built_in_shaders.h, add_lighting_model).
#define SHADELAB_FOR_EACH_LIGHTING_VARIANT(X, PerVertex, PerFragment) \
  X(PerVertex<shaders::Sides::One, Qualifier::Smooth>);               \
  X(PerVertex<shaders::Sides::One, Qualifier::Flat>);                 \
  X(PerVertex<shaders::Sides::Two, Qualifier::Smooth>);               \
  X(PerVertex<shaders::Sides::Two, Qualifier::Flat>);                 \
  X(PerFragment<shaders::Sides::One>);                                \
  X(PerFragment<shaders::Sides::Two>)

// Calls X(S) for each debug-view shader (built_in_shaders.h, after the lighting models).
#define SHADELAB_FOR_EACH_DEBUG_VIEW(X)                    \
  X(shaders::NormalColorShader);                           \
  X(shaders::PositionAsNormalShader);                      \
  X(shaders::BarycentricShader<Qualifier::Smooth>);        \
  X(shaders::BarycentricShader<Qualifier::NoPerspective>); \
  X(shaders::PrimitiveIdShader);                           \
  X(shaders::DepthShader);                                 \
  X(shaders::InverseWShader);                              \
  X(shaders::ProvokingVertexShader);                       \
  X(shaders::OverdrawShader)

#define SHADELAB_EXTERN_BUILT_IN_DRAW(...) extern template SHADELAB_BUILT_IN_DRAW(__VA_ARGS__)

SHADELAB_API_BEGIN

namespace shadelab {

SHADELAB_FOR_EACH_LIGHTING_VARIANT(SHADELAB_EXTERN_BUILT_IN_DRAW, shaders::DiffusePerVertexShader,
                                   shaders::DiffusePerFragmentShader);
SHADELAB_FOR_EACH_LIGHTING_VARIANT(SHADELAB_EXTERN_BUILT_IN_DRAW, shaders::PhongPerVertexShader,
                                   shaders::PhongPerFragmentShader);
SHADELAB_FOR_EACH_LIGHTING_VARIANT(SHADELAB_EXTERN_BUILT_IN_DRAW, shaders::GoochPerVertexShader,
                                   shaders::GoochPerFragmentShader);
SHADELAB_FOR_EACH_DEBUG_VIEW(SHADELAB_EXTERN_BUILT_IN_DRAW);

}  // namespace shadelab

SHADELAB_API_END
