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

ExactReference exact_reference(const FragmentTrace& fragment) {
  ExactReference reference;
  reference.numerator = fragment.edge;
  reference.denominator = fragment.twice_area;
  const double area = double(fragment.twice_area);
  double perspective_sum = 0;
  for (int i = 0; i < 3; ++i) {
    // The edge values and twice the area are exact integers below 2^61; the ratio is
    // rounded once, to double.
    reference.screen_barycentric[i] = double(fragment.edge[i]) / area;
    reference.perspective_barycentric[i] =
        reference.screen_barycentric[i] * double(fragment.inv_w[i]);
    perspective_sum += reference.perspective_barycentric[i];
  }
  for (double& value : reference.perspective_barycentric) value /= perspective_sum;
  for (int i = 0; i < 3; ++i)
    reference.depth += reference.screen_barycentric[i] * double(fragment.window_z[i]);

  const size_t components = fragment.qualifier.size();
  for (size_t c = 0; c < components; ++c) {
    double value = 0;
    // A trace is of a single-sample draw, where centroid is the centre.
    switch (interpolation_of(fragment.qualifier[c])) {
      case Qualifier::Smooth:
        for (int i = 0; i < 3; ++i)
          value +=
              reference.perspective_barycentric[i] * fragment.vertex_varyings[i * components + c];
        break;
      case Qualifier::NoPerspective:
        for (int i = 0; i < 3; ++i)
          value += reference.screen_barycentric[i] * fragment.vertex_varyings[i * components + c];
        break;
      case Qualifier::Flat:
        value = fragment.vertex_varyings[provoking_setup_vertex(fragment) * components + c];
        break;
      case Qualifier::Centroid:
      case Qualifier::NoPerspectiveCentroid:
        break;  // interpolation_of() leaves neither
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
