// The pipeline for the diffuse model's variants (built_in_draws.h says why it is compiled here).
#include "shadelab/scene/built_in_draws.h"

#define SHADELAB_DEFINE_BUILT_IN_DRAW(...) template SHADELAB_BUILT_IN_DRAW(__VA_ARGS__)

namespace shadelab {

SHADELAB_FOR_EACH_LIGHTING_VARIANT(SHADELAB_DEFINE_BUILT_IN_DRAW, shaders::DiffusePerVertexShader,
                                   shaders::DiffusePerFragmentShader);

}  // namespace shadelab
