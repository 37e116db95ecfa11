// The known deviations of shadelab from llvmpipe (expectations.txt), as Mesa's CI keeps its
// lists of expected failures: one line per deviation,
//   case | row | kind | why
// A row's deviation of a kind must be listed, and a listed one must still be there: a row
// that now matches is reported as a stale line, which fails as an unexpected pass does in
// Mesa's CI. The rows' own rules (comparison.h) hold whether a row is listed or not.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "comparison.h"

namespace shadelab::conformance {

// The suite's cases, one test file each.
enum class Case { Coverage, ProvokingVertex, Interpolation, Facing, Clipping, ViewportExit };

std::string_view case_name(Case c);
std::string_view kind_name(DeviationKind kind);

struct Expectation {
  Case test_case;
  std::string row;
  DeviationKind kind;
  std::string why;
  int line;  // in the file, for the messages
};

// Reads and checks the file: four fields per line, a known case and kind, no line twice;
// '#' starts a comment line. Returns nothing, with `error` set, when it is malformed.
std::optional<std::vector<Expectation>> read_expectations(const std::string& path,
                                                          std::string& error);

// Whether `row` is the scene's own row or one of its checks ("scene: check").
bool row_of_scene(const std::string& row, const std::string& scene);

}  // namespace shadelab::conformance
