// RayCaster::draw<S> for every built-in shader S, compiled in four files
// (built_in_ray_casts_*.cpp) rather than in scene_crosscheck.cpp, which holds the ray-cast
// programs by name: together they were the longest compile of the library, and a build on
// few cores waited for that one file. Same lists as the raster draws (built_in_draws.h).
#pragma once

#include "shadelab/crosscheck/ray_cast.h"
#include "shadelab/scene/built_in_draws.h"

// The ray-cast draw of shader type `...`, named inside namespace shadelab::crosscheck.
#define SHADELAB_BUILT_IN_RAY_CAST(...)                                                        \
  RayCastStatistics RayCaster::draw<__VA_ARGS__>(                                              \
      RayCastTarget&, const PipelineState&, const DrawInput&, const shaders::ShadingUniforms&, \
      const RayCastDrawSettings&, DrawGeometry*)

#define SHADELAB_EXTERN_BUILT_IN_RAY_CAST(...) \
  extern template SHADELAB_BUILT_IN_RAY_CAST(__VA_ARGS__)

namespace shadelab::crosscheck {

SHADELAB_FOR_EACH_LIGHTING_VARIANT(SHADELAB_EXTERN_BUILT_IN_RAY_CAST,
                                   shaders::DiffusePerVertexShader,
                                   shaders::DiffusePerFragmentShader);
SHADELAB_FOR_EACH_LIGHTING_VARIANT(SHADELAB_EXTERN_BUILT_IN_RAY_CAST, shaders::PhongPerVertexShader,
                                   shaders::PhongPerFragmentShader);
SHADELAB_FOR_EACH_LIGHTING_VARIANT(SHADELAB_EXTERN_BUILT_IN_RAY_CAST, shaders::GoochPerVertexShader,
                                   shaders::GoochPerFragmentShader);
SHADELAB_FOR_EACH_DEBUG_VIEW(SHADELAB_EXTERN_BUILT_IN_RAY_CAST);

}  // namespace shadelab::crosscheck
