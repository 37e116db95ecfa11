// Image files with OpenImageIO: framebuffers are copied bottom row last into an ImageBuf
// (a negative row stride), converted there (scale, clamp, sRGB) with ImageBufAlgo, and
// written to a temporary file that is renamed into place.
#include "shadelab/scene/image_io.h"

#include <atomic>
#include <fstream>
#include <system_error>

#include <unistd.h>

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>

#include "shadelab/pipeline/types.h"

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

void write_contact_sheet(const std::vector<ContactSheetEntry>& entries,
                         const std::filesystem::path& path, uint32_t columns, uint32_t cell) {
  if (entries.empty()) fail(path, "a contact sheet needs at least one image");
  constexpr int kCaptionHeight = 44, kMargin = 8, kFontSize = 14;
  const int cell_width = int(cell), cell_height = int(cell) + kCaptionHeight;
  const int rows = int((entries.size() + columns - 1) / columns);
  const int width = int(columns) * (cell_width + kMargin) + kMargin;
  const int height = rows * (cell_height + kMargin) + kMargin;
  OIIO::ImageBuf sheet(OIIO::ImageSpec(width, height, 3, OIIO::TypeDesc::FLOAT));
  const float background[3] = {0.12f, 0.12f, 0.12f};
  OIIO::ImageBufAlgo::fill(sheet, background);
  const float text_color[3] = {0.95f, 0.95f, 0.95f};
  for (size_t i = 0; i < entries.size(); ++i) {
    const int x = kMargin + int(i % columns) * (cell_width + kMargin);
    const int y = kMargin + int(i / columns) * (cell_height + kMargin);
    OIIO::ImageBuf image(entries[i].image.string());
    if (!image.read(0, 0, true, OIIO::TypeDesc::FLOAT))
      fail(entries[i].image, "cannot read the image: " + image.geterror());
    const OIIO::ImageBuf rgb = OIIO::ImageBufAlgo::channels(image, 3, {0, 1, 2});
    const OIIO::ImageBuf thumbnail = OIIO::ImageBufAlgo::fit(
        rgb, "", 0.0f, "letterbox", false, OIIO::ROI(0, cell_width, 0, int(cell), 0, 1, 0, 3));
    OIIO::ImageBufAlgo::paste(sheet, x, y, 0, 0, thumbnail);
    // Captions wrap at the cell's width, one word at a time, over at most two lines.
    std::string lines, line;
    int line_count = 1;
    for (size_t start = 0; start < entries[i].caption.size();) {
      size_t end = entries[i].caption.find(' ', start);
      if (end == std::string::npos) end = entries[i].caption.size();
      const std::string word = entries[i].caption.substr(start, end - start);
      const std::string candidate = line.empty() ? word : line + " " + word;
      const OIIO::ROI size = OIIO::ImageBufAlgo::text_size(candidate, kFontSize, "DejaVuSans");
      if (!size.defined()) fail(path, "cannot find the font DejaVu Sans (fonts-dejavu-core)");
      if (size.width() > cell_width && !line.empty() && line_count < 2) {
        lines += line + "\n";
        line = word;
        ++line_count;
      } else {
        line = candidate;
      }
      start = end + 1;
    }
    lines += line;
    if (!OIIO::ImageBufAlgo::render_text(sheet, x, y + int(cell) + kFontSize + 4, lines, kFontSize,
                                         "DejaVuSans", text_color))
      fail(path, "cannot draw the caption: " + sheet.geterror());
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
