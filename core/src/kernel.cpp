#include "shadelab/core/kernel.h"

namespace shadelab {

namespace {

std::string varying_problem(uint32_t index, const Varying& varying) {
  const std::string which = "varying " + std::to_string(index);
  if (!varying.name) return which + " has no name";
  if (uint32_t(varying.qualifier) > uint32_t(Qualifier::NoPerspectiveSample))
    return which + " (" + printable(varying.name) + ") has qualifier " +
           std::to_string(uint32_t(varying.qualifier)) + ", which is none of GLSL's";
  if (varying.components < 1 || varying.components > 4)
    return which + " (" + printable(varying.name) + ") has " + std::to_string(varying.components) +
           " components; a varying has 1 to 4";
  return {};
}

}  // namespace

std::optional<std::string> kernel_problem(const ShaderKernel& kernel) {
  if (kernel.abi_version != kKernelAbiVersion)
    return "the shader's kernel is of ABI " + std::to_string(kernel.abi_version) +
           "; this library draws ABI " + std::to_string(kKernelAbiVersion);
  if (!kernel.shade_vertices || !kernel.shade_fragments)
    return "the shader's kernel has no vertex or no fragment entry point";
  if (kernel.varying_count > 0 && !kernel.varyings)
    return "the shader's kernel declares " + std::to_string(kernel.varying_count) +
           " varyings but lists none";
  // Each varying has a component at least: more varyings than components is refused
  // before their list is read.
  if (kernel.varying_count > kMaxVaryingComponents)
    return "the shader declares " + std::to_string(kernel.varying_count) + " varyings; at most " +
           std::to_string(kMaxVaryingComponents) + " components (GL_MAX_VERTEX_OUTPUT_COMPONENTS)";
  uint32_t components = 0;
  for (uint32_t i = 0; i < kernel.varying_count; ++i) {
    if (std::string problem = varying_problem(i, kernel.varyings[i]); !problem.empty())
      return problem;
    components += kernel.varyings[i].components;
  }
  if (components > kMaxVaryingComponents)
    return "the shader's varyings hold " + std::to_string(components) + " components; at most " +
           std::to_string(kMaxVaryingComponents) + " (GL_MAX_VERTEX_OUTPUT_COMPONENTS)";
  if (components != kernel.components)
    return "the shader's varyings hold " + std::to_string(components) +
           " components but its kernel says " + std::to_string(kernel.components);
  if (kernel.color_outputs < 1 || kernel.color_outputs > kMaxColorAttachments)
    return "the shader has " + std::to_string(kernel.color_outputs) + " colour outputs; 1 to " +
           std::to_string(kMaxColorAttachments) + " are supported";
  return std::nullopt;
}

}  // namespace shadelab
