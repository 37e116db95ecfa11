// Scene files: JSON (docs/scene-format.md) read into a validated Scene.
// Takes: the file's text, the folder mesh paths are relative to, and `--set key=value`
// overrides. Produces: a Scene whose every field was checked.
// Guarantees: an unknown key, a wrong type, a value out of range or a non-finite number
// is a shadelab::Error whose one-line message names the file and the key path, e.g.
// "scene.json: lights[0].Ld: expected 3 numbers".
#pragma once

#include <filesystem>
#include <span>
#include <string>
#include <string_view>

#include "shadelab/api.h"
#include "shadelab/scene/scene.h"

SHADELAB_API_BEGIN

namespace shadelab::scene {

// Reads and parses `file`; relative mesh paths resolve against the file's folder.
// `overrides` are "key.path=value" strings applied to the JSON before it is parsed: the
// value is JSON when it parses as JSON, a string otherwise (`pipeline.provoking=first`).
Scene load_scene(const std::filesystem::path& file, std::span<const std::string> overrides = {});

// The same from text; `source` names it in messages.
Scene parse_scene(std::string_view text, const std::string& source,
                  const std::filesystem::path& base_folder,
                  std::span<const std::string> overrides = {});

}  // namespace shadelab::scene

SHADELAB_API_END
