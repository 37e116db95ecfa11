// check_image FILE X Y R G B        the 8-bit pixel at image (X, Y) is (R, G, B), give or take 1
// check_image FILE X Y --not R G B  it is anything else
// Exit status 0 when it holds, 1 otherwise (with the pixel found), 2 for bad arguments.
#include <OpenImageIO/imagebuf.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <string>

int main(int argc, char** argv) {
  const bool negate = argc == 8 && std::string(argv[4]) == "--not";
  if (argc != 7 && !negate) {
    std::fprintf(stderr, "usage: %s FILE X Y [--not] R G B\n", argv[0]);
    return 2;
  }
  const int x = std::atoi(argv[2]), y = std::atoi(argv[3]);
  const int first = negate ? 5 : 4;
  const std::array<int, 3> expected{std::atoi(argv[first]), std::atoi(argv[first + 1]),
                                    std::atoi(argv[first + 2])};
  OIIO::ImageBuf image(argv[1]);
  if (!image.read(0, 0, true, OIIO::TypeDesc::UINT8)) {
    std::fprintf(stderr, "%s: %s\n", argv[1], image.geterror().c_str());
    return 1;
  }
  if (x < 0 || y < 0 || x >= image.spec().width || y >= image.spec().height) {
    std::fprintf(stderr, "%s: pixel (%d, %d) is outside the %dx%d image\n", argv[1], x, y,
                 image.spec().width, image.spec().height);
    return 1;
  }
  std::array<unsigned char, 4> pixel{};
  image.get_pixels(OIIO::ROI(x, x + 1, y, y + 1, 0, 1, 0, 3), OIIO::TypeDesc::UINT8, pixel.data());
  bool same = true;
  for (int c = 0; c < 3; ++c) same = same && std::abs(int(pixel[c]) - expected[c]) <= 1;
  if (same != negate) return 0;
  std::fprintf(stderr, "%s: pixel (%d, %d) is (%d, %d, %d), expected %s(%d, %d, %d)\n", argv[1], x,
               y, pixel[0], pixel[1], pixel[2], negate ? "anything but " : "", expected[0],
               expected[1], expected[2]);
  return 1;
}
