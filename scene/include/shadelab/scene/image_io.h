// Image files through OpenImageIO. Orientation: files are written top row first, as image
// formats expect, so an image looks like the window (GL's row 0 is the bottom row).
// Encoding: linear, the stored value clamped to [0, 1] and rounded to 8 bits for PNG, or
// the float itself for EXR, unless sRGB encoding is asked for (PNG only).
// Guarantees: a file is written to a temporary name beside it and renamed into place, so a
// failed write leaves nothing half-written; errors are shadelab::Error naming the file.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "shadelab/api.h"
#include "shadelab/core/framebuffer.h"
#include "shadelab/scene/scene.h"

SHADELAB_API_BEGIN

namespace shadelab::scene {

// Checks, before anything is rendered, that `path` can take an image: its folder exists
// and its extension names a format OpenImageIO writes (.exr when `float_data`).
void check_image_path(const std::filesystem::path& path, bool float_data, const char* what);

// A colour attachment as RGBA: 8-bit for .png (and other 8-bit formats), float for .exr.
// `scale` multiplies the colour first (an overdraw count becomes visible with 1/8).
void write_color_image(const Framebuffer& framebuffer, const std::filesystem::path& path,
                       ColorEncoding encoding = ColorEncoding::Linear, float scale = 1.0f,
                       uint32_t attachment = 0);

// The depth buffer as a one-channel float EXR (channel "Z").
void write_depth_image(const Framebuffer& framebuffer, const std::filesystem::path& path);

// The primitive-id buffer as a one-channel uint32 EXR (channel "id"); pixels no primitive
// covered hold kNoPrimitive (0xFFFFFFFF).
void write_primitive_id_image(const Framebuffer& framebuffer, const std::filesystem::path& path);

// `channels` (1 to 4) float channels of a colour attachment, named `names`, as an EXR.
void write_float_image(const Framebuffer& framebuffer, const std::filesystem::path& path,
                       const std::vector<std::string>& names, uint32_t attachment = 0);

// Per-pixel values in window rows (row 0 the bottom, as the framebuffer holds them) as an
// EXR: one uint32 channel named `channel`, or names.size() (1 to 4) interleaved float
// channels.
void write_uint_image(uint32_t width, uint32_t height, const uint32_t* values,
                      const std::string& channel, const std::filesystem::path& path);
void write_float_image(uint32_t width, uint32_t height, const float* values,
                       const std::vector<std::string>& names, const std::filesystem::path& path);

// A text file (a report), written like the images: to a temporary beside it, renamed into
// place. Throws shadelab::Error naming the file.
void write_text_file(const std::filesystem::path& path, const std::string& text);

// A figure for a contact sheet: an 8-bit image file and its caption.
struct ContactSheetEntry {
  std::filesystem::path image;
  std::string caption;
};

// A caption set for a cell `width` pixels wide in DejaVu Sans (fonts-dejavu-core): its
// words in order, broken into lines at white space, each line at most `width` pixels wide
// as OpenImageIO's text_size measures it. The font is 14 pixels or, where a word alone is
// wider than the cell, the largest size at which every word fits; at 8 pixels, the
// smallest, a word still too wide is broken between characters.
struct CaptionLayout {
  int font_size = 0;
  std::vector<std::string> lines;  // none for a caption with no words
};

// Throws shadelab::Error when the font is missing or one character is wider than `width`.
CaptionLayout layout_caption(const std::string& caption, uint32_t width);

// Lays the images out in a grid of `columns`, each scaled to `cell` pixels wide, with its
// caption under it as layout_caption sets it, and writes the sheet. A row of cells is as
// tall as its longest caption needs; nothing is drawn outside a cell.
void write_contact_sheet(const std::vector<ContactSheetEntry>& entries,
                         const std::filesystem::path& path, uint32_t columns = 4,
                         uint32_t cell = 256);

}  // namespace shadelab::scene

SHADELAB_API_END
