#include "shadelab/pipeline/fragment_stage.h"

#include <algorithm>

namespace shadelab {

// A blend factor as four weights: GL applies the RGB factor's first three to R, G, B and
// the alpha factor's fourth to A.
static glm::vec4 blend_factor(BlendFactor factor, const glm::vec4& source,
                              const glm::vec4& destination) {
  switch (factor) {
    case BlendFactor::Zero:
      return glm::vec4(0.0f);
    case BlendFactor::One:
      return glm::vec4(1.0f);
    case BlendFactor::SrcColor:
      return source;
    case BlendFactor::OneMinusSrcColor:
      return glm::vec4(1.0f) - source;
    case BlendFactor::DstColor:
      return destination;
    case BlendFactor::OneMinusDstColor:
      return glm::vec4(1.0f) - destination;
    case BlendFactor::SrcAlpha:
      return glm::vec4(source.a);
    case BlendFactor::OneMinusSrcAlpha:
      return glm::vec4(1.0f - source.a);
    case BlendFactor::DstAlpha:
      return glm::vec4(destination.a);
    case BlendFactor::OneMinusDstAlpha:
      return glm::vec4(1.0f - destination.a);
  }
  return glm::vec4(0.0f);
}

static float blend_equation(BlendEquation equation, float source, float source_factor,
                            float destination, float destination_factor) {
  switch (equation) {
    case BlendEquation::Add:
      return source * source_factor + destination * destination_factor;
    case BlendEquation::Subtract:
      return source * source_factor - destination * destination_factor;
    case BlendEquation::ReverseSubtract:
      return destination * destination_factor - source * source_factor;
    case BlendEquation::Min:
      return std::min(source, destination);  // factors unused, as in GL
    case BlendEquation::Max:
      return std::max(source, destination);
  }
  return source;
}

glm::vec4 blend_colors(const BlendState& blend, const glm::vec4& source,
                       const glm::vec4& destination) {
  const glm::vec4 src_rgb = blend_factor(blend.src_rgb, source, destination);
  const glm::vec4 dst_rgb = blend_factor(blend.dst_rgb, source, destination);
  const float src_alpha = blend_factor(blend.src_alpha, source, destination).a;
  const float dst_alpha = blend_factor(blend.dst_alpha, source, destination).a;
  glm::vec4 result;
  for (int c = 0; c < 3; ++c)
    result[c] =
        blend_equation(blend.equation_rgb, source[c], src_rgb[c], destination[c], dst_rgb[c]);
  result.a = blend_equation(blend.equation_alpha, source.a, src_alpha, destination.a, dst_alpha);
  return result;
}

void split_raster_time(const FragmentCounters& fragments, uint64_t pass_cycles, uint32_t threads,
                       DrawStatistics& stats) {
  const uint64_t total = stats.raster_and_fragment_ns;
  stats.rasterization_ns = total;
  stats.fragment_shading_ns = stats.output_ns = stats.raster_idle_ns = 0;
  if (fragments.tile_cycles == 0) return;
  const double tiles = double(fragments.tile_cycles);
  const double capacity = double(threads) * double(pass_cycles);
  // A pass timed as shorter than its tiles (a coarse clock) counts as all busy.
  const double busy = capacity > tiles ? tiles / capacity : 1.0;
  const uint64_t working = uint64_t(double(total) * busy);
  stats.raster_idle_ns = total - working;
  stats.rasterization_ns = working;
  if (fragments.timed_batches == 0) return;
  // The sampled batches stand for all of them.
  const double per_sample = double(fragments.batches) / double(fragments.timed_batches);
  const double shading = std::min(tiles, double(fragments.shading_cycles) * per_sample);
  const double output = std::min(tiles - shading, double(fragments.output_cycles) * per_sample);
  stats.fragment_shading_ns = uint64_t(double(working) * shading / tiles);
  stats.output_ns = uint64_t(double(working) * output / tiles);
  stats.rasterization_ns = working - stats.fragment_shading_ns - stats.output_ns;
}

}  // namespace shadelab
