// The heat map and its legend: the map is coloured per pixel from kHeatMapClassColors and
// the ramp; the legend is laid out with OpenImageIO's text metrics, drawn into an ImageBuf
// (image rows, top first) with its text, and copied into a Framebuffer, the map last.
#include "shadelab/crosscheck/heat_map.h"

#include <algorithm>
#include <cmath>

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>

#include "shadelab/core/types.h"

namespace shadelab::crosscheck {
namespace {

// The contact sheet's captions' font and size (scene/src/image_io.cpp): legible at 100 %.
constexpr const char* kFont = "DejaVuSans";
constexpr int kFontSize = 14;
constexpr int kMargin = 8;       // around the band's content
constexpr int kSwatchSize = 14;  // a square a little taller than a capital letter
constexpr int kSwatchGap = 6;    // between a swatch and its name
constexpr int kColumnGap = 20;   // between one column's longest name and the next swatch
constexpr int kRowGap = 6;       // between rows of swatches, and between the legend's parts
// About 43 columns per decade of the log scale.
constexpr int kRampWidth = 256;
constexpr int kRampHeight = 14;
constexpr float kBandGrey = 0.22f;  // lighter than the background class's 0.08
// A frame around each swatch and the ramp, so that the dark ones stand out from the band.
constexpr float kFrameGrey = 0.5f;
constexpr float kTextGrey = 0.95f;  // as the contact sheet's captions

OIIO::ROI measure(const std::string& text) {
  const OIIO::ROI size = OIIO::ImageBufAlgo::text_size(text, kFontSize, kFont);
  if (!size.defined())
    throw Error("the heat map's legend: cannot find the font DejaVu Sans (fonts-dejavu-core)");
  return size;
}

HeatMapLegendLayout::Text place(std::string text, int x, int baseline) {
  const OIIO::ROI size = measure(text);
  return {std::move(text),
          x,
          baseline,
          {x + size.xbegin, baseline + size.ybegin, size.width(), size.height()}};
}

OIIO::ROI roi(const ImageBox& box) {
  return OIIO::ROI(box.x, box.x + box.width, box.y, box.y + box.height, 0, 1, 0, 4);
}

void fill(OIIO::ImageBuf& image, const ImageBox& box, const glm::vec3& color) {
  const float rgba[4] = {color.r, color.g, color.b, 1.0f};
  OIIO::ImageBufAlgo::fill(image, rgba, roi(box));
}

void frame(OIIO::ImageBuf& image, const ImageBox& box) {
  fill(image, {box.x - 1, box.y - 1, box.width + 2, box.height + 2}, glm::vec3(kFrameGrey));
}

void draw(OIIO::ImageBuf& image, const HeatMapLegendLayout::Text& text) {
  const float color[4] = {kTextGrey, kTextGrey, kTextGrey, 1.0f};
  if (!OIIO::ImageBufAlgo::render_text(image, text.x, text.baseline, text.text, kFontSize, kFont,
                                       color))
    throw Error("the heat map's legend: cannot draw \"" + text.text + "\": " + image.geterror());
}

}  // namespace

float heat_map_ramp_position(double ratio) {
  return ratio > 0 ? float(std::clamp(
                         (std::log10(ratio) + kHeatMapRampDecades) / kHeatMapRampDecades, 0.0, 1.0))
                   : 0.0f;
}

glm::vec3 heat_map_ramp(float position) {
  return position < 0.5f ? glm::vec3(0.0f, 0.0f, 2.0f * position)
                         : glm::vec3(2.0f * position - 1.0f, 2.0f * position - 1.0f, 1.0f);
}

HeatMapLegendLayout heat_map_legend_layout(uint32_t map_width, uint32_t map_height) {
  HeatMapLegendLayout layout;
  layout.map_width = map_width;
  layout.map_height = map_height;
  // Lines are spaced by the font's extent over tall and descending glyphs; swatches are
  // centred on capital letters.
  const OIIO::ROI line = measure("Ag_(|");
  const int ascent = -line.ybegin, line_height = line.height();
  const int cap_height = -measure("H").ybegin;
  int y = int(map_height) + kMargin;

  layout.ramp_title = place("agree: difference / tolerance, log scale", kMargin, y + ascent);
  y += line_height + kRowGap;
  layout.ramp = {kMargin, y, kRampWidth, kRampHeight};
  y += kRampHeight + kRowGap;
  // ASCII only: OpenImageIO 2.4 draws a character beyond it as another one.
  layout.ramp_low = place("<= 1e-" + std::to_string(kHeatMapRampDecades), kMargin, y + ascent);
  const OIIO::ROI high = measure("1");
  layout.ramp_high = place("1", kMargin + kRampWidth - high.xend, y + ascent);
  y += line_height + 2 * kRowGap;

  int name_width = 0;
  for (const HeatMapClassColor& entry : kHeatMapClassColors)
    name_width = std::max(name_width, measure(to_string(entry.pixel_class)).xend);
  const int column_width = kSwatchSize + kSwatchGap + name_width;
  const int content_width = std::max(
      {column_width, kRampWidth, layout.ramp_title.box.x + layout.ramp_title.box.width - kMargin});
  layout.width = std::max(map_width, uint32_t(content_width + 2 * kMargin));
  const int columns =
      std::clamp((int(layout.width) - 2 * kMargin + kColumnGap) / (column_width + kColumnGap), 1,
                 int(kHeatMapClassColors.size()));
  const int row_height = std::max(line_height, kSwatchSize) + kRowGap;
  for (size_t i = 0; i < kHeatMapClassColors.size(); ++i) {
    const int x = kMargin + (int(i) % columns) * (column_width + kColumnGap);
    const int baseline = y + (int(i) / columns) * row_height + ascent;
    HeatMapLegendLayout::Entry& entry = layout.entries[i];
    entry.pixel_class = kHeatMapClassColors[i].pixel_class;
    entry.swatch = {x, baseline - (cap_height + kSwatchSize) / 2, kSwatchSize, kSwatchSize};
    entry.label = place(to_string(entry.pixel_class), x + kSwatchSize + kSwatchGap, baseline);
  }
  const int rows = (int(kHeatMapClassColors.size()) + columns - 1) / columns;
  layout.height = uint32_t(y + rows * row_height - kRowGap + kMargin);
  return layout;
}

Framebuffer heat_map(const Comparison& comparison) {
  const ComparisonReport& report = comparison.report;
  std::array<glm::vec3, kPixelClassCount> class_colors{};
  for (const HeatMapClassColor& entry : kHeatMapClassColors)
    class_colors[size_t(entry.pixel_class)] = entry.color;
  const size_t pixel_count = size_t(report.width) * report.height;
  if (comparison.classes.size() != pixel_count || comparison.difference.size() != pixel_count)
    throw Error("heat map: the comparison holds " + std::to_string(comparison.classes.size()) +
                " classes and " + std::to_string(comparison.difference.size()) +
                " differences for a " + std::to_string(report.width) + "x" +
                std::to_string(report.height) + " image");
  Framebuffer image(report.width, report.height, {.color_attachments = 1, .depth = false});
  glm::vec4* pixels = image.color_data();
  for (size_t i = 0; i < comparison.classes.size(); ++i) {
    const PixelClass pixel_class = comparison.classes[i];
    if (size_t(pixel_class) >= kPixelClassCount)
      throw Error("heat map: pixel " + std::to_string(i) + " has class " +
                  std::to_string(size_t(pixel_class)) + ", which is none of the " +
                  std::to_string(kPixelClassCount));
    const glm::vec3 color = pixel_class == PixelClass::Agree
                                ? heat_map_ramp(heat_map_ramp_position(comparison.difference[i]))
                                : class_colors[size_t(pixel_class)];
    pixels[i] = glm::vec4(color, 1.0f);
  }
  return image;
}

Framebuffer heat_map_with_legend(const Comparison& comparison) {
  const Framebuffer map = heat_map(comparison);
  const HeatMapLegendLayout layout = heat_map_legend_layout(map.width(), map.height());
  Framebuffer image(layout.width, layout.height, {.color_attachments = 1, .depth = false});

  OIIO::ImageBuf legend(
      OIIO::ImageSpec(int(layout.width), int(layout.height), 4, OIIO::TypeDesc::FLOAT));
  fill(legend, {0, 0, int(layout.width), int(layout.height)}, glm::vec3(kBandGrey));
  const ImageBox& ramp = layout.ramp;
  frame(legend, ramp);
  for (int x = 0; x < ramp.width; ++x)
    fill(legend, {ramp.x + x, ramp.y, 1, ramp.height},
         heat_map_ramp(float(x) / float(ramp.width - 1)));
  for (const HeatMapLegendLayout::Text* text :
       {&layout.ramp_title, &layout.ramp_low, &layout.ramp_high})
    draw(legend, *text);
  for (size_t i = 0; i < layout.entries.size(); ++i) {
    frame(legend, layout.entries[i].swatch);
    fill(legend, layout.entries[i].swatch, kHeatMapClassColors[i].color);
    draw(legend, layout.entries[i].label);
  }

  // Image row 0 is the framebuffer's top row; the map then goes over its rows unchanged.
  const size_t row_pixels = layout.width;
  const OIIO::stride_t row_stride = -OIIO::stride_t(row_pixels * sizeof(glm::vec4));
  legend.get_pixels(legend.roi(), OIIO::TypeDesc::FLOAT,
                    image.color_data() + row_pixels * (layout.height - 1), sizeof(glm::vec4),
                    row_stride);
  const uint32_t band_height = layout.height - map.height();
  for (uint32_t y = 0; y < map.height(); ++y)
    std::copy_n(map.color_data() + size_t(y) * map.width(), map.width(),
                image.color_data() + image.index(0, band_height + y));
  return image;
}

}  // namespace shadelab::crosscheck
