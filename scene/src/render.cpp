// Rendering a scene: meshes built once, one draw per object with its shader from the
// registry, and the output variables written from the same framebuffer or, for what only
// a shader sees (normals, barycentrics, the provoking vertex, 1/w), from a second render
// of the scene with a debugging view; the interpolation error traces the whole frame.
#include "shadelab/scene/render.h"

#include <algorithm>
#include <array>
#include <bit>
#include <functional>

#include "shadelab/core/memory_budget.h"
#include "shadelab/core/types.h"
#include "shadelab/mesh/load_mesh.h"
#include "shadelab/mesh/procedural.h"
#include "shadelab/scene/image_io.h"
#include "shadelab/shaders/debug_views.h"

namespace shadelab::scene {

Mesh build_mesh(const MeshSpec& spec, const MeshLoadOptions& options) {
  switch (spec.kind) {
    case MeshSpec::Kind::File:
      return load_mesh(spec.file, options);
    case MeshSpec::Kind::Cube:
      return make_cube(spec.size);
    case MeshSpec::Kind::Sphere:
      return make_uv_sphere(spec.radius, spec.stacks, spec.slices);
    case MeshSpec::Kind::Torus:
      return make_torus(spec.major_radius, spec.minor_radius, spec.rings, spec.sides);
    case MeshSpec::Kind::Plane:
      return make_plane(spec.width, spec.depth, spec.subdivisions_x, spec.subdivisions_z);
    case MeshSpec::Kind::Inline: {
      Mesh mesh;
      mesh.positions = spec.positions;
      mesh.normals = spec.normals;
      for (size_t v = mesh.normals.size() / 3; v < spec.positions.size() / 3; ++v)
        mesh.normals.insert(mesh.normals.end(), {0.0f, 0.0f, 1.0f});
      mesh.indices = spec.indices;
      if (mesh.indices.empty())
        for (uint32_t v = 0; v < spec.positions.size() / 3; ++v) mesh.indices.push_back(v);
      return mesh;
    }
  }
  throw Error("unknown mesh kind");
}

shaders::ShadingUniforms object_uniforms(const Scene& scene, const SceneObject& object) {
  shaders::ShadingUniforms uniforms = shaders::make_shading_uniforms(
      scene.camera.view * object.model, scene.camera.projection, object.shader.normal_matrix);
  uniforms.light = scene.light;
  uniforms.material = object.material;
  uniforms.terms = object.shader.terms;
  uniforms.gooch = object.shader.gooch;
  return uniforms;
}

namespace {

bool wants_output(const Scene& scene, AovKind kind) {
  return std::ranges::any_of(scene.outputs.aovs,
                             [kind](const AovRequest& aov) { return aov.kind == kind; });
}

}  // namespace

FramebufferLayout scene_framebuffer_layout(const Scene& scene) {
  return {.color_attachments = 1,
          .samples = scene.samples,
          .depth = true,
          .primitive_id = true,
          .draw_id = true,
          .overdraw = wants_output(scene, AovKind::Overdraw),
          .quad_masks = wants_output(scene, AovKind::QuadCoverage) ||
                        wants_output(scene, AovKind::HelperMask)};
}

SceneMeshes build_meshes(const Scene& scene) {
  // The memory budget covers the whole scene: its framebuffer first (refused before any
  // mesh loads), then each mesh with what the ones before it hold.
  const FramebufferLayout layout = scene_framebuffer_layout(scene);
  uint64_t in_use = Framebuffer::bytes_needed(scene.width, scene.height, layout);
  check_memory_budget(
      in_use, scene.source + ": " + Framebuffer::describe(scene.width, scene.height, layout));
  SceneMeshes meshes;
  meshes.meshes.reserve(scene.objects.size());
  for (const SceneObject& object : scene.objects) {
    MeshLoadOptions options = scene.mesh_loading;
    options.memory_in_use = in_use;
    try {
      meshes.meshes.push_back(build_mesh(object.mesh, options));
      const Mesh& mesh = meshes.meshes.back();
      in_use += mesh_bytes(mesh.vertex_count(), mesh.triangle_count());
      check_memory_budget(in_use, "with " + object.name + ".mesh, the scene");
    } catch (const Error& error) {
      // A mesh file's error already names the file; a procedural one names its parameter.
      throw Error(scene.source + ": " + object.name + ".mesh: " + error.what());
    }
  }
  return meshes;
}

namespace {

// The scene's and then the object's qualifier overrides that name one of `program`'s
// varyings (the pipeline applies them in order, so the object's win).
std::vector<QualifierOverride> qualifier_overrides(const Scene& scene, const SceneObject& object,
                                                   const ShaderProgram& program) {
  std::vector<QualifierOverride> overrides;
  const std::span<const Varying> varyings = program.varyings();
  for (const auto* list : {&scene.qualifiers, &object.shader.qualifiers})
    for (const auto& [name, qualifier] : *list)
      for (uint32_t i = 0; i < varyings.size(); ++i)
        if (name == varyings[i].name) overrides.push_back({i, qualifier});
  return overrides;
}

bool declares(const ShaderProgram& program, const std::string& name) {
  for (const Varying& varying : program.varyings())
    if (name == varying.name) return true;
  return false;
}

// A qualifier override must name a varying some shader declares: a typo must not be
// silently ignored.
void check_qualifier_names(const Scene& scene, const std::vector<const ShaderProgram*>& programs) {
  for (const auto& [name, qualifier] : scene.qualifiers) {
    bool declared = false;
    for (const ShaderProgram* program : programs) declared = declared || declares(*program, name);
    if (!declared)
      throw Error(scene.source + ": pipeline.qualifiers." + name +
                  ": no shader in the scene declares a varying of that name");
  }
  for (size_t i = 0; i < programs.size(); ++i)
    for (const auto& [name, qualifier] : scene.objects[i].shader.qualifiers)
      if (!declares(*programs[i], name))
        throw Error(scene.source + ": " + scene.objects[i].name + ".shader.qualifiers." + name +
                    ": shader " + programs[i]->name() + " declares no varying of that name");
}

// The scene drawn with debugging view `view` over a background of zeros, for an output
// variable a shader computes.
RenderResult render_view(const Scene& scene, Renderer& renderer, SceneMeshes& meshes,
                         const ShaderRegistry& registry, const Progress& progress,
                         const char* view) {
  if (progress) progress(std::string("output variable: ") + view);
  Scene view_scene = scene;
  view_scene.background = glm::vec4(0.0f);
  return render_scene(view_scene, renderer, meshes, registry, {}, view);
}

// Per-pixel uint8 masks widened to the uint32 channel an EXR holds.
std::vector<uint32_t> widen(const uint8_t* masks, size_t count) {
  return std::vector<uint32_t>(masks, masks + count);
}

void check_vertex_ids_exact(const Scene& scene, const SceneMeshes& meshes) {
  for (size_t i = 0; i < meshes.meshes.size(); ++i)
    if (meshes.meshes[i].vertex_count() > shaders::ProvokingVertexShader::kExactVertexIds)
      throw Error(scene.source + ": " + scene.objects[i].name + ": " +
                  std::to_string(meshes.meshes[i].vertex_count()) +
                  " vertices; outputs.aovs.provoking_vertex is exact up to 2^24 (16777216)");
}

}  // namespace

PipelineState object_state(const Scene& scene, const SceneObject& object,
                           const ShaderProgram& program) {
  PipelineState state = scene.pipeline;
  state.topology = object.topology;
  state.primitive_restart = object.primitive_restart;
  state.qualifier_overrides = qualifier_overrides(scene, object, program);
  program.adjust_state(state);
  return state;
}

const Mesh& object_mesh(SceneMeshes& meshes, size_t index, const ShaderProgram& program) {
  if (!program.needs_corner_barycentrics()) return meshes.meshes.at(index);
  // Only the objects drawn so: another object's mesh may be no list to unweld.
  meshes.unwelded.resize(meshes.meshes.size());
  Mesh& unwelded = meshes.unwelded.at(index);
  if (unwelded.positions.empty()) unwelded = unweld(meshes.meshes.at(index));
  return unwelded;
}

std::vector<const ShaderProgram*> object_programs(const Scene& scene,
                                                  const ShaderRegistry& registry,
                                                  std::string_view shader_override) {
  std::vector<const ShaderProgram*> programs;
  for (const SceneObject& object : scene.objects) {
    try {
      programs.push_back(&registry.get(shader_override.empty() ? registry_name(object.shader)
                                                               : std::string(shader_override)));
    } catch (const Error& error) {
      throw Error(scene.source + ": " + object.name + ".shader: " + error.what());
    }
  }
  if (shader_override.empty()) check_qualifier_names(scene, programs);
  // The corner barycentrics come from unwelding the mesh's triangles as a list.
  for (size_t i = 0; i < scene.objects.size(); ++i) {
    const SceneObject& object = scene.objects[i];
    const bool list = object.topology == Topology::TriangleList &&
                      !object.primitive_restart.fixed_index && !object.primitive_restart.index;
    if (programs[i]->needs_corner_barycentrics() && !list)
      throw Error(scene.source + ": " + object.name + ".shader: " + programs[i]->name() +
                  " reads corner barycentrics, which need a triangle list without restarts");
  }
  return programs;
}

RenderResult render_scene(const Scene& scene, Renderer& renderer, SceneMeshes& meshes,
                          const ShaderRegistry& registry, const Progress& progress,
                          std::string_view shader_override, const TraceRequest* trace,
                          bool resolve) {
  if (meshes.meshes.size() != scene.objects.size())
    throw Error(scene.source + ": the meshes were built for another scene");
  // Every name is looked up before anything is drawn, so a bad name costs no render.
  const std::vector<const ShaderProgram*> programs =
      object_programs(scene, registry, shader_override);

  RenderResult result{
      Framebuffer(scene.width, scene.height, scene_framebuffer_layout(scene)), {}, {}, {}, {}};
  renderer.clear(result.framebuffer, {.color = scene.background,
                                      .depth = 1.0f,
                                      .primitive_id = kNoPrimitive,
                                      .draw_id = kNoDraw,
                                      .fragment_counts = true});
  for (size_t i = 0; i < scene.objects.size(); ++i) {
    const SceneObject& object = scene.objects[i];
    const ShaderProgram& program = *programs[i];
    if (progress) progress(object.name + ": " + program.name());
    const Mesh& mesh = object_mesh(meshes, i, program);
    const std::vector<VertexAttribute> attributes = mesh.attributes();
    DrawTrace* draw_trace = nullptr;
    if (trace) draw_trace = &result.traces.emplace_back(DrawTrace{*trace, {}});
    const DrawStatistics statistics = program.draw(
        renderer, result.framebuffer, object_state(scene, object, program),
        indexed_draw(attributes, mesh.indices), object_uniforms(scene, object), draw_trace);
    result.per_object.push_back(statistics);
    result.statistics += statistics;
  }
  if (resolve && result.framebuffer.samples() > 1)
    result.framebuffer = result.framebuffer.resolved();
  return result;
}

namespace {

// Renders the scene once per band of rows with that band traced, and hands each band's
// render to `visit`. A traced fragment takes a few hundred bytes; bands of 2^16 pixels keep
// a band's traces near 100 MB at a few fragments per pixel, helpers included.
void for_each_traced_band(const Scene& scene, Renderer& renderer, SceneMeshes& meshes,
                          const ShaderRegistry& registry, const Progress& progress,
                          const std::string& what,
                          const std::function<void(const RenderResult&)>& visit) {
  constexpr uint32_t kTracedPixelsPerBand = 1u << 16;
  const uint32_t rows = std::clamp(kTracedPixelsPerBand / scene.width, 1u, scene.height);
  for (uint32_t first_row = 0; first_row < scene.height; first_row += rows) {
    const uint32_t last_row = std::min(scene.height, first_row + rows) - 1;
    if (progress)
      progress(what + ": rows " + std::to_string(first_row) + " to " + std::to_string(last_row));
    const TraceRequest band{{0, int32_t(first_row), int32_t(scene.width) - 1, int32_t(last_row)}};
    visit(render_scene(scene, renderer, meshes, registry, {}, {}, &band));
  }
}

// Where a trace's component c was interpolated, in its pixel.
std::array<float, 2> site_position(const FragmentTrace& f, size_t c) {
  int sample = -1;
  if (f.site[c] == InterpolationSite::Centroid) sample = f.centroid_sample;
  if (f.site[c] == InterpolationSite::Sample) sample = f.sample_id;
  if (sample < 0) return {0.5f, 0.5f};
  const SampleTrace& at = f.samples[size_t(sample)];
  return {at.x - float(f.x), at.y - float(f.y)};
}

// A fragment's centroid as SampleView::centroid holds it.
uint32_t centroid_of(const FragmentTrace& f) {
  uint32_t covered = 0;
  for (size_t s = 0; s < f.samples.size(); ++s) covered |= f.samples[s].covered ? 1u << s : 0u;
  const uint32_t all = f.samples.empty() ? 0u : (1u << f.samples.size()) - 1u;
  return covered == 0 || covered == all ? 0u : uint32_t(std::countr_zero(covered)) + 1u;
}

}  // namespace

InterpolationError measure_interpolation_error(const Scene& scene, Renderer& renderer,
                                               SceneMeshes& meshes, const ShaderRegistry& registry,
                                               const Progress& progress) {
  std::vector<std::vector<std::string>> component_names;
  for (const ShaderProgram* program : object_programs(scene, registry))
    component_names.push_back(varying_component_names(program->varyings()));
  InterpolationError result;
  result.width = scene.width;
  result.height = scene.height;
  const size_t pixels = size_t(scene.width) * scene.height;
  result.max_error.assign(pixels, 0.0f);
  result.max_ulps.assign(pixels, 0.0f);
  const auto measure = [&](const RenderResult& render) {
    for (size_t object = 0; object < render.traces.size(); ++object) {
      for (const FragmentTrace& fragment : render.traces[object].fragments) {
        if (fragment.helper || fragment.varyings.empty()) continue;
        ++result.fragments;
        const ExactReference reference = exact_reference(fragment);
        const size_t pixel = size_t(fragment.y) * scene.width + size_t(fragment.x);
        for (size_t c = 0; c < reference.error.size(); ++c) {
          const double error = reference.error[c];
          const int64_t ulps = reference.error_ulps[c];
          result.max_error[pixel] = std::max(result.max_error[pixel], float(error));
          result.max_ulps[pixel] = std::max(result.max_ulps[pixel], float(ulps));
          const auto here = [&] {
            return InterpolationErrorAt{error,
                                        ulps,
                                        fragment.x,
                                        fragment.y,
                                        object,
                                        fragment.primitive_id,
                                        component_names[object][c]};
          };
          // Strictly larger: the first fragment in draw and primitive order keeps a tie.
          if (error > result.largest_error.error) result.largest_error = here();
          if (ulps > result.largest_ulps.ulps) result.largest_ulps = here();
        }
      }
    }
  };
  for_each_traced_band(scene, renderer, meshes, registry, progress, "interpolation error", measure);
  return result;
}

SampleView measure_samples(const Scene& scene, Renderer& renderer, SceneMeshes& meshes,
                           const ShaderRegistry& registry, const Progress& progress) {
  SampleView view;
  view.width = scene.width;
  view.height = scene.height;
  const size_t pixels = size_t(scene.width) * scene.height;
  view.coverage.assign(pixels, 0u);
  view.centroid.assign(pixels, kNoVertex);
  view.position.assign(2 * pixels, -1.0f);
  const auto measure = [&](const RenderResult& render) {
    // Traces come in draw order, then primitive order: the last fragment written to a
    // sample of the pixel is the visible one.
    for (const DrawTrace& draw : render.traces) {
      for (const FragmentTrace& f : draw.fragments) {
        const size_t pixel = size_t(f.y) * scene.width + size_t(f.x);
        for (size_t s = 0; s < f.samples.size(); ++s)
          view.coverage[pixel] |= f.samples[s].written ? 1u << s : 0u;
        if (f.samples.empty() && f.written) view.coverage[pixel] |= 1u;
        if (!f.written) continue;
        view.centroid[pixel] = centroid_of(f);
        view.position[2 * pixel] = view.position[2 * pixel + 1] = -1.0f;
        for (size_t c = 0; c < f.site.size(); ++c) {
          if (f.site[c] == InterpolationSite::None) continue;
          const std::array<float, 2> at = site_position(f, c);
          view.position[2 * pixel] = at[0];
          view.position[2 * pixel + 1] = at[1];
          break;
        }
      }
    }
  };
  for_each_traced_band(scene, renderer, meshes, registry, progress, "samples", measure);
  return view;
}

RenderResult render_and_write(const Scene& scene, Renderer& renderer,
                              const std::filesystem::path* color_path,
                              const ShaderRegistry& registry, const Progress& progress) {
  const std::filesystem::path* color = color_path;
  std::filesystem::path scene_color;
  if (!color && scene.outputs.color) {
    scene_color = *scene.outputs.color;
    color = &scene_color;
  }
  // Every output is checked before the first is written: a bad one leaves no others.
  if (color) check_image_path(*color, false, "colour");
  for (const AovRequest& aov : scene.outputs.aovs)
    check_image_path(aov.path, true,
                     aov.kind == AovKind::Depth         ? "depth"
                     : aov.kind == AovKind::PrimitiveId ? "the primitive id"
                                                        : "this output variable");
  // The views the output variables draw with, looked up before anything is drawn.
  for (const AovKind kind : {AovKind::Barycentrics, AovKind::ScreenBarycentrics})
    if (wants_output(scene, kind))
      object_programs(scene, registry,
                      kind == AovKind::Barycentrics ? "barycentric" : "screen-barycentric");
  SceneMeshes meshes = build_meshes(scene);
  if (wants_output(scene, AovKind::ProvokingVertex)) check_vertex_ids_exact(scene, meshes);
  RenderResult result = render_scene(scene, renderer, meshes, registry, progress);
  if (color)
    write_color_image(result.framebuffer, *color, scene.outputs.encoding, scene.outputs.scale);
  const Framebuffer& framebuffer = result.framebuffer;
  const uint32_t width = scene.width, height = scene.height;
  std::optional<SampleView> samples;
  for (const AovRequest& aov : scene.outputs.aovs) {
    switch (aov.kind) {
      case AovKind::Depth:
        write_depth_image(framebuffer, aov.path);
        break;
      case AovKind::PrimitiveId:
        write_primitive_id_image(framebuffer, aov.path);
        break;
      case AovKind::Overdraw:
        write_uint_image(width, height, framebuffer.overdraw_data(), "count", aov.path);
        break;
      case AovKind::QuadCoverage:
        write_uint_image(width, height,
                         widen(framebuffer.quad_coverage_data(), framebuffer.pixel_count()).data(),
                         "mask", aov.path);
        break;
      case AovKind::HelperMask:
        write_uint_image(width, height,
                         widen(framebuffer.helper_mask_data(), framebuffer.pixel_count()).data(),
                         "mask", aov.path);
        break;
      case AovKind::Normal:
      case AovKind::Barycentrics:
      case AovKind::ScreenBarycentrics: {
        const char* view = aov.kind == AovKind::Normal         ? "normal"
                           : aov.kind == AovKind::Barycentrics ? "barycentric"
                                                               : "screen-barycentric";
        RenderResult pass = render_view(scene, renderer, meshes, registry, progress, view);
        if (aov.kind == AovKind::Normal) {
          // The view encodes n as n / 2 + 1/2 for display; the output holds n itself.
          glm::vec4* pixels = pass.framebuffer.color_data();
          for (size_t p = 0; p < pass.framebuffer.pixel_count(); ++p)
            if (pass.framebuffer.primitive_id_data()[p] != kNoPrimitive)
              pixels[p] = glm::vec4(glm::vec3(pixels[p]) * 2.0f - 1.0f, pixels[p].a);
        }
        write_float_image(pass.framebuffer, aov.path,
                          aov.kind == AovKind::Normal
                              ? std::vector<std::string>{"N.x", "N.y", "N.z"}
                              : std::vector<std::string>{"b0", "b1", "b2"});
        break;
      }
      case AovKind::InverseW: {
        const RenderResult pass =
            render_view(scene, renderer, meshes, registry, progress, "inverse-w");
        write_float_image(pass.framebuffer, aov.path, {"inv_w"});
        break;
      }
      case AovKind::ProvokingVertex: {
        const RenderResult pass =
            render_view(scene, renderer, meshes, registry, progress, "provoking-vertex");
        std::vector<uint32_t> ids(pass.framebuffer.pixel_count(), kNoVertex);
        for (size_t p = 0; p < ids.size(); ++p)
          if (pass.framebuffer.primitive_id_data()[p] != kNoPrimitive)
            ids[p] = uint32_t(pass.framebuffer.color_data()[p].r);
        write_uint_image(width, height, ids.data(), "id", aov.path);
        break;
      }
      case AovKind::SampleCoverage:
      case AovKind::InterpolationPosition:
      case AovKind::CentroidSample: {
        if (!samples) samples = measure_samples(scene, renderer, meshes, registry, progress);
        if (aov.kind == AovKind::SampleCoverage)
          write_uint_image(width, height, samples->coverage.data(), "mask", aov.path);
        else if (aov.kind == AovKind::CentroidSample)
          write_uint_image(width, height, samples->centroid.data(), "sample", aov.path);
        else
          write_float_image(width, height, samples->position.data(), {"x", "y"}, aov.path);
        break;
      }
      case AovKind::InterpolationError: {
        if (!result.interpolation_error)
          result.interpolation_error =
              measure_interpolation_error(scene, renderer, meshes, registry, progress);
        const InterpolationError& error = *result.interpolation_error;
        std::vector<float> channels(2 * error.max_error.size());
        for (size_t p = 0; p < error.max_error.size(); ++p) {
          channels[2 * p] = error.max_error[p];
          channels[2 * p + 1] = error.max_ulps[p];
        }
        write_float_image(width, height, channels.data(), {"error", "ulps"}, aov.path);
        break;
      }
    }
  }
  return result;
}

}  // namespace shadelab::scene
