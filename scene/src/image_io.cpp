// Image files with OpenImageIO: framebuffers are copied bottom row last into an ImageBuf
// (a negative row stride), converted there (scale, clamp, sRGB) with ImageBufAlgo, and
// written to a temporary file that is renamed into place.
#include "shadelab/scene/image_io.h"

#include <algorithm>
#include <atomic>
#include <fstream>
#include <system_error>

#include <unistd.h>

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>

#include "shadelab/core/types.h"

namespace shadelab::scene {
namespace {

[[noreturn]] void fail(const std::filesystem::path& path, const std::string& problem) {
  throw Error(path.string() + ": " + problem);
}

// `pixels` points at window row 0 (the bottom); the ImageBuf gets the top row first.
OIIO::ImageBuf image_from_rows(uint32_t width_pixels, uint32_t height_pixels, const void* pixels,
                               OIIO::TypeDesc type, int channels, size_t pixel_bytes) {
  const int width = int(width_pixels), height = int(height_pixels);
  OIIO::ImageBuf image(OIIO::ImageSpec(width, height, channels, type));
  const auto* top_row =
      static_cast<const std::byte*>(pixels) + pixel_bytes * size_t(width) * size_t(height - 1);
  const OIIO::stride_t row_stride = -OIIO::stride_t(pixel_bytes * size_t(width));
  image.set_pixels(image.roi(), type, top_row, OIIO::stride_t(pixel_bytes), row_stride);
  return image;
}

OIIO::ImageBuf image_from_rows(const Framebuffer& framebuffer, const void* pixels,
                               OIIO::TypeDesc type, int channels, size_t pixel_bytes) {
  if (framebuffer.samples() > 1)
    throw Error("an image is written from a single-sample framebuffer; this one has " +
                std::to_string(framebuffer.samples()) +
                " samples per pixel (Framebuffer::resolved() resolves it)");
  return image_from_rows(framebuffer.width(), framebuffer.height(), pixels, type, channels,
                         pixel_bytes);
}

// Writes `path` through a temporary file beside it, renamed into place: `write` writes the
// temporary and returns what went wrong, or nothing. `what` names the file in messages.
template <class Write>
void write_through_temporary(const std::filesystem::path& path, const char* what, Write&& write) {
  static std::atomic<uint64_t> counter{0};
  const std::filesystem::path folder = path.has_parent_path() ? path.parent_path() : ".";
  if (!std::filesystem::is_directory(folder))
    fail(path, "cannot write: the folder " + folder.string() + " does not exist");
  // The temporary keeps the extension: OpenImageIO picks the file format by it.
  const std::filesystem::path temporary =
      folder / (path.stem().string() + ".partial-" + std::to_string(getpid()) + "-" +
                std::to_string(counter++) + path.extension().string());
  const std::string problem = write(temporary);
  std::error_code error;
  if (problem.empty()) std::filesystem::rename(temporary, path, error);
  if (!problem.empty() || error) {
    std::error_code ignored;
    std::filesystem::remove(temporary, ignored);
    fail(path, std::string("cannot write the ") + what + ": " +
                   (problem.empty() ? error.message() : problem));
  }
}

// Writes `image` as `path` in `format`.
void write_atomically(OIIO::ImageBuf& image, const std::filesystem::path& path,
                      OIIO::TypeDesc format) {
  image.set_write_format(format);
  write_through_temporary(path, "image", [&](const std::filesystem::path& temporary) {
    if (image.write(temporary.string())) return std::string();
    std::string problem = image.geterror();
    return problem.empty() ? OIIO::geterror() : problem;
  });
}

bool is_exr(const std::filesystem::path& path) {
  return path.extension() == ".exr";
}

void check_format(const std::filesystem::path& path) {
  const std::string extension = path.extension().string();
  if (extension.empty()) fail(path, "no file extension to choose an image format by");
  if (!OIIO::ImageOutput::create(path.string())) {
    OIIO::geterror();  // clear OpenImageIO's message: ours names the file
    fail(path, "unknown image format \"" + extension + "\"");
  }
}

}  // namespace

void check_image_path(const std::filesystem::path& path, bool float_data, const char* what) {
  if (float_data && !is_exr(path))
    fail(path, std::string(what) + " is float data: write it as .exr");
  if (!float_data) check_format(path);
  const std::filesystem::path folder = path.has_parent_path() ? path.parent_path() : ".";
  if (!std::filesystem::is_directory(folder))
    fail(path, "cannot write: the folder " + folder.string() + " does not exist");
}

void write_color_image(const Framebuffer& framebuffer, const std::filesystem::path& path,
                       ColorEncoding encoding, float scale, uint32_t attachment) {
  check_format(path);
  if (!framebuffer.has_color(attachment))
    fail(path, "the framebuffer has no colour attachment " + std::to_string(attachment));
  OIIO::ImageBuf image = image_from_rows(framebuffer, framebuffer.color_data(attachment),
                                         OIIO::TypeDesc::FLOAT, 4, sizeof(glm::vec4));
  image.specmod().channelnames = {"R", "G", "B", "A"};
  if (scale != 1.0f) OIIO::ImageBufAlgo::mul(image, image, {scale, scale, scale, 1.0f});
  if (is_exr(path)) {
    write_atomically(image, path, OIIO::TypeDesc::FLOAT);
    return;
  }
  OIIO::ImageBufAlgo::clamp(image, image, 0.0f, 1.0f);
  if (encoding == ColorEncoding::Srgb)
    OIIO::ImageBufAlgo::colorconvert(image, image, "linear", "sRGB");
  image.specmod().attribute("oiio:ColorSpace", encoding == ColorEncoding::Srgb ? "sRGB" : "linear");
  write_atomically(image, path, OIIO::TypeDesc::UINT8);
}

void write_depth_image(const Framebuffer& framebuffer, const std::filesystem::path& path) {
  check_image_path(path, true, "depth");
  if (!framebuffer.has_depth()) fail(path, "the framebuffer has no depth buffer");
  OIIO::ImageBuf image = image_from_rows(framebuffer, framebuffer.depth_data(),
                                         OIIO::TypeDesc::FLOAT, 1, sizeof(float));
  image.specmod().channelnames = {"Z"};
  write_atomically(image, path, OIIO::TypeDesc::FLOAT);
}

void write_primitive_id_image(const Framebuffer& framebuffer, const std::filesystem::path& path) {
  check_image_path(path, true, "the primitive id");
  if (!framebuffer.has_primitive_id()) fail(path, "the framebuffer has no primitive-id buffer");
  write_uint_image(framebuffer.width(), framebuffer.height(), framebuffer.primitive_id_data(), "id",
                   path);
}

void write_uint_image(uint32_t width, uint32_t height, const uint32_t* values,
                      const std::string& channel, const std::filesystem::path& path) {
  check_image_path(path, true, "this output");
  OIIO::ImageBuf image =
      image_from_rows(width, height, values, OIIO::TypeDesc::UINT32, 1, sizeof(uint32_t));
  image.specmod().channelnames = {channel};
  write_atomically(image, path, OIIO::TypeDesc::UINT32);
}

void write_float_image(uint32_t width, uint32_t height, const float* values,
                       const std::vector<std::string>& names, const std::filesystem::path& path) {
  check_image_path(path, true, "this output");
  if (names.empty() || names.size() > 4) fail(path, "1 to 4 channels");
  const int channels = int(names.size());
  OIIO::ImageBuf image = image_from_rows(width, height, values, OIIO::TypeDesc::FLOAT, channels,
                                         sizeof(float) * names.size());
  image.specmod().channelnames = names;
  write_atomically(image, path, OIIO::TypeDesc::FLOAT);
}

void write_float_image(const Framebuffer& framebuffer, const std::filesystem::path& path,
                       const std::vector<std::string>& names, uint32_t attachment) {
  check_image_path(path, true, "this output");
  if (names.empty() || names.size() > 4) fail(path, "1 to 4 channels");
  OIIO::ImageBuf rgba = image_from_rows(framebuffer, framebuffer.color_data(attachment),
                                        OIIO::TypeDesc::FLOAT, 4, sizeof(glm::vec4));
  OIIO::ImageBuf image = OIIO::ImageBufAlgo::channels(rgba, int(names.size()), {}, {}, names);
  write_atomically(image, path, OIIO::TypeDesc::FLOAT);
}

namespace {

constexpr const char* kCaptionFont = "DejaVuSans";
constexpr int kCaptionFontSize = 14;
// Below 8 pixels DejaVu Sans's lower case is no longer legible.
constexpr int kMinCaptionFontSize = 8;

// Baselines 1.25 font sizes apart: DejaVu Sans reaches 0.93 of the size above the
// baseline and 0.24 below, so consecutive lines keep a gap.
int line_pitch(int font_size) {
  return (5 * font_size + 2) / 4;
}

// Where `text` draws in the caption font, relative to the left end of its baseline.
OIIO::ROI caption_extent(const std::string& text, int font_size) {
  const OIIO::ROI extent = OIIO::ImageBufAlgo::text_size(text, font_size, kCaptionFont);
  if (!extent.defined()) throw Error("cannot find the font DejaVu Sans (fonts-dejavu-core)");
  return extent;
}

// text_size leaves the extent inverted when no glyph loads (bytes that are not UTF-8).
bool has_ink(const OIIO::ROI& extent) {
  return extent.xend > extent.xbegin;
}

int caption_width(const std::string& text, int font_size) {
  const OIIO::ROI extent = caption_extent(text, font_size);
  return has_ink(extent) ? extent.width() : 0;
}

// The end of the UTF-8 character that starts at `start`.
size_t next_character(const std::string& text, size_t start) {
  size_t end = start + 1;
  while (end < text.size() && (uint8_t(text[end]) & 0xC0) == 0x80) ++end;
  return end;
}

}  // namespace

CaptionLayout layout_caption(const std::string& caption, uint32_t width) {
  std::vector<std::string> words;
  for (size_t start = 0; start < caption.size();) {
    const size_t begin = caption.find_first_not_of(" \t\r\n", start);
    if (begin == std::string::npos) break;
    const size_t end = std::min(caption.find_first_of(" \t\r\n", begin), caption.size());
    words.push_back(caption.substr(begin, end - begin));
    start = end;
  }
  CaptionLayout layout{kCaptionFontSize, {}};
  const auto fits = [&](const std::string& text) {
    return caption_width(text, layout.font_size) <= int64_t(width);
  };
  while (layout.font_size > kMinCaptionFontSize && !std::all_of(words.begin(), words.end(), fits))
    --layout.font_size;
  std::string line;
  for (const std::string& word : words) {
    const std::string joined = line.empty() ? word : line + " " + word;
    if (fits(joined)) {
      line = joined;
      continue;
    }
    if (!line.empty()) layout.lines.push_back(line);
    line = word;
    while (!fits(line)) {
      size_t piece = 0;
      for (size_t end = next_character(line, 0); end < line.size() && fits(line.substr(0, end));
           end = next_character(line, end))
        piece = end;
      if (piece == 0)
        throw Error("caption \"" + printable(caption) + "\": its character \"" +
                    printable(line.substr(0, next_character(line, 0))) + "\" is wider than " +
                    std::to_string(width) + " pixels at the smallest font size, " +
                    std::to_string(kMinCaptionFontSize));
      layout.lines.push_back(line.substr(0, piece));
      line.erase(0, piece);
    }
  }
  if (!line.empty()) layout.lines.push_back(line);
  return layout;
}

void write_contact_sheet(const std::vector<ContactSheetEntry>& entries,
                         const std::filesystem::path& path, uint32_t columns, uint32_t cell) {
  if (entries.empty()) fail(path, "a contact sheet needs at least one image");
  if (columns == 0) fail(path, "a contact sheet needs at least one column");
  // kCaptionGap: from the figure to its caption's ink; kCaptionPadding: below the ink.
  constexpr int kMargin = 8, kCaptionGap = 6, kCaptionPadding = 4;
  const int cell_width = int(cell);

  // Each caption's lines with their extents, and the ink's top and bottom relative to the
  // first baseline, as text_size measures them.
  struct SetCaption {
    CaptionLayout layout;
    std::vector<OIIO::ROI> extents;
    int top = 0, bottom = 0;
  };
  std::vector<SetCaption> captions;
  for (const ContactSheetEntry& entry : entries) {
    SetCaption set;
    try {
      set.layout = layout_caption(entry.caption, cell);
    } catch (const Error& error) {
      fail(path, error.what());
    }
    const int pitch = line_pitch(set.layout.font_size);
    for (size_t i = 0; i < set.layout.lines.size(); ++i) {
      const OIIO::ROI extent = caption_extent(set.layout.lines[i], set.layout.font_size);
      set.extents.push_back(extent);
      if (!has_ink(extent)) continue;
      set.top = std::min(set.top, int(i) * pitch + extent.ybegin);
      set.bottom = std::max(set.bottom, int(i) * pitch + extent.yend);
    }
    captions.push_back(std::move(set));
  }
  // A row's captions share their first baseline, below the tallest first line, and the
  // row is as tall as the caption reaching lowest.
  const size_t rows = (entries.size() + columns - 1) / columns;
  std::vector<int> row_top(rows + 1, kMargin), ascent(rows, 0), caption_height(rows, 0);
  for (size_t i = 0; i < captions.size(); ++i)
    ascent[i / columns] = std::max(ascent[i / columns], -captions[i].top);
  for (size_t i = 0; i < captions.size(); ++i)
    caption_height[i / columns] =
        std::max(caption_height[i / columns], ascent[i / columns] + captions[i].bottom);
  for (size_t row = 0; row < rows; ++row)
    row_top[row + 1] =
        row_top[row] + int(cell) + kCaptionGap + caption_height[row] + kCaptionPadding + kMargin;

  const int width = int(columns) * (cell_width + kMargin) + kMargin;
  OIIO::ImageBuf sheet(OIIO::ImageSpec(width, row_top[rows], 3, OIIO::TypeDesc::FLOAT));
  const float background[3] = {0.12f, 0.12f, 0.12f};
  OIIO::ImageBufAlgo::fill(sheet, background);
  const float text_color[3] = {0.95f, 0.95f, 0.95f};
  for (size_t i = 0; i < entries.size(); ++i) {
    const int x = kMargin + int(i % columns) * (cell_width + kMargin);
    const int y = row_top[i / columns];
    OIIO::ImageBuf image(entries[i].image.string());
    if (!image.read(0, 0, true, OIIO::TypeDesc::FLOAT))
      fail(entries[i].image, "cannot read the image: " + image.geterror());
    const OIIO::ImageBuf rgb = OIIO::ImageBufAlgo::channels(image, 3, {0, 1, 2});
    const OIIO::ImageBuf thumbnail = OIIO::ImageBufAlgo::fit(
        rgb, "", 0.0f, "letterbox", false, OIIO::ROI(0, cell_width, 0, int(cell), 0, 1, 0, 3));
    OIIO::ImageBufAlgo::paste(sheet, x, y, 0, 0, thumbnail);
    const SetCaption& caption = captions[i];
    const int first_baseline = y + int(cell) + kCaptionGap + ascent[i / columns];
    for (size_t line = 0; line < caption.layout.lines.size(); ++line) {
      // Each line starts its ink at the cell's left edge.
      const OIIO::ROI& extent = caption.extents[line];
      if (!has_ink(extent)) continue;
      if (!OIIO::ImageBufAlgo::render_text(
              sheet, x - extent.xbegin,
              first_baseline + int(line) * line_pitch(caption.layout.font_size),
              caption.layout.lines[line], caption.layout.font_size, kCaptionFont, text_color))
        fail(path, "cannot draw the caption: " + sheet.geterror());
    }
  }
  write_atomically(sheet, path, OIIO::TypeDesc::UINT8);
}

void write_text_file(const std::filesystem::path& path, const std::string& text) {
  write_through_temporary(path, "file", [&](const std::filesystem::path& temporary) {
    std::ofstream out(temporary, std::ios::binary);
    out << text;
    out.close();
    return out ? std::string() : std::string("the write failed");
  });
}

}  // namespace shadelab::scene
