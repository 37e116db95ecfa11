// The ray cast for the diffuse model's variants (built_in_ray_casts.h says why it is here).
#include "built_in_ray_casts.h"

#define SHADELAB_DEFINE_BUILT_IN_RAY_CAST(...) template SHADELAB_BUILT_IN_RAY_CAST(__VA_ARGS__)

namespace shadelab::crosscheck {

SHADELAB_FOR_EACH_LIGHTING_VARIANT(SHADELAB_DEFINE_BUILT_IN_RAY_CAST,
                                   shaders::DiffusePerVertexShader,
                                   shaders::DiffusePerFragmentShader);

}  // namespace shadelab::crosscheck
