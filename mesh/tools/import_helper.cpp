// shadelab-import: the program load_mesh runs each mesh import in (mesh/src/isolated_import.h),
// so that a file that crashes or hangs Assimp takes this process down, not the caller.
#include "isolated_import.h"

int main(int argc, char** argv) {
  return shadelab::detail::import_helper_main(argc, argv);
}
