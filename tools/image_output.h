// Writes a framebuffer's colour attachment as an image file (PNG, EXR, ... by extension)
// with OpenImageIO, top row first as image files expect (GL's row 0 is the bottom).
#pragma once

#include <string>

#include "shadelab/pipeline/framebuffer.h"

namespace shadelab::tools {

// Throws shadelab::Error naming the file when it cannot be written.
void write_color_image(const Framebuffer& framebuffer, const std::string& path,
                       uint32_t attachment = 0);

}  // namespace shadelab::tools
