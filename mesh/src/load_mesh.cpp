// load_mesh (load_mesh.h): reads the file, checks its structure (file_checks.h) and its
// declared size against the memory budget, then imports it, in the helper process unless
// asked not to (isolated_import.h): Assimp running only triangulation and validation
// (neither reorders faces), then the scene flattened into one Mesh: node order, node
// transforms, OBJ's vertex sharing restored by merging bit-identical corners, area-
// weighted normals where the file has none, and a final validation.
#include "shadelab/mesh/load_mesh.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include <assimp/DefaultIOSystem.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <assimp/Importer.hpp>
#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>
#include <glm/mat4x4.hpp>
#include <glm/matrix.hpp>

#include "file_checks.h"
#include "isolated_import.h"
#include "shadelab/core/memory_budget.h"

namespace shadelab {
namespace {

using detail::fail;

enum class Format { Obj, Ply, Gltf, Glb };

std::optional<Format> format_of(const std::filesystem::path& path) {
  std::string extension = path.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return char(std::tolower(c)); });
  if (extension == ".obj") return Format::Obj;
  if (extension == ".ply") return Format::Ply;
  if (extension == ".gltf") return Format::Gltf;
  if (extension == ".glb") return Format::Glb;
  return std::nullopt;
}

std::string read_file(const std::filesystem::path& path, const std::string& name) {
  std::error_code error;
  const std::filesystem::file_status status = std::filesystem::status(path, error);
  if (status.type() == std::filesystem::file_type::not_found) fail(name, "no such file");
  if (error) fail(name, "cannot be accessed: ", error.message());
  if (!std::filesystem::is_regular_file(status)) fail(name, "is not a regular file");
  const uintmax_t size = std::filesystem::file_size(path, error);
  if (error) fail(name, "cannot be read: ", error.message());
  if (size == 0) fail(name, "is empty");
  std::ifstream in(path, std::ios::binary);
  std::string bytes(size_t(size), '\0');
  if (!in.read(bytes.data(), std::streamsize(bytes.size()))) fail(name, "cannot be read");
  return bytes;
}

detail::FileFacts check_file(Format format, std::string_view bytes, const std::string& name) {
  switch (format) {
    case Format::Obj:
      return detail::check_obj(bytes, name);
    case Format::Ply:
      return detail::check_ply(bytes, name);
    case Format::Gltf:
      return detail::check_gltf(bytes, name);
    case Format::Glb:
      return detail::check_glb(bytes, name);
  }
  fail(name, "unknown format");
}

// Assimp's messages can span lines; load_mesh's are one line.
std::string one_line(std::string text) {
  std::replace(text.begin(), text.end(), '\n', ' ');
  while (!text.empty() && text.back() == ' ') text.pop_back();
  return text;
}

glm::dmat4 to_glm(const aiMatrix4x4& m) {
  glm::dmat4 result;  // glm is column-major; aiMatrix4x4's [row][column]
  for (int row = 0; row < 4; ++row)
    for (int column = 0; column < 4; ++column) result[column][row] = double(m[row][column]);
  return result;
}

// One mesh as a node places it.
struct Instance {
  uint32_t mesh;
  glm::dmat4 transform;
  std::string node;
};

// The scene's meshes in node order (depth first, parent first, children in order), each
// with the node's global transform. An explicit stack: node depth is the file's to choose.
std::vector<Instance> instances_in_node_order(const aiScene& scene, const std::string& name) {
  std::vector<Instance> instances;
  std::vector<std::pair<const aiNode*, glm::dmat4>> stack = {{scene.mRootNode, glm::dmat4(1.0)}};
  while (!stack.empty()) {
    const auto [node, parent] = stack.back();
    stack.pop_back();
    const glm::dmat4 global = parent * to_glm(node->mTransformation);
    for (uint32_t i = 0; i < node->mNumMeshes; ++i) {
      if (node->mMeshes[i] >= scene.mNumMeshes)
        fail(name, "node '", node->mName.C_Str(), "' names mesh ", node->mMeshes[i], " of ",
             scene.mNumMeshes);
      instances.push_back({node->mMeshes[i], global, node->mName.C_Str()});
    }
    for (uint32_t child = node->mNumChildren; child-- > 0;)
      stack.emplace_back(node->mChildren[child], global);
  }
  return instances;
}

// Marks a vertex whose normal load_mesh computes: a NaN pattern, which no file normal can
// have once they are checked finite.
constexpr uint32_t kNoNormal = 0xFFFFFFFFu;

bool needs_normal(const Mesh& mesh, size_t vertex) {
  return std::bit_cast<uint32_t>(mesh.normals[3 * vertex]) == kNoNormal;
}

// Appends one instance: positions and normals (transformed unless the transform is the
// identity), or kNoNormal where the mesh has none; its triangles, offset.
void append_instance(Mesh& out, const aiMesh& mesh, const Instance& instance,
                     uint64_t memory_in_use, const std::string& name) {
  const uint64_t base = out.vertex_count();
  if (base + mesh.mNumVertices > kMaxMeshVertices)
    fail(name, "more than ", kMaxMeshVertices, " vertices, the limit");
  if (uint64_t(out.triangle_count()) + mesh.mNumFaces > kMaxMeshTriangles)
    fail(name, "more than ", kMaxMeshTriangles, " triangles, the limit");
  if (mesh.mNumVertices > 0 && !mesh.mVertices)
    fail(name, "mesh ", instance.mesh, " has no positions");
  // Nodes can name one mesh any number of times: the copies are counted before they are made.
  check_memory_budget(
      memory_in_use +
          mesh_bytes(base + mesh.mNumVertices, uint64_t(out.triangle_count()) + mesh.mNumFaces),
      name + ": node '" + instance.node + "' brings the mesh to " +
          std::to_string(base + mesh.mNumVertices) + " vertices and " +
          std::to_string(uint64_t(out.triangle_count()) + mesh.mNumFaces) + " triangles, which");

  const bool identity = instance.transform == glm::dmat4(1.0);
  const glm::dmat3 linear(instance.transform);
  const bool linear_identity = linear == glm::dmat3(1.0);
  const double determinant = glm::determinant(linear);
  if (!identity && !(std::isfinite(determinant) && determinant != 0))
    fail(name, "node '", instance.node, "' has a singular transform (determinant ", determinant,
         ")");
  const glm::dmat3 normal_matrix =
      linear_identity ? glm::dmat3(1.0) : glm::transpose(glm::inverse(linear));

  for (uint32_t v = 0; v < mesh.mNumVertices; ++v) {
    const aiVector3D& p = mesh.mVertices[v];
    if (!(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z)))
      fail(name, "mesh ", instance.mesh, " vertex ", v, " has a non-finite position (", p.x, ", ",
           p.y, ", ", p.z, ")");
    if (identity) {
      out.positions.insert(out.positions.end(), {p.x, p.y, p.z});
    } else {
      const glm::dvec4 world = instance.transform * glm::dvec4(p.x, p.y, p.z, 1.0);
      out.positions.insert(out.positions.end(), {float(world.x), float(world.y), float(world.z)});
    }
    if (!mesh.mNormals) {
      const float none = std::bit_cast<float>(kNoNormal);
      out.normals.insert(out.normals.end(), {none, none, none});
      continue;
    }
    const aiVector3D& n = mesh.mNormals[v];
    if (!(std::isfinite(n.x) && std::isfinite(n.y) && std::isfinite(n.z)))
      fail(name, "mesh ", instance.mesh, " vertex ", v, " has a non-finite normal (", n.x, ", ",
           n.y, ", ", n.z, ")");
    if (linear_identity) {
      out.normals.insert(out.normals.end(), {n.x, n.y, n.z});
    } else {
      // A zero normal (a file's degenerate vertex) stays zero rather than becoming NaN.
      glm::dvec3 world = normal_matrix * glm::dvec3(n.x, n.y, n.z);
      if (const double length = glm::length(world); length > 0) world /= length;
      out.normals.insert(out.normals.end(), {float(world.x), float(world.y), float(world.z)});
    }
  }

  // A mirroring transform turns counter-clockwise triangles clockwise; glTF specifies
  // the swap that restores them.
  const bool mirrored = determinant < 0;
  for (uint32_t f = 0; f < mesh.mNumFaces; ++f) {
    const aiFace& face = mesh.mFaces[f];
    if (face.mNumIndices != 3)
      fail(name, "mesh ", instance.mesh, " face ", f, " has ", face.mNumIndices,
           " corners after triangulation; points and lines are not supported");
    for (uint32_t corner = 0; corner < 3; ++corner) {
      const uint32_t index = face.mIndices[mirrored && corner > 0 ? 3 - corner : corner];
      if (index >= mesh.mNumVertices)
        fail(name, "mesh ", instance.mesh, " face ", f, " has vertex index ", index,
             " but the mesh has ", mesh.mNumVertices, " vertices");
      out.indices.push_back(uint32_t(base + index));
    }
  }
}

// Merges vertices whose position and normal (or kNoNormal) bits are identical, keeping
// the first of each in order; indices follow.
Mesh merge_identical_vertices(const Mesh& mesh) {
  using Key = std::array<uint32_t, 6>;
  struct KeyHash {
    size_t operator()(const Key& key) const {
      uint64_t hash = 0x9E3779B97F4A7C15ull;
      for (uint32_t word : key) hash = (hash ^ word) * 0x100000001B3ull;
      return size_t(hash ^ (hash >> 29));
    }
  };
  std::unordered_map<Key, uint32_t, KeyHash> first_of;
  first_of.reserve(mesh.vertex_count());
  std::vector<uint32_t> merged_index(mesh.vertex_count());
  Mesh merged;
  for (size_t v = 0; v < mesh.vertex_count(); ++v) {
    Key key;
    for (size_t k = 0; k < 3; ++k) {
      key[k] = std::bit_cast<uint32_t>(mesh.positions[3 * v + k]);
      key[3 + k] = std::bit_cast<uint32_t>(mesh.normals[3 * v + k]);
    }
    const auto [found, inserted] = first_of.try_emplace(key, merged.vertex_count());
    if (inserted) {
      merged.positions.insert(merged.positions.end(), &mesh.positions[3 * v],
                              &mesh.positions[3 * v] + 3);
      merged.normals.insert(merged.normals.end(), &mesh.normals[3 * v], &mesh.normals[3 * v] + 3);
    }
    merged_index[v] = found->second;
  }
  merged.indices.reserve(mesh.indices.size());
  for (uint32_t index : mesh.indices) merged.indices.push_back(merged_index[index]);
  return merged;
}

// Area-weighted normals for the vertices marked kNoNormal (see load_mesh.h).
void compute_missing_normals(Mesh& mesh) {
  bool any = false;
  for (size_t v = 0; v < mesh.vertex_count() && !any; ++v) any = needs_normal(mesh, v);
  if (!any) return;
  std::vector<glm::dvec3> sum(mesh.vertex_count(), glm::dvec3(0.0));
  auto position = [&](uint32_t v) {
    return glm::dvec3(mesh.positions[3 * size_t(v)], mesh.positions[3 * size_t(v) + 1],
                      mesh.positions[3 * size_t(v) + 2]);
  };
  for (size_t t = 0; t < mesh.triangle_count(); ++t) {
    const uint32_t* corner = &mesh.indices[3 * t];
    const glm::dvec3 a = position(corner[0]), b = position(corner[1]), c = position(corner[2]);
    const glm::dvec3 weighted = glm::cross(b - a, c - a);  // |.| = twice the area
    for (int k = 0; k < 3; ++k) sum[corner[k]] += weighted;
  }
  for (size_t v = 0; v < mesh.vertex_count(); ++v) {
    if (!needs_normal(mesh, v)) continue;
    const double length = glm::length(sum[v]);
    const glm::dvec3 normal =
        length > 0 && std::isfinite(length) ? sum[v] / length : glm::dvec3(0, 1, 0);
    for (int k = 0; k < 3; ++k) mesh.normals[3 * v + k] = float(normal[k]);
  }
}

// The guarantees of load_mesh.h, checked on the result.
void validate(const Mesh& mesh, const std::string& name) {
  if (mesh.triangle_count() == 0) fail(name, "has no triangles");
  for (size_t i = 0; i < mesh.positions.size(); ++i)
    if (!std::isfinite(mesh.positions[i]) || !std::isfinite(mesh.normals[i]))
      fail(name, "vertex ", i / 3, " is not finite after its node's transform");
  for (size_t i = 0; i < mesh.indices.size(); ++i)
    if (mesh.indices[i] >= mesh.vertex_count())
      fail(name, "index ", i, " is ", mesh.indices[i], " but the mesh has ", mesh.vertex_count(),
           " vertices");
}

// The folders a model's references may lie in: its own and those the caller allows.
class ReferenceFolders {
 public:
  ReferenceFolders(const std::filesystem::path& model,
                   const std::vector<std::filesystem::path>& also_allowed,
                   const std::string& name) {
    const std::optional<std::filesystem::path> resolved = resolve(model);
    if (!resolved) fail(name, "the model's folder cannot be resolved");
    folders_.push_back(resolved->parent_path());
    for (const std::filesystem::path& folder : also_allowed) {
      const std::optional<std::filesystem::path> allowed = resolve(folder);
      if (!allowed)
        fail(name, "the allowed reference folder ", printable(folder.string(), 400),
             " cannot be resolved");
      folders_.push_back(*allowed);
    }
  }

  // `file` absolute, with `..` and links resolved as far as it exists; none when that fails
  // (a folder that cannot be searched, a loop of links).
  static std::optional<std::filesystem::path> resolve(const std::filesystem::path& file) {
    std::error_code error;
    const std::filesystem::path absolute = std::filesystem::absolute(file, error);
    if (error) return std::nullopt;
    std::filesystem::path resolved = std::filesystem::weakly_canonical(absolute, error);
    if (error) return std::nullopt;
    return resolved;
  }

  // Inside a folder: the folder is a prefix of the path, component by component.
  bool contain(const std::filesystem::path& resolved) const {
    for (const std::filesystem::path& folder : folders_) {
      const auto [folder_end, unused] =
          std::mismatch(folder.begin(), folder.end(), resolved.begin(), resolved.end());
      if (folder_end == folder.end() || folder == folder.root_path()) return true;
    }
    return false;
  }

 private:
  std::vector<std::filesystem::path> folders_;
};

constexpr const char* kOutsideTheFolder =
    "which is outside the model's folder: load_mesh reads only files beside the model unless "
    "allowed (MeshLoadOptions::reference_folders, shadelab --allow-references)";

// The name Assimp's glTF importer opens a reference by: the model's name up to its last
// separator, then the reference (glTFCommon::getCurrentAssetDir, Buffer::Read).
std::string gltf_reference_name(const std::string& model, const std::string& reference) {
  return model.substr(0, model.find_last_of("/\\") + 1) + reference;
}

// Before the import, so that the error names the field and the URI as the file spells it;
// the import's confinement sees only the decoded name Assimp opens.
void check_gltf_references(const std::vector<detail::GltfReference>& references,
                           const ReferenceFolders& folders, const std::string& name) {
  for (const detail::GltfReference& reference : references) {
    const std::string file = gltf_reference_name(name, reference.path);
    const std::optional<std::filesystem::path> resolved = ReferenceFolders::resolve(file);
    if (!resolved || !folders.contain(*resolved))
      fail(name, reference.field, " '", printable(reference.uri), "' names ",
           printable(resolved ? resolved->string() : file, 400), ", ", kOutsideTheFolder);
  }
}

// Assimp's file access, confined to the reference folders: Assimp opens whatever a model
// names (glTF buffer URIs, an OBJ's mtllib), `../` and absolute paths included. A file
// outside them is neither opened nor reported as existing, and the first such reference is
// kept for the error load_mesh then raises. Assimp 5.2.5 opens glTF URIs as spelt, so the
// names it makes of them are replaced by those of the decoded URIs.
class ConfinedIOSystem : public Assimp::DefaultIOSystem {
 public:
  ConfinedIOSystem(const ReferenceFolders& folders, const std::string& name,
                   const std::vector<detail::GltfReference>& references)
      : folders_(folders) {
    for (const detail::GltfReference& reference : references)
      decoded_.emplace(gltf_reference_name(name, reference.uri),
                       gltf_reference_name(name, reference.path));
  }

  bool Exists(const char* file) const override {
    const std::string decoded = decode(file);
    return allowed(decoded) && Assimp::DefaultIOSystem::Exists(decoded.c_str());
  }
  Assimp::IOStream* Open(const char* file, const char* mode) override {
    const std::string decoded = decode(file);
    if (!allowed(decoded)) return nullptr;
    return Assimp::DefaultIOSystem::Open(decoded.c_str(), mode);
  }
  const std::optional<std::string>& refused() const { return refused_; }

 private:
  std::string decode(const char* file) const {
    const auto found = decoded_.find(file);
    return found == decoded_.end() ? std::string(file) : found->second;
  }

  bool allowed(const std::string& file) const {
    const std::optional<std::filesystem::path> resolved = ReferenceFolders::resolve(file);
    if (resolved && folders_.contain(*resolved)) return true;
    if (!refused_) refused_ = file;
    return false;
  }

  ReferenceFolders folders_;
  std::unordered_map<std::string, std::string> decoded_;
  mutable std::optional<std::string> refused_;
};

// Everything after the checks: Assimp's import and the flattening into one Mesh.
Mesh import_checked(const ReferenceFolders& folders, Format format, const detail::FileFacts& facts,
                    const MeshLoadOptions& options, const std::string& name) {
  // Triangulation keeps each polygon's triangles in its place; validation turns the index
  // and structure errors the checks cannot see into errors. Nothing else: every other
  // step may renumber or reorder (load_mesh.h).
  Assimp::Importer importer;
  auto* files = new ConfinedIOSystem(folders, name, facts.references);  // the importer owns it
  importer.SetIOHandler(files);
  const aiScene* scene =
      importer.ReadFile(name, aiProcess_Triangulate | aiProcess_ValidateDataStructure);
  if (files->refused()) fail(name, "refers to ", *files->refused(), ", ", kOutsideTheFolder);
  if (!scene) {
    const std::string error = importer.GetErrorString();
    if (error.find("bad_alloc") != std::string::npos)
      fail(name, "the import ran out of memory (Assimp: ", one_line(error), ")");
    // Assimp drops glTF faces whose indices are out of range, and then finds none left.
    const bool gltf = format == Format::Gltf || format == Format::Glb;
    if (gltf && error.find("has no faces") != std::string::npos)
      fail(name, "Assimp: ", one_line(error), " (it drops faces whose indices are out of range)");
    fail(name, "Assimp: ", one_line(error));
  }
  if ((scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE) || !scene->mRootNode || scene->mNumMeshes == 0)
    fail(name, "has no meshes");

  // Every face the file has must have arrived, as n - 2 triangles per n-gon.
  uint64_t triangles = 0;
  for (uint32_t m = 0; m < scene->mNumMeshes; ++m) triangles += scene->mMeshes[m]->mNumFaces;
  if (format == Format::Gltf || format == Format::Glb) {
    if (scene->mNumMeshes != facts.primitive_triangles.size())
      fail(name, "Assimp made ", scene->mNumMeshes, " meshes of the file's ",
           facts.primitive_triangles.size(), " primitives");
    for (uint32_t m = 0; m < scene->mNumMeshes; ++m)
      if (scene->mMeshes[m]->mNumFaces != facts.primitive_triangles[m])
        fail(name, "primitive ", m, " (in meshes[].primitives[] order) has ",
             facts.primitive_triangles[m], " triangles but Assimp read ",
             scene->mMeshes[m]->mNumFaces, " (it drops faces with out-of-range indices)");
  } else if (triangles != facts.triangles) {
    fail(name, "the faces make ", facts.triangles, " triangles but Assimp read ", triangles);
  }

  Mesh mesh;
  for (const Instance& instance : instances_in_node_order(*scene, name))
    append_instance(mesh, *scene->mMeshes[instance.mesh], instance, options.memory_in_use, name);
  if (format == Format::Obj) mesh = merge_identical_vertices(mesh);
  compute_missing_normals(mesh);
  validate(mesh, name);
  return mesh;
}

}  // namespace

Mesh load_mesh(const std::filesystem::path& path, const MeshLoadOptions& options) {
  const std::string name = path.string();
  const std::optional<Format> format = format_of(path);
  if (!format)
    fail(name, "unknown extension '", path.extension().string(),
         "'; load_mesh reads .obj, .ply, .gltf and .glb");
  const detail::FileFacts facts = check_file(*format, read_file(path, name), name);
  const ReferenceFolders folders(path, options.reference_folders, name);
  check_gltf_references(facts.references, folders, name);
  if (facts.vertices > kMaxMeshVertices)
    fail(name, "declares ", facts.vertices, " vertices, more than the limit of ", kMaxMeshVertices);
  if (facts.triangles > kMaxMeshTriangles)
    fail(name, "declares ", facts.triangles, " triangles, more than the limit of ",
         kMaxMeshTriangles);
  // What the import holds at least: the declared vertices and triangles as a Mesh.
  std::string what = name + ": the import of its " + std::to_string(facts.vertices) +
                     " vertices and " + std::to_string(facts.triangles) + " triangles";
  if (options.memory_in_use != 0)
    what += " (with " + format_bytes(options.memory_in_use) + " already in use)";
  check_memory_budget(options.memory_in_use + mesh_bytes(facts.vertices, facts.triangles), what);

  if (!options.isolate_import) return import_checked(folders, *format, facts, options, name);
  const uint64_t budget = memory_budget();
  const detail::ImportLimits limits{
      .time = options.time_limit,
      .memory = budget > options.memory_in_use ? budget - options.memory_in_use : 0,
      .memory_in_use = options.memory_in_use};
  return detail::run_import_process(detail::import_helper_command(path, options, limits), limits,
                                    name);
}

}  // namespace shadelab
