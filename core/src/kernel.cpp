#include "shadelab/core/kernel.h"

namespace shadelab {

void check_kernel(const ShaderKernel& kernel, const std::string& what) {
  const auto fail = [&](const std::string& problem) { throw Error(what + ": " + problem); };
  if (kernel.abi_version != kKernelAbiVersion)
    fail("the shader's kernel is of ABI " + std::to_string(kernel.abi_version) +
         "; this library draws ABI " + std::to_string(kKernelAbiVersion));
  if (!kernel.shade_vertices || !kernel.shade_fragments)
    fail("the shader's kernel has no vertex or no fragment entry point");
  if (kernel.varying_count > 0 && !kernel.varyings)
    fail("the shader's kernel declares " + std::to_string(kernel.varying_count) +
         " varyings but lists none");
  uint32_t components = 0;
  for (uint32_t i = 0; i < kernel.varying_count; ++i) {
    const Varying& varying = kernel.varyings[i];
    if (varying.components < 1 || varying.components > 4)
      fail("varying " + std::to_string(i) + " (" + printable(varying.name ? varying.name : "") +
           ") has " + std::to_string(varying.components) + " components; a varying has 1 to 4");
    components += varying.components;
  }
  if (components != kernel.components)
    fail("the shader's varyings hold " + std::to_string(components) +
         " components but its kernel says " + std::to_string(kernel.components));
  if (components > kMaxVaryingComponents)
    fail("the shader's varyings hold " + std::to_string(components) + " components; at most " +
         std::to_string(kMaxVaryingComponents) + " (GL_MAX_VERTEX_OUTPUT_COMPONENTS)");
  if (kernel.color_outputs < 1 || kernel.color_outputs > kMaxColorAttachments)
    fail("the shader has " + std::to_string(kernel.color_outputs) + " colour outputs; 1 to " +
         std::to_string(kMaxColorAttachments) + " are supported");
}

}  // namespace shadelab
