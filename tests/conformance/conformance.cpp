#include "conformance.h"

#include <cctype>
#include <cstdlib>
#include <sstream>

namespace shadelab::conformance {

std::string no_llvmpipe_reason(const std::string& error) {
  return "no llvmpipe OpenGL 4.5 core context through EGL (" + error +
         "); the llvmpipe conformance suite needs Mesa's EGL and llvmpipe "
         "(libegl-mesa0, libgl1-mesa-dri: tools/setup.sh installs them)";
}

bool llvmpipe_required() {
  const char* required = std::getenv("SHADELAB_REQUIRE_LLVMPIPE");
  return required && std::string(required) == "1";
}

void Conformance::SetUp() {
  std::string error;
  if (!gl_.init(error)) {
    if (llvmpipe_required()) GTEST_FAIL() << no_llvmpipe_reason(error);
    GTEST_SKIP() << no_llvmpipe_reason(error);
  }
  std::optional<std::vector<Expectation>> expectations =
      read_expectations(SHADELAB_CONFORMANCE_EXPECTATIONS, error);
  if (!expectations) GTEST_FAIL() << error;
  expectations_ = std::move(*expectations);
}

Rendered Conformance::render_both(const Scene& scene) {
  std::string error;
  Rendered r{gl_.render(scene, error), render_shadelab(scene)};
  if (!error.empty()) ADD_FAILURE() << scene.name << ": " << error << " (" << gl_.renderer() << ")";
  return r;
}

namespace {

std::string describe(const Row& row) {
  std::ostringstream s;
  s << "  " << row.compared << " compared; " << row.measure;
  for (const std::string& d : row.details) s << "\n  " << d;
  return s.str();
}

}  // namespace

void Conformance::check_rows(const std::string& scene, const std::vector<Row>& rows) {
  const std::string file = SHADELAB_CONFORMANCE_EXPECTATIONS;
  std::vector<bool> matched(expectations_.size(), false);
  for (const Row& row : rows) {
    const std::string name = std::string(case_name(case_)) + " | " + row.name;
    for (const std::string& rule : row.violations)
      ADD_FAILURE() << name << ": " << rule << "\n" << describe(row);
    for (const auto& [kind, count] : row.deviations) {
      bool listed = false;
      for (size_t i = 0; i < expectations_.size(); ++i) {
        const Expectation& e = expectations_[i];
        if (e.test_case == case_ && e.row == row.name && e.kind == kind) {
          listed = true;
          matched[i] = true;
        }
      }
      if (!listed)
        ADD_FAILURE() << name << ": " << count << " differences of kind " << kind_name(kind)
                      << " that " << file << " does not list; if they are known, add\n  " << name
                      << " | " << kind_name(kind) << " | WHY\n"
                      << describe(row);
    }
    for (size_t i = 0; i < expectations_.size(); ++i) {
      const Expectation& e = expectations_[i];
      if (e.test_case == case_ && e.row == row.name && !matched[i])
        ADD_FAILURE() << file << ":" << e.line << ": stale expectation: " << name
                      << " no longer deviates (" << kind_name(e.kind) << ": " << e.why
                      << "); remove the line\n"
                      << describe(row);
      if (e.test_case == case_ && e.row == row.name) matched[i] = true;
    }
  }
  for (size_t i = 0; i < expectations_.size(); ++i) {
    const Expectation& e = expectations_[i];
    if (e.test_case == case_ && row_of_scene(e.row, scene) && !matched[i])
      ADD_FAILURE() << file << ":" << e.line << ": '" << e.row << "' is no row of scene '" << scene
                    << "'";
  }
}

void Conformance::expect_lines_name_scenes(const std::vector<std::string>& scenes) {
  for (const Expectation& e : expectations_) {
    if (e.test_case != case_) continue;
    bool found = false;
    for (const std::string& scene : scenes) found = found || row_of_scene(e.row, scene);
    if (!found)
      ADD_FAILURE() << SHADELAB_CONFORMANCE_EXPECTATIONS << ":" << e.line << ": '" << e.row
                    << "' names no scene of case " << case_name(case_);
  }
}

std::string test_name(const std::string& scene) {
  std::string name;
  for (const char c : scene) {
    if (std::isalnum(static_cast<unsigned char>(c)))
      name += c;
    else if (!name.empty() && name.back() != '_')
      name += '_';
  }
  while (!name.empty() && name.back() == '_') name.pop_back();
  return name;
}

}  // namespace shadelab::conformance
