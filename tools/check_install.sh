#!/usr/bin/env bash
# The installed package, as a program that links shadelab sees it (CI runs this after the
# test suite). In a scratch folder (default: build/install-check):
#   1. builds the libraries and the command line as shared objects from a copy of the
#      source tree, installs them into a prefix there, and deletes the copy and its build,
#      so that nothing below can use them;
#   2. checks the installed headers are exactly the API (tests/install/installed_headers.txt),
#      so no stage's internals leak back, and the exported symbols: the public API, none of a
#      library's internals;
#   3. configures tests/install/ against the prefix: the pipeline alone loads the pipeline
#      alone and drags in no Embree, OpenImageIO or Assimp, and every installed header
#      compiles on its own; runs its pipeline-only program and checks what it needs at run
#      time; builds the same program with pkg-config's flags;
#   4. builds examples/ out of the tree against the prefix and runs their tests (each
#      checks its image), then renders with the installed command and the example plugin,
#      and renders the whole gallery with it from the installed scenes and assets.
set -euo pipefail
cd "$(dirname "$0")/.."
work="$(realpath -m "${1:-build/install-check}")"
prefix="$work/prefix"
jobs="$(nproc)"
rm -rf "$work"
mkdir -p "$work"

echo "== install-check: shared build into $prefix =="
# The tracked files only: what a clone holds.
git ls-files -z | tar --null -T - -cf - | (mkdir -p "$work/source" && tar -xf - -C "$work/source")
# -O1: this checks the package's shape, not its speed, and it compiles the libraries and
# the command a second time, after the test builds.
cmake -S "$work/source" -B "$work/build" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_CXX_FLAGS_RELEASE="-O1 -DNDEBUG" -DBUILD_SHARED_LIBS=ON \
  -DSHADELAB_BUILD_TESTS=OFF -DSHADELAB_BUILD_BENCH=OFF -DSHADELAB_BUILD_EXAMPLES=OFF \
  -DCMAKE_INSTALL_PREFIX="$prefix" > "$work/configure.log"
cmake --build "$work/build" --parallel "$jobs"
cmake --install "$work/build" > "$work/install.log"
rm -rf "$work/source" "$work/build"
libdir="$(dirname "$(find "$prefix" -name 'libshadelab_pipeline.so' | head -n 1)")"

echo "== install-check: the installed headers =="
installed="$(cd "$prefix/include" && find shadelab -name '*.h' | LC_ALL=C sort)"
if ! diff -u tests/install/installed_headers.txt - <<< "$installed"; then
  echo "the installed headers (+) differ from tests/install/installed_headers.txt (-)"; exit 1
fi
echo "$(wc -l <<< "$installed") headers installed, as listed"

echo "== install-check: exported symbols =="
exported="$(nm -D --defined-only -C "$libdir/libshadelab_mesh.so")"
grep -q "shadelab::load_mesh" <<< "$exported" || { echo "libshadelab_mesh.so does not export load_mesh"; exit 1; }
if grep -q "shadelab::detail::check_obj" <<< "$exported"; then
  echo "libshadelab_mesh.so exports an internal function (shadelab::detail::check_obj)"; exit 1
fi
echo "libshadelab_mesh.so: $(wc -l <<< "$exported") symbols, load_mesh exported, internals hidden"
exported="$(nm -D --defined-only -C "$libdir/libshadelab_pipeline.so")"
grep -q "shadelab::Renderer::draw" <<< "$exported" || { echo "libshadelab_pipeline.so does not export Renderer::draw"; exit 1; }
for internal in "shadelab::ThreadPool::" "shadelab::FragmentStage<" "shadelab::clip_triangle" "shadelab::run_primitive_stage"; do
  if grep -qF "$internal" <<< "$exported"; then
    echo "libshadelab_pipeline.so exports a stage's internals ($internal)"; exit 1
  fi
done
echo "libshadelab_pipeline.so: $(wc -l <<< "$exported") symbols, Renderer exported, the stages hidden"

echo "== install-check: a program against the package =="
cmake -S tests/install -B "$work/consumer" -G Ninja -DCMAKE_PREFIX_PATH="$prefix" | grep -E "links|headers"
cmake --build "$work/consumer" --parallel "$jobs"
LD_LIBRARY_PATH="$libdir" "$work/consumer/pipeline_only"
if LD_LIBRARY_PATH="$libdir" ldd "$work/consumer/pipeline_only" | grep -E -i "embree|OpenImageIO|assimp"; then
  echo "a program of the pipeline alone needs the libraries above at run time"; exit 1
fi

echo "== install-check: pkg-config =="
flags="$(PKG_CONFIG_PATH="$libdir/pkgconfig" pkg-config --cflags --libs shadelab)"
# shellcheck disable=SC2086 # the flags are words
g++ tests/install/pipeline_only.cpp -o "$work/pipeline_only_pkg_config" $flags
LD_LIBRARY_PATH="$libdir" "$work/pipeline_only_pkg_config"

echo "== install-check: the examples out of the tree =="
cmake -S examples -B "$work/examples" -G Ninja -DCMAKE_PREFIX_PATH="$prefix" > "$work/examples.log"
cmake --build "$work/examples" --parallel "$jobs"
LD_LIBRARY_PATH="$libdir" ctest --test-dir "$work/examples" --output-on-failure
cat > "$work/toon.json" <<'SCENE'
{"resolution": [64, 64],
 "camera": {"eye": [0, 0, 3], "target": [0, 0, 0], "fovy": 40},
 "objects": [{"mesh": {"procedural": "sphere", "stacks": 32, "slices": 32},
              "shader": {"name": "example.toon"}}]}
SCENE
LD_LIBRARY_PATH="$libdir" "$prefix/bin/shadelab" render "$work/toon.json" -o "$work/toon.png" \
  --plugin "$work/examples/libexample_toon_plugin.so"
# The sphere's centre faces the light at the eye: Kd * Ld * 1 = 0.8 -> 204.
"$work/examples/example_check_image" "$work/toon.png" 32 32 204 204 204
echo "== install-check: the gallery from the installed scenes and assets =="
LD_LIBRARY_PATH="$libdir" "$prefix/bin/shadelab" gallery -o "$work/gallery" > "$work/gallery.log"
scenes="$(find "$prefix/share/shadelab/scenes/gallery" -name '*.json' | wc -l)"
figures="$(find "$work/gallery" -name '*.png' ! -name contact-sheet.png | wc -l)"
if [ "$scenes" -lt 30 ] || [ "$figures" -ne "$scenes" ] || [ ! -s "$work/gallery/contact-sheet.png" ]; then
  echo "the installed gallery: $figures figures and a contact sheet expected from $scenes scenes"; exit 1
fi
echo "$figures figures and the contact sheet, from $prefix/share/shadelab"
echo "install-check: passed"
