#include "image_output.h"

#include <OpenImageIO/imageio.h>

#include "shadelab/pipeline/types.h"

namespace shadelab::tools {

void write_color_image(const Framebuffer& framebuffer, const std::string& path,
                       uint32_t attachment) {
  auto output = OIIO::ImageOutput::create(path);
  if (!output) throw Error("cannot write image '" + path + "': " + OIIO::geterror());
  const OIIO::ImageSpec spec(
      int(framebuffer.width()), int(framebuffer.height()), 4,
      path.ends_with(".exr") ? OIIO::TypeDesc::FLOAT : OIIO::TypeDesc::UINT8);
  if (!output->open(path, spec))
    throw Error("cannot write image '" + path + "': " + output->geterror());
  // Start at the top row (window row height - 1) and step downwards: a negative y stride.
  const auto* top_row = reinterpret_cast<const std::byte*>(
      framebuffer.color_data(attachment) + framebuffer.index(0, framebuffer.height() - 1));
  const OIIO::stride_t pixel_stride = sizeof(glm::vec4);
  const OIIO::stride_t row_stride = -OIIO::stride_t(pixel_stride * framebuffer.width());
  if (!output->write_image(OIIO::TypeDesc::FLOAT, top_row, pixel_stride, row_stride) ||
      !output->close())
    throw Error("cannot write image '" + path + "': " + output->geterror());
}

}  // namespace shadelab::tools
