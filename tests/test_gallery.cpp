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

#include <unistd.h>

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>

#include "shadelab/core/types.h"
#include "shadelab/scene/image_io.h"
#include "shadelab/scene/render.h"
#include "shadelab/scene/scene_file.h"
#include "shadelab/shaders/debug_views.h"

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

// Every gallery caption, in the sheet's order (the scene files' names).
std::vector<std::string> gallery_captions() {
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(kGallery))
    if (entry.path().extension() == ".json") files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  std::vector<std::string> captions;
  for (const auto& file : files) captions.push_back(load_scene(file).caption);
  return captions;
}

using Rgb = std::array<uint8_t, 3>;

// An 8-bit RGB image file's pixels, top row first.
struct Pixels {
  int width = 0, height = 0;
  std::vector<Rgb> values;
  Rgb operator()(int x, int y) const { return values[size_t(y) * size_t(width) + size_t(x)]; }
};

Pixels read_pixels(const std::filesystem::path& path) {
  OIIO::ImageBuf image(path.string());
  Pixels pixels{image.spec().width, image.spec().height, {}};
  pixels.values.resize(size_t(pixels.width) * size_t(pixels.height));
  EXPECT_EQ(image.spec().nchannels, 3) << path;
  EXPECT_TRUE(image.get_pixels(image.roi(), OIIO::TypeDesc::UINT8, pixels.values.data()))
      << image.geterror();
  return pixels;
}

// A contact sheet of `captions`, each under a 256-pixel figure of one colour (kFigure), so
// that the cells can be found by that colour and every other pixel is the background or
// a caption's.
const Rgb kFigure = {51, 102, 204};

Pixels contact_sheet(const std::vector<std::string>& captions) {
  const std::filesystem::path folder =
      std::filesystem::temp_directory_path() / ("shadelab-sheet-" + std::to_string(getpid()));
  std::filesystem::create_directories(folder);
  const float color[3] = {kFigure[0] / 255.0f, kFigure[1] / 255.0f, kFigure[2] / 255.0f};
  OIIO::ImageBuf figure(OIIO::ImageSpec(256, 256, 3, OIIO::TypeDesc::UINT8));
  OIIO::ImageBufAlgo::fill(figure, color);
  const std::filesystem::path figure_path = folder / "figure.png";
  EXPECT_TRUE(figure.write(figure_path.string())) << figure.geterror();
  std::vector<ContactSheetEntry> entries;
  for (const std::string& caption : captions) entries.push_back({figure_path, caption});
  write_contact_sheet(entries, folder / "sheet.png");
  const Pixels pixels = read_pixels(folder / "sheet.png");
  std::filesystem::remove_all(folder);
  return pixels;
}

// The covered pixels whose colour matches `pure` at none of: a resolve's blends.
template <class Pure>
size_t blended_pixels(const Framebuffer& fb, Pure&& pure) {
  size_t count = 0;
  for (size_t p = 0; p < fb.pixel_count(); ++p)
    count += covered(fb, p) && !pure(p, fb.color_data()[p]) ? 1 : 0;
  return count;
}

TEST(Gallery, ThinTrianglesBlendOnlyWithSamples) {
  const std::vector<std::string> small{"resolution=[160,160]"};
  // At one sample each covered pixel is its triangle's own colour; at four, the partly
  // covered pixels along the strips' edges resolve to blends.
  const auto own_color = [](const Framebuffer& fb) {
    return [&fb](size_t p, const glm::vec4& c) {
      return c == shaders::primitive_id_color(fb.primitive_id_data()[p]);
    };
  };
  const RenderResult one = render("35-thin-triangles-1x", small);
  const RenderResult four = render("36-thin-triangles-4x", small);
  EXPECT_EQ(blended_pixels(one.framebuffer, own_color(one.framebuffer)), 0u);
  EXPECT_GT(blended_pixels(four.framebuffer, own_color(four.framebuffer)),
            covered_count(four.framebuffer) / 4);
}

size_t red_pixels(const Framebuffer& fb) {
  size_t count = 0;
  for (size_t p = 0; p < fb.pixel_count(); ++p) count += fb.color_data()[p].r > 0.0f ? 1 : 0;
  return count;
}

TEST(Gallery, CentroidRemovesTheMagentaOfCentresOutsideTheTriangle) {
  // Red is the magenta of a negative barycentric, which only a centre outside the
  // triangle gives: never at one sample, along the edges at four, never with centroid.
  EXPECT_EQ(red_pixels(render("37-centroid-artefact", {"samples=1"}).framebuffer), 0u);
  EXPECT_GT(red_pixels(render("37-centroid-artefact").framebuffer), 200u);
  EXPECT_EQ(red_pixels(render("38-centroid-fixes-it").framebuffer), 0u);
}

// Covered pixels neither black nor white: the checkerboard's cells averaged within a pixel.
size_t grey_pixels(const Framebuffer& fb) {
  return blended_pixels(fb, [](size_t, const glm::vec4& c) { return c.r == 0.0f || c.r == 1.0f; });
}

TEST(Gallery, SampleShadingAndOffsetsAverageTheFineCheckerboard) {
  const RenderResult pixel = render("39-checkerboard-pixel-shading");
  const RenderResult sample = render("40-checkerboard-sample-shading");
  const RenderResult offsets = render("41-checkerboard-interpolate-at-offset");
  // Shaded per pixel, a pixel is grey only where the plane's border crosses it.
  EXPECT_GT(grey_pixels(sample.framebuffer), 10 * grey_pixels(pixel.framebuffer));
  EXPECT_GT(grey_pixels(offsets.framebuffer), 10 * grey_pixels(pixel.framebuffer));
  // Four invocations a covered sample against one a pixel; the offsets cost none.
  const double ratio = double(sample.statistics.fragment_shader_invocations) /
                       double(pixel.statistics.fragment_shader_invocations);
  EXPECT_GT(ratio, 3.9);
  EXPECT_LE(ratio, 4.0);
  EXPECT_LE(offsets.statistics.fragment_shader_invocations,
            pixel.statistics.fragment_shader_invocations);
}

TEST(ContactSheet, EveryCaptionStaysInsideItsCell) {
  const std::vector<std::string> captions = gallery_captions();
  const Pixels pixel = contact_sheet(captions);

  // Four columns of 256-pixel cells with 8-pixel margins around and between them.
  constexpr int kColumns = 4, kCell = 256, kMargin = 8;
  const int width = pixel.width, height = pixel.height;
  ASSERT_EQ(width, kColumns * (kCell + kMargin) + kMargin);
  const Rgb background = pixel(0, 0);
  // Each row of cells begins where its figures do: runs of the figure's colour down the
  // first column's left edge, each as tall as the cell is wide.
  std::vector<int> row_tops;
  for (int y = 0; y < height; ++y)
    if (pixel(kMargin, y) == kFigure && (y == 0 || pixel(kMargin, y - 1) != kFigure)) {
      row_tops.push_back(y);
      for (int dy = 0; dy < kCell; ++dy)
        ASSERT_EQ(pixel(kMargin, y + dy), kFigure) << "row at " << y << " + " << dy;
    }
  const size_t rows = (captions.size() + kColumns - 1) / kColumns;
  ASSERT_EQ(row_tops.size(), rows);

  // A pixel's cell, or -1 for the margins between and around the cells.
  std::vector<int> cell_of(size_t(width) * size_t(height), -1);
  for (size_t row = 0; row < rows; ++row) {
    const int bottom = row + 1 < rows ? row_tops[row + 1] - kMargin : height - kMargin;
    ASSERT_GT(bottom, row_tops[row] + kCell) << "row " << row << " has room for captions";
    for (int column = 0; column < kColumns; ++column)
      for (int y = row_tops[row]; y < bottom; ++y)
        for (int x = 0; x < kCell; ++x)
          cell_of[size_t(y) * width + kMargin + column * (kCell + kMargin) + x] =
              int(row * kColumns + column);
  }
  std::vector<size_t> ink(rows * kColumns, 0);
  std::vector<std::vector<bool>> inked_rows(rows * kColumns, std::vector<bool>(height, false));
  size_t inked_margin_pixels = 0;
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const Rgb value = pixel(x, y);
      const int cell = cell_of[size_t(y) * width + x];
      if (cell < 0) {
        inked_margin_pixels += value != background;
        continue;
      }
      const int cell_y = y - row_tops[size_t(cell) / kColumns];
      if (size_t(cell) < captions.size() && cell_y < kCell) {
        ASSERT_EQ(value, kFigure) << "caption drawn over figure " << cell << " at " << x << ","
                                  << y;
      } else if (value != background) {
        ++ink[size_t(cell)];
        inked_rows[size_t(cell)][size_t(cell_y)] = true;
      }
    }
  EXPECT_EQ(inked_margin_pixels, 0u) << "caption pixels outside every cell";
  for (size_t cell = 0; cell < ink.size(); ++cell) {
    if (cell >= captions.size()) {
      EXPECT_EQ(ink[cell], 0u) << "empty cell " << cell;
      continue;
    }
    EXPECT_GT(ink[cell], 100u) << "cell " << cell << ": " << captions[cell];
    // Every line is drawn: as many bands of inked rows as the caption has lines. One or
    // two blank rows lie within a line (an i's dot over its stem); lines are 4 or more apart.
    size_t bands = 0, blank = 3;
    for (const bool inked : inked_rows[cell]) {
      bands += inked && blank >= 3;
      blank = inked ? 0 : blank + 1;
    }
    EXPECT_EQ(bands, layout_caption(captions[cell], kCell).lines.size())
        << "cell " << cell << ": " << captions[cell];
  }
}

// `text`'s width in pixels as OpenImageIO draws it in the sheet's font.
int text_width(const std::string& text, int font_size) {
  const OIIO::ROI extent = OIIO::ImageBufAlgo::text_size(text, font_size, "DejaVuSans");
  EXPECT_TRUE(extent.defined()) << "the font DejaVu Sans (fonts-dejavu-core)";
  return extent.width();
}

std::string joined(const std::vector<std::string>& lines) {
  std::string text;
  for (const std::string& line : lines) text += (text.empty() ? "" : " ") + line;
  return text;
}

TEST(ContactSheet, CaptionsBreakAtSpacesIntoTheFewestLinesThatFit) {
  size_t wrapped = 0;
  for (const std::string& caption : gallery_captions()) {
    const CaptionLayout layout = layout_caption(caption, 256);
    EXPECT_EQ(layout.font_size, 14) << caption;
    EXPECT_EQ(joined(layout.lines), caption);
    for (size_t i = 0; i < layout.lines.size(); ++i) {
      EXPECT_LE(text_width(layout.lines[i], 14), 256) << layout.lines[i];
      // Greedy: the next line's first word would not have fitted on this one.
      if (i + 1 < layout.lines.size()) {
        const std::string next_word = layout.lines[i + 1].substr(0, layout.lines[i + 1].find(' '));
        EXPECT_GT(text_width(layout.lines[i] + " " + next_word, 14), 256) << layout.lines[i];
      }
    }
    const bool fits_one_line = text_width(caption, 14) <= 256;
    wrapped += !fits_one_line;
    if (fits_one_line) {
      EXPECT_EQ(layout.lines.size(), 1u) << caption;
    }
  }
  EXPECT_GE(wrapped, 10u) << "the gallery's long captions";
  EXPECT_TRUE(layout_caption(" \t ", 256).lines.empty());
  // The caption that ran into its neighbour's, twice the cell's width on one line.
  EXPECT_EQ(layout_caption(
                "One triangle at a steep angle: barycentrics smooth (perspective-correct)", 256)
                .lines,
            (std::vector<std::string>{"One triangle at a steep angle:", "barycentrics smooth",
                                      "(perspective-correct)"}));
}

TEST(ContactSheet, OnlyAWordWiderThanTheCellShrinksTheFont) {
  const std::string word = "perspective-correct-barycentrics-interpolated";
  ASSERT_GT(text_width(word, 14), 256);
  const CaptionLayout layout = layout_caption("Smooth: " + word + " per fragment", 256);
  EXPECT_LT(layout.font_size, 14);
  EXPECT_GE(layout.font_size, 8);
  // The largest size at which the word fits.
  EXPECT_LE(text_width(word, layout.font_size), 256);
  EXPECT_GT(text_width(word, layout.font_size + 1), 256);
  EXPECT_EQ(joined(layout.lines), "Smooth: " + word + " per fragment");
  for (const std::string& line : layout.lines)
    EXPECT_LE(text_width(line, layout.font_size), 256) << line;
}

TEST(ContactSheet, AWordTooWideAtTheSmallestSizeBreaksBetweenCharacters) {
  std::string word;
  for (int i = 0; i < 30; ++i) word += "W\u00e9";  // é: two bytes of UTF-8
  ASSERT_GT(text_width(word, 8), 100);
  const CaptionLayout layout = layout_caption(word, 100);
  EXPECT_EQ(layout.font_size, 8);
  ASSERT_GE(layout.lines.size(), 2u);
  std::string rejoined;
  for (size_t i = 0; i < layout.lines.size(); ++i) {
    const std::string& piece = layout.lines[i];
    rejoined += piece;
    EXPECT_LE(text_width(piece, 8), 100) << piece;
    EXPECT_NE(uint8_t(piece[0]) & 0xC0, 0x80) << "piece " << i << " starts inside a character";
    // Each piece but the last is as long as fits: one more character would not.
    if (i + 1 < layout.lines.size()) {
      const std::string& next = layout.lines[i + 1];
      const size_t character = next[0] == 'W' ? 1 : 2;
      EXPECT_GT(text_width(piece + next.substr(0, character), 8), 100) << piece;
    }
  }
  EXPECT_EQ(rejoined, word);
}

TEST(ContactSheet, BytesThatAreNotUtf8DrawNothing) {
  const std::string caption = "\xff\xfe";
  EXPECT_EQ(layout_caption(caption, 256).lines, std::vector<std::string>{caption});
  const Pixels pixel = contact_sheet({caption});
  const Rgb background = pixel(0, 0);
  size_t figure = 0, other = 0;
  for (const Rgb& value : pixel.values) {
    figure += value == kFigure;
    other += value != kFigure && value != background;
  }
  EXPECT_EQ(figure, 256u * 256u);
  EXPECT_EQ(other, 0u);
}

TEST(ContactSheet, ImpossibleLayoutsAreErrors) {
  EXPECT_THROW(layout_caption("W", 3), Error);  // no character is 3 pixels wide at 8
  const std::vector<ContactSheetEntry> entries{{"figure.png", "W"}};
  EXPECT_THROW(write_contact_sheet(entries, "sheet.png", 4, 3), Error);
  EXPECT_THROW(write_contact_sheet(entries, "sheet.png", 0), Error);
}

}  // namespace
}  // namespace shadelab::scene
