#include "shadelab/pipeline/types.h"

namespace shadelab {

std::string to_string(Topology topology) {
  switch (topology) {
    case Topology::TriangleList:
      return "triangles";
    case Topology::TriangleStrip:
      return "triangle_strip";
    case Topology::TriangleFan:
      return "triangle_fan";
  }
  return "unknown";
}

std::string to_string(ProvokingVertex provoking) {
  return provoking == ProvokingVertex::First ? "first" : "last";
}

std::string to_string(Qualifier qualifier) {
  switch (qualifier) {
    case Qualifier::Smooth:
      return "smooth";
    case Qualifier::NoPerspective:
      return "noperspective";
    case Qualifier::Flat:
      return "flat";
  }
  return "unknown";
}

std::string to_string(CompareFunc func) {
  switch (func) {
    case CompareFunc::Never:
      return "never";
    case CompareFunc::Less:
      return "less";
    case CompareFunc::Equal:
      return "equal";
    case CompareFunc::LessEqual:
      return "lequal";
    case CompareFunc::Greater:
      return "greater";
    case CompareFunc::NotEqual:
      return "notequal";
    case CompareFunc::GreaterEqual:
      return "gequal";
    case CompareFunc::Always:
      return "always";
  }
  return "unknown";
}

}  // namespace shadelab
