// Rendering a Scene: each object is one draw, in the file's order, into one framebuffer
// (colour, depth, primitive id) cleared to the scene's background. Takes: a Scene, a
// Renderer, the shader registry. Produces: the framebuffer, the draws' statistics, and
// the scene's arbitrary output variables on request.
// Guarantees: the same scene gives the same bits for every thread count and tile size
// (the pipeline's guarantee); each draw's gl_PrimitiveID counts from 0 as in GL.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "shadelab/api.h"
#include "shadelab/mesh/mesh.h"
#include "shadelab/pipeline/renderer.h"
#include "shadelab/scene/scene.h"
#include "shadelab/scene/shader_registry.h"

SHADELAB_API_BEGIN

namespace shadelab::scene {

// The mesh an object's MeshSpec describes (loaded with `options`, or generated).
Mesh build_mesh(const MeshSpec& spec, const MeshLoadOptions& options = {});

// The framebuffer a render of the scene draws into: colour, depth, primitive and draw
// ids, and the fragment counts when the scene's outputs ask for them.
FramebufferLayout scene_framebuffer_layout(const Scene& scene);

// The ShadingUniforms of `object` seen through `scene`'s camera and light.
shaders::ShadingUniforms object_uniforms(const Scene& scene, const SceneObject& object);

// The scene's meshes, built once, in object order; a render can reuse them. Building them
// checks the memory budget for the scene's framebuffer, then for each mesh with what the
// framebuffer and the meshes before it hold; the mesh files load with scene.mesh_loading.
struct SceneMeshes {
  std::vector<Mesh> meshes;    // as loaded
  std::vector<Mesh> unwelded;  // each built on first use by a shader that needs it
};
SceneMeshes build_meshes(const Scene& scene);

// The draw state of `object` drawn with `program`: the scene's pipeline state, the
// qualifier overrides (the scene's, then the object's) that name one of the program's
// varyings, and the state the program asks for.
PipelineState object_state(const Scene& scene, const SceneObject& object,
                           const ShaderProgram& program);

// The mesh object `index` is drawn with by `program`: as loaded, or unwelded (built on
// first use) when the program reads per-corner barycentrics.
const Mesh& object_mesh(SceneMeshes& meshes, size_t index, const ShaderProgram& program);

// The programs of the scene's objects, every name looked up (and every qualifier override
// checked) before anything is drawn; `shader_override` replaces every object's shader.
std::vector<const ShaderProgram*> object_programs(const Scene& scene,
                                                  const ShaderRegistry& registry,
                                                  std::string_view shader_override = {});

// Where a frame's largest interpolation error is.
struct InterpolationErrorAt {
  double error = 0;      // |float path - double reference|
  int64_t ulps = 0;      // that distance in float ulps
  int32_t x = 0, y = 0;  // window pixel (y up)
  size_t object = 0;     // index in Scene::objects
  uint32_t primitive_id = 0;
  std::string component;  // "eye_normal.y"
};

// Every fragment of a frame measured against its exact reference (core/trace.h): the
// varyings recomputed in double precision from the set-up vertices' values and the exact
// barycentrics. Per pixel, the largest error of any component of any fragment shaded
// there, helper invocations aside (they colour no pixel).
struct InterpolationError {
  uint32_t width = 0, height = 0;
  std::vector<float> max_error;  // per pixel, window rows (row 0 the bottom); 0 where none
  std::vector<float> max_ulps;   // the same in ulps (as float: exact below 2^24)
  uint64_t fragments = 0;        // fragments measured
  InterpolationErrorAt largest_error, largest_ulps;  // the frame's two maxima
};

// Where a frame's fragments reached and were interpolated, sample by sample, from a traced
// render as measure_interpolation_error takes it. Per pixel, window rows (row 0 the bottom):
//   coverage: bit s set where some fragment was written to sample s (a single-sample
//     frame's bit 0 where one was written);
//   centroid: where the visible fragment (the last one written to any of the pixel's
//     samples) has its centroid: 0 at the centre (it covers every sample, or the frame has
//     one), s + 1 at sample s; kNoVertex where nothing was drawn;
//   position: where its first varying that is not flat was interpolated, in the pixel
//     ((0.5, 0.5) the centre), two floats a pixel; -1 where nothing was drawn or every
//     varying is flat.
struct SampleView {
  uint32_t width = 0, height = 0;
  std::vector<uint32_t> coverage, centroid;
  std::vector<float> position;
};

struct RenderResult {
  // Colour 0, depth, primitive id, draw id; the fragment counts when the scene's outputs ask
  // for them. Resolved to one sample per pixel (Framebuffer::resolved()) when the scene has
  // several.
  Framebuffer framebuffer;
  DrawStatistics statistics;  // summed over the draws
  std::vector<DrawStatistics> per_object;
  std::vector<DrawTrace> traces;  // per object, when the render traced pixels
  // When the scene's outputs ask for interpolation_error.
  std::optional<InterpolationError> interpolation_error;
};

// Called with a line of progress per draw ("objects[2] bunny: phong.per-vertex").
using Progress = std::function<void(std::string_view)>;

// The frame-wide exact reference: the scene rendered with every pixel traced, in bands of
// rows that bound the memory the traces take, and every fragment's varyings compared with
// their double-precision values. A frame of F fragments costs about a render plus F
// traced fragments (a few hundred bytes and a microsecond each).
InterpolationError measure_interpolation_error(
    const Scene& scene, Renderer& renderer, SceneMeshes& meshes,
    const ShaderRegistry& registry = ShaderRegistry::built_in(), const Progress& progress = {});

// The frame's SampleView, from the scene rendered with every pixel traced, in bands.
SampleView measure_samples(const Scene& scene, Renderer& renderer, SceneMeshes& meshes,
                           const ShaderRegistry& registry = ShaderRegistry::built_in(),
                           const Progress& progress = {});

// Renders with the scene's shaders; `shader_override` (a registry name) replaces every
// object's shader, which is how the normal and barycentric outputs are rendered.
// `trace`: trace these pixels in every draw (RenderResult::traces). `resolve` false keeps a
// multisample framebuffer's samples (the cross-check compares them one by one).
RenderResult render_scene(const Scene& scene, Renderer& renderer, SceneMeshes& meshes,
                          const ShaderRegistry& registry = ShaderRegistry::built_in(),
                          const Progress& progress = {}, std::string_view shader_override = {},
                          const TraceRequest* trace = nullptr, bool resolve = true);

// Renders and writes the scene's outputs: the colour image (`color_path` when given,
// else the scene's) and every requested output variable. Returns the main render.
RenderResult render_and_write(const Scene& scene, Renderer& renderer,
                              const std::filesystem::path* color_path = nullptr,
                              const ShaderRegistry& registry = ShaderRegistry::built_in(),
                              const Progress& progress = {});

}  // namespace shadelab::scene

SHADELAB_API_END
