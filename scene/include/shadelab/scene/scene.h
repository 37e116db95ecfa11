// A scene as a scene file describes it (docs/scene-format.md), parsed and validated:
// objects (a mesh, a model transform, a material, a shader), one camera, one point light,
// pipeline state, resolution, threads and outputs. Everything here is plain data; the
// scene file's conventions (glm::lookAt and glm::perspective, cookbook uniform names) are
// resolved into matrices and ShadingUniforms fields while parsing, so rendering does not
// re-read any of it.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <glm/mat4x4.hpp>
#include <glm/vec4.hpp>

#include "shadelab/api.h"
#include "shadelab/core/state.h"
#include "shadelab/mesh/load_mesh.h"
#include "shadelab/shaders/lighting.h"

SHADELAB_API_BEGIN

namespace shadelab::scene {

// Where an object's triangles come from: a mesh file, a built-in procedural mesh with
// its parameters (mesh/include/shadelab/mesh/procedural.h), or vertices and indices
// written in the scene file.
struct MeshSpec {
  enum class Kind { File, Cube, Sphere, Torus, Plane, Inline };
  Kind kind = Kind::Sphere;
  std::filesystem::path file;  // Kind::File: resolved against the scene file's folder
  float size = 1.0f;           // cube edge length
  float radius = 1.0f;         // sphere
  uint32_t stacks = 32, slices = 32;
  float major_radius = 1.0f, minor_radius = 0.35f;  // torus
  uint32_t rings = 48, sides = 24;
  float width = 1.0f, depth = 1.0f;  // plane
  uint32_t subdivisions_x = 1, subdivisions_z = 1;
  // Kind::Inline: xyz per vertex, the normals (0, 0, 1) unless given, and the elements in
  // the object's topology (each vertex in order unless given).
  std::vector<float> positions, normals;
  std::vector<uint32_t> indices;
};

// Which shading model, and how it is evaluated. The registry name of the shader is built
// from these (shader_registry.h): "phong.per-vertex.two-sided.flat" and so on.
enum class Evaluation { PerVertex, PerFragment };

struct ShaderSpec {
  std::string name = "phong";            // a model (diffuse, phong, gooch) or a debug view
  std::optional<Evaluation> evaluation;  // models that have both: per-fragment when absent
  bool two_sided = false;
  bool flat = false;  // per-vertex models: the colour varying is flat
  shaders::LightingTerms terms;
  shaders::GoochParameters gooch;
  shaders::NormalMatrixMode normal_matrix = shaders::NormalMatrixMode::InverseTranspose;
  // Run-time qualifier overrides by varying name for this object's draw; they win over
  // the scene's pipeline.qualifiers.
  std::vector<std::pair<std::string, Qualifier>> qualifiers;
};

struct SceneObject {
  std::string name;  // for messages; "objects[i]" when the file gives none
  MeshSpec mesh;
  // How the mesh's indices make primitives: a mesh file's and a procedural mesh's are
  // triangle lists, an inline mesh's whatever it was written as.
  Topology topology = Topology::TriangleList;
  PrimitiveRestart primitive_restart;
  glm::mat4 model{1.0f};
  shaders::PhongMaterial material;
  ShaderSpec shader;
};

struct Camera {
  glm::mat4 view{1.0f};
  glm::mat4 projection{1.0f};
};

// Arbitrary output variables a render can write besides the colour image.
enum class AovKind {
  Depth,                  // window depth (float), the depth buffer
  PrimitiveId,            // gl_PrimitiveID of the visible fragment (uint32)
  Normal,                 // eye-space unit normal of the visible fragment (float xyz)
  Barycentrics,           // perspective-correct barycentrics (float xyz)
  ScreenBarycentrics,     // screen-space (noperspective) barycentrics (float xyz)
  ProvokingVertex,        // gl_VertexID of the visible fragment's provoking vertex (uint32)
  InverseW,               // gl_FragCoord.w of the visible fragment, the interpolated 1/w (float)
  Overdraw,               // fragments the rasterizer generated at the pixel, every draw (uint32)
  QuadCoverage,           // which lanes of the visible fragment's 2x2 quad are covered (uint32)
  HelperMask,             // which lanes of that quad ran as helper invocations (uint32)
  InterpolationError,     // the largest interpolation error at the pixel, absolute and in ulps
  SampleCoverage,         // which samples a fragment reached (uint32, bit s: sample s)
  InterpolationPosition,  // where the visible fragment's varyings were interpolated (float xy)
  CentroidSample,         // the visible fragment's centroid: 0 the centre, s + 1 sample s (uint32)
};

// The provoking_vertex output where no fragment was drawn.
inline constexpr uint32_t kNoVertex = 0xFFFFFFFFu;

struct AovRequest {
  AovKind kind;
  std::filesystem::path path;
};

// How colours become 8-bit pixels: linear (the stored value, clamped and rounded) unless
// sRGB encoding is asked for.
enum class ColorEncoding { Linear, Srgb };

struct Outputs {
  std::optional<std::filesystem::path> color;
  ColorEncoding encoding = ColorEncoding::Linear;
  float scale = 1.0f;  // multiplies the colour before encoding (1/8 shows 8 overdraw layers)
  std::vector<AovRequest> aovs;
};

struct Scene {
  std::string source;   // the scene file, for messages
  std::string caption;  // what the figure shows (the gallery labels images with it)
  uint32_t width = 512, height = 512;
  uint32_t samples = 1;    // per pixel: 1, 2, 4 or 8; images are of the resolved framebuffer
  uint32_t threads = 0;    // 0: one per hardware thread
  uint32_t tile_size = 0;  // 0: the renderer's default
  glm::vec4 background{0.0f, 0.0f, 0.0f, 1.0f};
  Camera camera;
  shaders::PointLight light;  // position in eye space
  // The draw state every object shares; depth testing is on unless the file turns it off.
  PipelineState pipeline;
  // Run-time qualifier overrides by varying name, applied to every object whose shader
  // declares a varying of that name.
  std::vector<std::pair<std::string, Qualifier>> qualifiers;
  std::vector<SceneObject> objects;
  Outputs outputs;
  // Shader plugins the objects' shaders may come from (scene/plugin.h), relative to the
  // scene file's folder.
  std::vector<std::filesystem::path> plugins;
  // How the objects' mesh files load: folders their references may reach, the import's
  // time limit. The program sets it (the CLI's --allow-references, --import-time-limit),
  // never the scene file: a downloaded file must not grant itself access to more files.
  // build_meshes fills in memory_in_use.
  MeshLoadOptions mesh_loading;
};

}  // namespace shadelab::scene

SHADELAB_API_END
