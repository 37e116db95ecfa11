// The gallery's figures show what their captions say. Each test renders the figures'
// own scene files (scenes/gallery/) at a reduced resolution and checks a property of the
// images that follows from the shading model, not pixels blessed by eye.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "shadelab/pipeline/types.h"
#include "shadelab/scene/render.h"
#include "shadelab/scene/scene_file.h"

namespace shadelab::scene {
namespace {

const std::filesystem::path kGallery = SHADELAB_GALLERY_SCENES;

// Renders gallery scene `name` with `overrides`, on 2 threads.
RenderResult render(const std::string& name, std::vector<std::string> overrides = {}) {
  const Scene scene = load_scene(kGallery / (name + ".json"), overrides);
  Renderer renderer({.threads = 2});
  SceneMeshes meshes = build_meshes(scene);
  return render_scene(scene, renderer, meshes);
}

bool covered(const Framebuffer& fb, size_t p) {
  return fb.primitive_id_data()[p] != kNoPrimitive;
}

size_t covered_count(const Framebuffer& fb) {
  size_t count = 0;
  for (size_t p = 0; p < fb.pixel_count(); ++p) count += covered(fb, p);
  return count;
}

// The largest difference of any colour channel between two renders of the same size.
float max_difference(const Framebuffer& a, const Framebuffer& b) {
  float largest = 0.0f;
  for (size_t p = 0; p < a.pixel_count(); ++p)
    for (int c = 0; c < 3; ++c)
      largest = std::max(largest, std::abs(a.color_data()[p][c] - b.color_data()[p][c]));
  return largest;
}

size_t differing_pixels(const Framebuffer& a, const Framebuffer& b) {
  size_t count = 0;
  for (size_t p = 0; p < a.pixel_count(); ++p) count += a.color_data()[p] != b.color_data()[p];
  return count;
}

TEST(Gallery, EveryFigureRendersSomethingAndHasACaption) {
  size_t figures = 0;
  for (const auto& entry : std::filesystem::directory_iterator(kGallery)) {
    if (entry.path().extension() != ".json") continue;
    ++figures;
    const std::vector<std::string> small{"resolution=[96,96]"};
    const Scene scene = load_scene(entry.path(), small);
    EXPECT_FALSE(scene.caption.empty()) << entry.path();
    Renderer renderer({.threads = 2});
    SceneMeshes meshes = build_meshes(scene);
    const RenderResult result = render_scene(scene, renderer, meshes);
    // At least a tenth of the frame is covered: the camera frames the object.
    EXPECT_GT(covered_count(result.framebuffer), result.framebuffer.pixel_count() / 10)
        << entry.path();
  }
  EXPECT_GE(figures, 24u);
}

TEST(Gallery, AmbientOnlyIsUniformWhereCovered) {
  const RenderResult result = render("06-ambient-only", {"resolution=[128,128]"});
  const Framebuffer& fb = result.framebuffer;
  // La * Ka of the cookbook's torus: 0.4 * (0.9, 0.5, 0.3), in float as the shader has it.
  const glm::vec3 expected = glm::vec3(0.4f) * glm::vec3(0.9f, 0.5f, 0.3f);
  size_t checked = 0;
  for (size_t p = 0; p < fb.pixel_count(); ++p) {
    if (!covered(fb, p)) continue;
    ++checked;
    ASSERT_EQ(glm::vec3(fb.color_data()[p]), expected) << "pixel " << p;
  }
  EXPECT_GT(checked, 1000u);
}

TEST(Gallery, AmbientPlusDiffuseIsTheSumOfTheTwo) {
  const std::vector<std::string> small{"resolution=[128,128]"};
  const RenderResult ambient = render("06-ambient-only", small);
  const RenderResult diffuse = render("07-diffuse-only", small);
  const RenderResult both = render("08-ambient-diffuse", small);
  const Framebuffer& a = ambient.framebuffer;
  for (size_t p = 0; p < a.pixel_count(); ++p) {
    if (!covered(a, p)) continue;
    for (int c = 0; c < 3; ++c)
      ASSERT_NEAR(both.framebuffer.color_data()[p][c],
                  a.color_data()[p][c] + diffuse.framebuffer.color_data()[p][c], 1e-5)
          << "pixel " << p;
  }
  // Diffuse only never exceeds Ld * Kd: there is no specular term.
  for (size_t p = 0; p < a.pixel_count(); ++p)
    if (covered(a, p)) {
      ASSERT_LE(diffuse.framebuffer.color_data()[p].r, 0.9f + 1e-6f);
    }
}

TEST(Gallery, PerVertexCubeFaceHasNoSpecularContribution) {
  const std::vector<std::string> small{"resolution=[160,160]"};
  const RenderResult per_vertex = render("12-cube-per-vertex-no-highlight", small);
  const RenderResult per_fragment = render("13-cube-per-fragment-highlight", small);
  const RenderResult no_specular = render("14-cube-per-vertex-without-specular", small);
  // The corners see (r.v)^100 of a few degrees off the mirror direction: far below one
  // 8-bit step, so the two per-vertex images look the same.
  EXPECT_LT(max_difference(per_vertex.framebuffer, no_specular.framebuffer), 1.0f / 512.0f);
  // Per fragment the highlight in the face's middle is bright.
  EXPECT_GT(max_difference(per_fragment.framebuffer, no_specular.framebuffer), 0.3f);
}

TEST(Gallery, ProvokingConventionsDifferFlatAndAgreeSmooth) {
  const std::vector<std::string> small{"resolution=[160,160]"};
  const RenderResult first = render("20-flat-bunny-first-provoking-vertex", small);
  const RenderResult last = render("21-flat-bunny-last-provoking-vertex", small);
  const size_t covered_pixels = covered_count(first.framebuffer);
  EXPECT_GT(differing_pixels(first.framebuffer, last.framebuffer), covered_pixels / 4);

  std::vector<std::string> smooth = small;
  smooth.push_back("objects[0].shader.flat=false");
  const RenderResult first_smooth = render("20-flat-bunny-first-provoking-vertex", smooth);
  const RenderResult last_smooth = render("21-flat-bunny-last-provoking-vertex", smooth);
  EXPECT_EQ(differing_pixels(first_smooth.framebuffer, last_smooth.framebuffer), 0u);
}

// Pixels showing back faces: covered without culling, but by another primitive (or
// none) when back faces are culled.
std::vector<size_t> back_face_pixels(const std::string& name, const std::vector<std::string>& o) {
  std::vector<std::string> culled = o;
  culled.push_back("pipeline.cull=back");
  const RenderResult all = render(name, o);
  const RenderResult front = render(name, culled);
  std::vector<size_t> pixels;
  for (size_t p = 0; p < all.framebuffer.pixel_count(); ++p)
    if (covered(all.framebuffer, p) &&
        all.framebuffer.primitive_id_data()[p] != front.framebuffer.primitive_id_data()[p])
      pixels.push_back(p);
  return pixels;
}

TEST(Gallery, TwoSidedLightsTheBackFacesAndLeavesTheFrontAlone) {
  const std::vector<std::string> small{"resolution=[200,200]"};
  for (const auto& [one_sided, two_sided] :
       {std::pair{"15-teapot-diffuse-one-sided", "16-teapot-diffuse-two-sided"},
        std::pair{"17-teapot-ads-one-sided", "18-teapot-ads-two-sided"}}) {
    const std::vector<size_t> back = back_face_pixels(one_sided, small);
    ASSERT_GT(back.size(), 200u) << "the teapot's inside shows";
    const RenderResult one = render(one_sided, small);
    const RenderResult two = render(two_sided, small);
    double one_sum = 0, two_sum = 0;
    for (size_t p : back) {
      one_sum += one.framebuffer.color_data()[p].r;
      two_sum += two.framebuffer.color_data()[p].r;
    }
    EXPECT_GT(two_sum, 1.5 * one_sum)
        << two_sided << ": back faces get the inverted normal's light";
    // Front faces are shaded identically.
    std::vector<bool> is_back(one.framebuffer.pixel_count(), false);
    for (size_t p : back) is_back[p] = true;
    for (size_t p = 0; p < one.framebuffer.pixel_count(); ++p)
      if (!is_back[p]) {
        ASSERT_EQ(one.framebuffer.color_data()[p], two.framebuffer.color_data()[p]);
      }
  }
}

TEST(Gallery, NormalMatrixMattersOnlyUnderNonUniformScale) {
  const std::vector<std::string> small{"resolution=[128,128]"};
  const RenderResult right = render("22-normal-matrix-inverse-transpose", small);
  const RenderResult wrong = render("23-normal-matrix-upper-left", small);
  EXPECT_GT(max_difference(right.framebuffer, wrong.framebuffer), 0.2f);

  std::vector<std::string> uniform = small;
  uniform.push_back("objects[0].transform.scale=[1.3,1.3,1.3]");
  const RenderResult right_uniform = render("22-normal-matrix-inverse-transpose", uniform);
  const RenderResult wrong_uniform = render("23-normal-matrix-upper-left", uniform);
  // Uniform scale: both matrices give the same direction, renormalized (float rounding).
  EXPECT_LT(max_difference(right_uniform.framebuffer, wrong_uniform.framebuffer), 1e-4f);
}

// The brightness-weighted mean x of the covered pixels, in pixels.
double bright_centroid_x(const Framebuffer& fb) {
  double sum = 0, weight = 0;
  for (uint32_t y = 0; y < fb.height(); ++y)
    for (uint32_t x = 0; x < fb.width(); ++x) {
      if (!covered(fb, fb.index(x, y))) continue;
      const double w = std::pow(double(fb.color(x, y).g), 4.0);  // the highlights count most
      sum += w * x;
      weight += w;
    }
  return sum / weight;
}

TEST(Gallery, LightOnTheRightMovesTheLightRight) {
  const std::vector<std::string> small{"resolution=[128,128]"};
  const double origin = bright_centroid_x(render("10-light-at-view-origin", small).framebuffer);
  const double right = bright_centroid_x(render("11-light-on-the-right", small).framebuffer);
  EXPECT_GT(right, origin + 10.0);
}

TEST(Gallery, NormalQualifierFlatFacetsAndNoperspectiveBarelyShows) {
  // The figure's left sphere rendered with its normal smooth (as in the figure),
  // noperspective and flat: noperspective differs a little (the triangles span little
  // depth), flat a lot (one normal per triangle).
  const auto render_left = [](const char* qualifier) {
    return render("24-normal-varying-smooth-noperspective-flat",
                  {std::string("objects[0].shader.qualifiers.eye_normal=") + qualifier});
  };
  const RenderResult smooth = render_left("smooth");
  const RenderResult noperspective = render_left("noperspective");
  const RenderResult flat = render_left("flat");
  const Framebuffer& fb = smooth.framebuffer;
  double noperspective_sum = 0, flat_sum = 0;
  size_t pixels = 0;
  for (uint32_t y = 0; y < fb.height(); ++y)
    for (uint32_t x = 0; x < fb.width() / 3; ++x) {
      if (!covered(fb, fb.index(x, y))) continue;
      ++pixels;
      noperspective_sum += std::abs(noperspective.framebuffer.color(x, y).r - fb.color(x, y).r);
      flat_sum += std::abs(flat.framebuffer.color(x, y).r - fb.color(x, y).r);
    }
  ASSERT_GT(pixels, 1000u);
  EXPECT_GT(noperspective_sum, 0.0);
  EXPECT_GT(flat_sum, 5.0 * noperspective_sum);
}

}  // namespace
}  // namespace shadelab::scene
