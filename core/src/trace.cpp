#include "shadelab/core/trace.h"

#include <bit>
#include <cmath>
#include <limits>

namespace shadelab {

const char* to_string(DepthTestResult result) {
  switch (result) {
    case DepthTestResult::NotTested:
      return "not tested";
    case DepthTestResult::Passed:
      return "passed";
    case DepthTestResult::FailedEarly:
      return "failed (early)";
    case DepthTestResult::FailedLate:
      return "failed (late)";
  }
  return "unknown";
}

const char* to_string(InterpolationSite site) {
  switch (site) {
    case InterpolationSite::Centre:
      return "centre";
    case InterpolationSite::Centroid:
      return "centroid";
    case InterpolationSite::Sample:
      return "sample";
    case InterpolationSite::None:
      return "none (flat)";
  }
  return "unknown";
}

std::vector<std::string> varying_component_names(std::span<const Varying> varyings) {
  std::vector<std::string> names;
  for (const Varying& varying : varyings)
    for (uint32_t c = 0; c < varying.components; ++c)
      names.push_back(std::string(varying.name) +
                      (varying.components > 1 ? std::string(".") + "xyzw"[c] : ""));
  return names;
}

int64_t ulp_distance(float a, float b) {
  if (std::isnan(a) || std::isnan(b)) return std::numeric_limits<int64_t>::max();
  // Floats ordered as integers: negative ones mirrored below zero, so +0 and -0 coincide.
  auto ordered = [](float value) {
    const int32_t bits = std::bit_cast<int32_t>(value);
    return bits < 0 ? -int64_t(bits & 0x7FFFFFFF) : int64_t(bits);
  };
  const int64_t distance = ordered(a) - ordered(b);
  return distance < 0 ? -distance : distance;
}

int provoking_setup_vertex(const FragmentTrace& fragment) {
  for (int v = 0; v < 3; ++v)
    if (fragment.setup_vertex[v] == int(fragment.provoking)) return v;
  // Clipped away: every vertex the clipper made carries the provoking value.
  for (int v = 0; v < 3; ++v)
    if (fragment.setup_vertex[v] < 0) return v;
  return 0;
}

namespace {

// Screen-space and perspective barycentrics from exact edge values, in double.
void barycentrics(const FragmentTrace& fragment, const std::array<int64_t, 3>& edge,
                  std::array<double, 3>& screen, std::array<double, 3>& perspective) {
  const double area = double(fragment.twice_area);
  double perspective_sum = 0;
  for (int i = 0; i < 3; ++i) {
    // The edge values and twice the area are exact integers below 2^61; the ratio is
    // rounded once, to double.
    screen[i] = double(edge[i]) / area;
    perspective[i] = screen[i] * double(fragment.inv_w[i]);
    perspective_sum += perspective[i];
  }
  for (double& value : perspective) value /= perspective_sum;
}

}  // namespace

ExactReference exact_reference(const FragmentTrace& fragment) {
  ExactReference reference;
  reference.numerator = fragment.edge;
  reference.denominator = fragment.twice_area;
  barycentrics(fragment, fragment.edge, reference.screen_barycentric,
               reference.perspective_barycentric);
  for (int i = 0; i < 3; ++i)
    reference.depth += reference.screen_barycentric[i] * double(fragment.window_z[i]);
  // Where centroid components are interpolated: the centre unless a sample was chosen;
  // and the shaded sample, shaded per sample.
  std::array<double, 3> centroid_screen = reference.screen_barycentric;
  std::array<double, 3> centroid_perspective = reference.perspective_barycentric;
  if (fragment.centroid_sample >= 0)
    barycentrics(fragment, fragment.samples.at(size_t(fragment.centroid_sample)).edge,
                 centroid_screen, centroid_perspective);
  std::array<double, 3> sample_screen = reference.screen_barycentric;
  std::array<double, 3> sample_perspective = reference.perspective_barycentric;
  if (fragment.sample_id >= 0)
    barycentrics(fragment, fragment.samples.at(size_t(fragment.sample_id)).edge, sample_screen,
                 sample_perspective);

  const size_t components = fragment.qualifier.size();
  for (size_t c = 0; c < components; ++c) {
    const Qualifier qualifier = fragment.qualifier[c];
    const InterpolationSite site = c < fragment.site.size() ? fragment.site[c]
                                   : is_centroid(qualifier) ? InterpolationSite::Centroid
                                                            : InterpolationSite::Centre;
    const bool centroid = site == InterpolationSite::Centroid;
    const bool sample = site == InterpolationSite::Sample;
    const std::array<double, 3>& screen = centroid ? centroid_screen
                                          : sample ? sample_screen
                                                   : reference.screen_barycentric;
    const std::array<double, 3>& perspective = centroid ? centroid_perspective
                                               : sample ? sample_perspective
                                                        : reference.perspective_barycentric;
    double value = 0;
    if (qualifier == Qualifier::Flat) {
      value = fragment.vertex_varyings[provoking_setup_vertex(fragment) * components + c];
    } else {
      const std::array<double, 3>& weights = is_noperspective(qualifier) ? screen : perspective;
      for (int i = 0; i < 3; ++i)
        value += weights[i] * fragment.vertex_varyings[i * components + c];
    }
    reference.varyings.push_back(value);
    if (c < fragment.varyings.size()) {
      reference.error.push_back(std::abs(double(fragment.varyings[c]) - value));
      reference.error_ulps.push_back(ulp_distance(fragment.varyings[c], float(value)));
    }
  }
  return reference;
}

}  // namespace shadelab
