// The heat map of a comparison, and the legend that explains it.
// Takes: a Comparison (each pixel's class, and its difference over tolerance).
// Produces: the map, one pixel per window pixel, and the map with a legend band below it
// (what `shadelab crosscheck --heatmap` writes): each class's swatch and name, and the ramp
// of agreeing pixels with the values at its ends, in DejaVu Sans (fonts-dejavu-core).
// Guarantees: the band is added below the map and covers none of it: the map's pixels are in
// the image bit for bit, at its top left. The map and the legend take their colours from the
// same table (kHeatMapClassColors) and the same ramp (heat_map_ramp).
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include <glm/vec3.hpp>

#include "shadelab/api.h"
#include "shadelab/core/framebuffer.h"
#include "shadelab/crosscheck/compare.h"

SHADELAB_API_BEGIN

namespace shadelab::crosscheck {

// Agreeing pixels are coloured by difference over tolerance on a log scale over this many
// decades: the tolerance itself white, a millionth of it black, and less black too, like no
// difference at all.
inline constexpr int kHeatMapRampDecades = 6;

// Where a difference over tolerance lies on the ramp: 0 at 10^-kHeatMapRampDecades and
// below (and for no difference), 1 at 1 and above.
float heat_map_ramp_position(double ratio);
// The ramp's colour at `position` (0 to 1): black, through blue at the middle, to white.
glm::vec3 heat_map_ramp(float position);

struct HeatMapClassColor {
  PixelClass pixel_class;
  glm::vec3 color;
};
// Every class but Agree (which takes the ramp's colour), in the legend's order: background,
// the classes that fail the check in bright colours, those the rules explain in dark ones.
inline constexpr std::array<HeatMapClassColor, kPixelClassCount - 1> kHeatMapClassColors{{
    {PixelClass::Background, glm::vec3(0.08f)},                 // dark grey
    {PixelClass::ShadingDiffers, {1.0f, 0.0f, 1.0f}},           // magenta
    {PixelClass::OtherPrimitiveInterior, {1.0f, 0.0f, 0.0f}},   // red
    {PixelClass::OneMethodInterior, {1.0f, 0.5f, 0.0f}},        // orange
    {PixelClass::OtherPrimitiveNearEdge, {0.5f, 0.45f, 0.0f}},  // dark yellow
    {PixelClass::OneMethodNearEdge, {0.45f, 0.25f, 0.0f}},      // brown
    {PixelClass::LayerNearEdge, {0.3f, 0.3f, 0.0f}},            // olive
    {PixelClass::OtherPrimitiveDepthTie, {0.0f, 0.5f, 0.5f}},   // teal
}};

// A rectangle of pixels in image coordinates: row 0 the top, as the file is written.
struct ImageBox {
  int x = 0, y = 0, width = 0, height = 0;
};

// Where the legend draws what, below a map of the given size.
struct HeatMapLegendLayout {
  struct Text {
    std::string text;         // ASCII (heat_map.cpp says why)
    int x = 0, baseline = 0;  // where it is drawn from: the left end of its baseline
    ImageBox box;             // what its glyphs cover
  };
  struct Entry {
    PixelClass pixel_class = PixelClass::Background;
    ImageBox swatch;  // filled with the class's colour
    Text label;       // the class's name, as the report names it
  };
  // The whole image: the map at the top left, the band below it. The image is wider than
  // the map only when the map is too narrow for the legend; the band's colour fills the rest.
  uint32_t width = 0, height = 0;
  uint32_t map_width = 0, map_height = 0;
  Text ramp_title;           // above the ramp: what it shows and in which unit
  ImageBox ramp;             // ramp position 0 at its left column, 1 at its right
  Text ramp_low, ramp_high;  // below its ends: the difference over tolerance there
  std::array<Entry, kPixelClassCount - 1> entries;  // in kHeatMapClassColors' order
};

// Throws shadelab::Error when the font cannot be found.
HeatMapLegendLayout heat_map_legend_layout(uint32_t map_width, uint32_t map_height);

// The map alone, row 0 at the bottom, like a Framebuffer.
Framebuffer heat_map(const Comparison& comparison);

// The map with its legend band below (heat_map_legend_layout's), row 0 at the bottom. Throws
// shadelab::Error when the font cannot be found, or when the image would exceed
// kMaxFramebufferSize or the memory budget.
Framebuffer heat_map_with_legend(const Comparison& comparison);

}  // namespace shadelab::crosscheck

SHADELAB_API_END
