#include "shadelab/core/types.h"

#include <cstdint>

namespace shadelab {

namespace {

// The length of the valid UTF-8 sequence starting text[i] (1 to 4), or 0 if none does:
// shortest form, no surrogates, at most U+10FFFF (RFC 3629).
size_t utf8_sequence_length(std::string_view text, size_t i) {
  const auto byte = [&](size_t k) { return static_cast<unsigned char>(text[k]); };
  const unsigned char lead = byte(i);
  size_t length = 0;
  uint32_t code = 0;
  if (lead >= 0xC2 && lead <= 0xDF) {
    length = 2;
    code = lead & 0x1F;
  } else if (lead >= 0xE0 && lead <= 0xEF) {
    length = 3;
    code = lead & 0x0F;
  } else if (lead >= 0xF0 && lead <= 0xF4) {
    length = 4;
    code = lead & 0x07;
  } else {
    return 0;
  }
  if (i + length > text.size()) return 0;
  for (size_t k = 1; k < length; ++k) {
    if ((byte(i + k) & 0xC0) != 0x80) return 0;
    code = code << 6 | (byte(i + k) & 0x3F);
  }
  const uint32_t smallest[] = {0, 0, 0x80, 0x800, 0x10000};
  if (code < smallest[length] || (code >= 0xD800 && code <= 0xDFFF) || code > 0x10FFFF) return 0;
  return length;
}

}  // namespace

std::string printable(std::string_view text, size_t max_bytes) {
  static constexpr char kHex[] = "0123456789ABCDEF";
  std::string out;
  size_t i = 0;
  for (; i < text.size() && i < max_bytes;) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if (c >= 0x20 && c < 0x7F) {
      out += char(c);
      ++i;
    } else if (const size_t length = c >= 0x80 ? utf8_sequence_length(text, i) : 0; length > 0) {
      out.append(text.substr(i, length));
      i += length;
    } else {
      out += {'\\', 'x', kHex[c >> 4], kHex[c & 15]};
      ++i;
    }
  }
  if (i < text.size()) out += "...";
  return out;
}

std::string to_string(Topology topology) {
  switch (topology) {
    case Topology::TriangleList:
      return "triangles";
    case Topology::TriangleStrip:
      return "triangle_strip";
    case Topology::TriangleFan:
      return "triangle_fan";
    case Topology::TrianglesAdjacency:
      return "triangles_adjacency";
    case Topology::TriangleStripAdjacency:
      return "triangle_strip_adjacency";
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
    case Qualifier::Centroid:
      return "centroid";
    case Qualifier::NoPerspectiveCentroid:
      return "noperspective centroid";
    case Qualifier::Sample:
      return "sample";
    case Qualifier::NoPerspectiveSample:
      return "noperspective sample";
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
