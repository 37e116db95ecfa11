// The fixture every test of the llvmpipe conformance suite runs in: an llvmpipe context of
// its own (every test is skipped, with the reason, where none can be made), the expectations
// file, and the check of a scene's rows against both.
#pragma once

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "comparison.h"
#include "expectations.h"
#include "gl_render.h"
#include "scene.h"

namespace shadelab::conformance {

class Conformance : public ::testing::Test {
 protected:
  explicit Conformance(Case test_case) : case_(test_case) {}

  void SetUp() override;

  // The scene as llvmpipe and shadelab draw it.
  Rendered render_both(const Scene& scene);

  // Fails for each violated rule, each deviation expectations.txt does not list, each line
  // of the file for these rows that names a deviation no longer there, and each line for
  // this scene that names none of its rows.
  void check_rows(const std::string& scene, const std::vector<Row>& rows);

  // Fails for each line of this case's that names none of its scenes.
  void expect_lines_name_scenes(const std::vector<std::string>& scenes);

  // Differing pixels listed per row in a failure's message.
  size_t report_limit_ = 6;

 private:
  Case case_;
  GlRenderer gl_;
  std::vector<Expectation> expectations_;
};

// Why a test of the suite cannot run, from the error of making its llvmpipe context, and
// whether that fails it rather than skips it: where the test command has installed Mesa
// (SHADELAB_REQUIRE_LLVMPIPE=1), a missing context must not pass unseen.
std::string no_llvmpipe_reason(const std::string& error);
bool llvmpipe_required();

// A scene's name as a test's name: letters, digits and single underscores.
std::string test_name(const std::string& scene);

}  // namespace shadelab::conformance
