#include "expectations.h"

#include <array>
#include <fstream>
#include <utility>

namespace shadelab::conformance {
namespace {

constexpr std::array<std::pair<Case, std::string_view>, 6> kCases = {{
    {Case::Coverage, "coverage"},
    {Case::ProvokingVertex, "provoking_vertex"},
    {Case::Interpolation, "interpolation"},
    {Case::Facing, "facing"},
    {Case::Clipping, "clipping"},
    {Case::ViewportExit, "viewport_exit"},
}};

constexpr std::array<std::pair<DeviationKind, std::string_view>, 5> kKinds = {{
    {DeviationKind::GuardBand, "guard-band"},
    {DeviationKind::Coverage, "coverage"},
    {DeviationKind::SnappedInterpolation, "snapped-interpolation"},
    {DeviationKind::ClipperNan, "clipper-nan"},
    {DeviationKind::ExactConstant, "exact-constant"},
}};

std::string trim(std::string_view s) {
  const size_t begin = s.find_first_not_of(" \t");
  if (begin == std::string_view::npos) return {};
  return std::string(s.substr(begin, s.find_last_not_of(" \t\r") - begin + 1));
}

}  // namespace

std::string_view case_name(Case c) {
  for (const auto& [value, name] : kCases)
    if (value == c) return name;
  return "?";
}

std::string_view kind_name(DeviationKind kind) {
  for (const auto& [value, name] : kKinds)
    if (value == kind) return name;
  return "?";
}

std::optional<std::vector<Expectation>> read_expectations(const std::string& path,
                                                          std::string& error) {
  std::ifstream file(path);
  if (!file) {
    error = path + ": cannot be read";
    return std::nullopt;
  }
  std::vector<Expectation> expectations;
  std::string text;
  for (int line = 1; std::getline(file, text); ++line) {
    const std::string where = path + ":" + std::to_string(line) + ": ";
    if (trim(text).empty() || trim(text)[0] == '#') continue;
    std::vector<std::string> fields;
    for (size_t start = 0;;) {
      const size_t bar = text.find('|', start);
      fields.push_back(trim(std::string_view(text).substr(start, bar - start)));
      if (bar == std::string::npos) break;
      start = bar + 1;
    }
    if (fields.size() != 4 || fields[1].empty() || fields[3].empty()) {
      error = where + "expected 'case | row | kind | why', each field given";
      return std::nullopt;
    }
    Expectation e{Case::Coverage, fields[1], DeviationKind::Coverage, fields[3], line};
    bool known_case = false, known_kind = false;
    for (const auto& [value, name] : kCases)
      if (name == fields[0]) e.test_case = value, known_case = true;
    for (const auto& [value, name] : kKinds)
      if (name == fields[2]) e.kind = value, known_kind = true;
    if (!known_case || !known_kind) {
      error = where + "unknown " + (known_case ? "kind '" + fields[2] : "case '" + fields[0]) + "'";
      return std::nullopt;
    }
    for (const Expectation& other : expectations)
      if (other.test_case == e.test_case && other.row == e.row && other.kind == e.kind) {
        error = where + "the same deviation as line " + std::to_string(other.line);
        return std::nullopt;
      }
    expectations.push_back(std::move(e));
  }
  return expectations;
}

bool row_of_scene(const std::string& row, const std::string& scene) {
  return row == scene ||
         (row.size() > scene.size() + 2 && row.compare(0, scene.size(), scene) == 0 &&
          row.compare(scene.size(), 2, ": ") == 0);
}

}  // namespace shadelab::conformance
