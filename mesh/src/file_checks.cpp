// The pre-import checks of file_checks.h. They parse structure only: counts, indices,
// lengths and whether a token looks like a number. Values are Assimp's to read; glTF URIs
// are decoded here, as Assimp 5.2.5 does not decode them.
#include "file_checks.h"

#include <array>
#include <charconv>
#include <optional>

#include <nlohmann/json.hpp>

#include "shadelab/mesh/mesh.h"

namespace shadelab::detail {
namespace {

// The lines of `text`, without their '\n' or "\r\n", numbered from 1.
class Lines {
 public:
  explicit Lines(std::string_view text) : text_(text) {}

  bool next(std::string_view& line) {
    if (offset_ >= text_.size()) return false;
    size_t end = text_.find('\n', offset_);
    if (end == std::string_view::npos) end = text_.size();
    line = text_.substr(offset_, end - offset_);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    offset_ = end + 1;
    ++number_;
    return true;
  }
  uint64_t number() const { return number_; }  // of the line last returned
  size_t offset() const { return offset_; }    // just past the line last returned

 private:
  std::string_view text_;
  size_t offset_ = 0;
  uint64_t number_ = 0;
};

bool is_space(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f';
}

// Splits the next whitespace-separated token off `rest`; empty when none is left.
std::string_view next_token(std::string_view& rest) {
  size_t begin = 0;
  while (begin < rest.size() && is_space(rest[begin])) ++begin;
  size_t end = begin;
  while (end < rest.size() && !is_space(rest[end])) ++end;
  const std::string_view token = rest.substr(begin, end - begin);
  rest.remove_prefix(end);
  return token;
}

// Whether `token` is made of the characters of a decimal number. Assimp parses the value;
// this only keeps words out (Assimp reads them as 0, or fails without a line number).
bool looks_numeric(std::string_view token) {
  if (token.empty()) return false;
  for (char c : token)
    if (!((c >= '0' && c <= '9') || c == '+' || c == '-' || c == '.' || c == 'e' || c == 'E'))
      return false;
  return true;
}

std::optional<int64_t> parse_integer(std::string_view token) {
  if (token.size() > 1 && token[0] == '+') token.remove_prefix(1);
  int64_t value = 0;
  const auto [end, error] = std::from_chars(token.data(), token.data() + token.size(), value);
  if (error != std::errc() || end != token.data() + token.size()) return std::nullopt;
  return value;
}

// ---- OBJ ----

enum ObjKind { kObjVertex, kObjTexture, kObjNormal };
constexpr const char* kObjKindNames[] = {"vertex", "texture coordinate", "normal"};

}  // namespace

FileFacts check_obj(std::string_view text, const std::string& name) {
  if (text.starts_with("\xEF\xBB\xBF"))
    fail(name, "starts with a UTF-8 byte-order mark, which Assimp 5.2 misreads (it loses the ",
         "first vertex); remove the first three bytes");
  std::array<uint64_t, 3> count{};
  // Positive indices may name entries defined further down, so they are checked at the
  // end, against the highest index (and the line it is on) of each kind.
  struct Highest {
    int64_t index = 0;
    uint64_t line = 0;
  };
  std::array<Highest, 3> highest{};
  FileFacts facts;
  uint64_t faces = 0, first_face_line = 0;
  bool faces_have_normals = false;
  Lines lines(text);
  std::string_view line;
  while (lines.next(line)) {
    const uint64_t number = lines.number();
    std::string_view rest = line;
    const std::string_view keyword = next_token(rest);
    if (keyword.empty() || keyword[0] == '#') continue;
    if (keyword == "v" || keyword == "vn") {
      for (int coordinate = 0; coordinate < 3; ++coordinate) {
        const std::string_view token = next_token(rest);
        if (token.empty())
          fail(name, "line ", number, ": '", printable(keyword), "' with ", coordinate,
               " coordinates; it needs 3");
        if (!looks_numeric(token))
          fail(name, "line ", number, ": '", printable(token), "' is not a number");
      }
      ++count[keyword == "v" ? kObjVertex : kObjNormal];
    } else if (keyword == "vt") {
      ++count[kObjTexture];
    } else if (keyword == "l" || keyword == "p") {
      fail(name, "line ", number, ": '", printable(keyword), "' (",
           keyword == "l" ? "lines" : "points", ") is not supported; load_mesh reads faces only");
    } else if (keyword == "f") {
      uint64_t corners = 0, corners_with_normal = 0;
      for (std::string_view corner = next_token(rest); !corner.empty(); corner = next_token(rest)) {
        ++corners;
        // v, v/vt, v//vn or v/vt/vn.
        std::array<std::string_view, 3> part{};
        std::string_view remaining = corner;
        size_t parts = 0;
        while (true) {
          if (parts == 3)
            fail(name, "line ", number, ": face corner '", printable(corner),
                 "' has more than 3 indices");
          const size_t slash = remaining.find('/');
          part[parts++] = remaining.substr(0, slash);
          if (slash == std::string_view::npos) break;
          remaining.remove_prefix(slash + 1);
        }
        for (size_t kind = 0; kind < parts; ++kind) {
          if (part[kind].empty() && kind != kObjVertex) continue;
          const std::optional<int64_t> index = parse_integer(part[kind]);
          if (!index || *index == 0)
            fail(name, "line ", number, ": face corner '", printable(corner),
                 "' is not v, v/vt, v//vn or v/vt/vn with indices from 1 (or negative)");
          if (*index > 0) {
            if (*index > highest[kind].index) highest[kind] = {*index, number};
          } else if (*index < -int64_t(count[kind])) {
            fail(name, "line ", number, ": relative ", kObjKindNames[kind], " index ", *index,
                 " but only ", count[kind], " precede it");
          }
        }
        if (parts == 3 && !part[kObjNormal].empty()) ++corners_with_normal;
      }
      if (corners < 3)
        fail(name, "line ", number, ": face with ", corners,
             " corners; a face needs at least 3 (truncated file?)");
      if (corners_with_normal != 0 && corners_with_normal != corners)
        fail(name, "line ", number, ": ", corners_with_normal, " of the face's ", corners,
             " corners have a normal; either all or none must");
      const bool has_normals = corners_with_normal != 0;
      if (faces == 0) {
        faces_have_normals = has_normals;
        first_face_line = number;
      } else if (has_normals != faces_have_normals) {
        fail(name, "line ", number, ": face ", has_normals ? "with" : "without",
             " normals, but the face on line ", first_face_line,
             has_normals ? " has none" : " has them");
      }
      ++faces;
      facts.triangles += corners - 2;
      facts.vertices += corners;
    }
  }
  if (faces == 0) fail(name, "has no faces");
  for (size_t kind = 0; kind < 3; ++kind)
    if (highest[kind].index > int64_t(count[kind]))
      fail(name, "line ", highest[kind].line, ": ", kObjKindNames[kind], " index ",
           highest[kind].index, " but the file has ", count[kind]);
  return facts;
}

// ---- PLY ----

namespace {

struct PlyType {
  uint32_t size = 0;
  bool integer = false;
  bool is_signed = false;
};

std::optional<PlyType> ply_type(std::string_view name) {
  if (name == "char" || name == "int8") return PlyType{1, true, true};
  if (name == "uchar" || name == "uint8") return PlyType{1, true, false};
  if (name == "short" || name == "int16") return PlyType{2, true, true};
  if (name == "ushort" || name == "uint16") return PlyType{2, true, false};
  if (name == "int" || name == "int32") return PlyType{4, true, true};
  if (name == "uint" || name == "uint32") return PlyType{4, true, false};
  if (name == "float" || name == "float32") return PlyType{4, false, true};
  if (name == "double" || name == "float64") return PlyType{8, false, true};
  return std::nullopt;
}

struct PlyProperty {
  std::string name;
  PlyType type;
  bool is_list = false;
  PlyType count_type;  // lists only
};

struct PlyElement {
  std::string name;
  uint64_t count = 0;
  std::vector<PlyProperty> properties;
};

enum class PlyFormat { Ascii, BinaryLittleEndian, BinaryBigEndian };

// An integer of `type` at p (the caller has checked the bytes are there).
int64_t read_integer(const char* p, const PlyType& type, bool big_endian) {
  uint64_t bits = 0;
  for (uint32_t i = 0; i < type.size; ++i) {
    const uint32_t byte = big_endian ? i : type.size - 1 - i;
    bits = (bits << 8) | uint8_t(p[byte]);
  }
  if (type.is_signed && type.size < 8 && (bits >> (8 * type.size - 1)) != 0)
    bits |= ~uint64_t(0) << (8 * type.size);  // sign-extend
  return int64_t(bits);
}

bool is_face_indices(const PlyElement& element, const PlyProperty& property) {
  return element.name == "face" && property.is_list &&
         (property.name == "vertex_indices" || property.name == "vertex_index");
}

}  // namespace

FileFacts check_ply(std::string_view bytes, const std::string& name) {
  Lines lines(bytes);
  std::string_view line;
  if (!lines.next(line) || line != "ply") fail(name, "does not start with the line 'ply'");
  std::optional<PlyFormat> format;
  std::vector<PlyElement> elements;
  while (true) {
    if (!lines.next(line))
      fail(name, "the PLY header has no end_header (the file ends at line ", lines.number(), ")");
    const uint64_t number = lines.number();
    std::string_view rest = line;
    const std::string_view keyword = next_token(rest);
    if (keyword == "end_header") break;
    if (keyword == "comment" || keyword == "obj_info" || keyword.empty()) continue;
    if (keyword == "format") {
      const std::string_view kind = next_token(rest);
      if (kind == "ascii")
        format = PlyFormat::Ascii;
      else if (kind == "binary_little_endian")
        format = PlyFormat::BinaryLittleEndian;
      else if (kind == "binary_big_endian")
        format = PlyFormat::BinaryBigEndian;
      else
        fail(name, "line ", number, ": unknown PLY format '", printable(kind), "'");
    } else if (keyword == "element") {
      const std::string_view element_name = next_token(rest);
      const std::string_view count_text = next_token(rest);
      const std::optional<int64_t> count = parse_integer(count_text);
      if (element_name.empty() || !count || *count < 0)
        fail(name, "line ", number, ": '", printable(line), "' is not 'element NAME COUNT'");
      elements.push_back(PlyElement{std::string(element_name), uint64_t(*count), {}});
    } else if (keyword == "property") {
      if (elements.empty()) fail(name, "line ", number, ": property before any element");
      PlyProperty property;
      std::string_view type_name = next_token(rest);
      if (type_name == "list") {
        property.is_list = true;
        const std::string_view count_type = next_token(rest);
        const std::optional<PlyType> type = ply_type(count_type);
        if (!type || !type->integer)
          fail(name, "line ", number, ": list count type '", printable(count_type),
               "' is not an integer type");
        property.count_type = *type;
        type_name = next_token(rest);
      }
      const std::optional<PlyType> type = ply_type(type_name);
      if (!type)
        fail(name, "line ", number, ": unknown property type '", printable(type_name), "'");
      property.type = *type;
      property.name = std::string(next_token(rest));
      if (property.name.empty()) fail(name, "line ", number, ": property without a name");
      elements.back().properties.push_back(property);
    } else {
      fail(name, "line ", number, ": unknown PLY header keyword '", printable(keyword), "'");
    }
  }
  if (!format) fail(name, "the PLY header has no format line");

  // What load_mesh reads: element vertex with x, y, z and element face with a list of
  // vertex indices. Triangle strips would make faces of their own; nothing here writes them.
  const PlyElement* vertices = nullptr;
  bool has_face_indices = false;
  for (const PlyElement& element : elements) {
    if (element.name == "tristrips")
      fail(name, "element tristrips is not supported; load_mesh reads faces");
    if (element.name == "vertex" && !vertices) vertices = &element;
    for (const PlyProperty& property : element.properties)
      has_face_indices = has_face_indices || is_face_indices(element, property);
  }
  if (!vertices) fail(name, "has no element vertex");
  for (const char* axis : {"x", "y", "z"}) {
    bool found = false;
    for (const PlyProperty& property : vertices->properties)
      found = found || (property.name == axis && !property.is_list);
    if (!found) fail(name, "element vertex has no property ", axis);
  }
  if (!has_face_indices) fail(name, "has no faces (no element face with a list vertex_indices)");
  const uint64_t vertex_count = vertices->count;
  // load_mesh checks the limit for every format once the walk has counted; PLY's header
  // declares the count, so a file too large to load fails here, before its body is walked.
  if (vertex_count > kMaxMeshVertices)
    fail(name, "declares ", vertex_count, " vertices, more than the limit of ", kMaxMeshVertices);

  FileFacts facts;
  facts.vertices = vertex_count;
  uint64_t faces = 0;
  // One face's list of vertex indices: at least 3, each naming a vertex.
  auto check_face = [&](uint64_t item, int64_t corners, auto&& index_at, const std::string& where) {
    if (corners < 3)
      fail(name, where, "face ", item, " has ", corners, " vertices; a face needs at least 3");
    for (int64_t corner = 0; corner < corners; ++corner) {
      const int64_t index = index_at(corner);
      if (index < 0 || uint64_t(index) >= vertex_count)
        fail(name, where, "face ", item, " has vertex index ", index, " but the file has ",
             vertex_count, " vertices");
    }
    facts.triangles += uint64_t(corners) - 2;
    ++faces;
  };

  if (*format == PlyFormat::Ascii) {
    std::vector<int64_t> face_indices;  // of the face being read, reused
    for (const PlyElement& element : elements) {
      for (uint64_t item = 0; item < element.count; ++item) {
        if (!lines.next(line))
          fail(name, "ends after line ", lines.number(), " with ", item, " of the ", element.count,
               " items of element ", element.name, " (truncated file?)");
        const std::string where = "line " + std::to_string(lines.number()) + ": ";
        std::string_view rest = line;
        auto value = [&]() {
          const std::string_view token = next_token(rest);
          if (token.empty())
            fail(name, where, "item ", item, " of element ", element.name,
                 " has too few values (truncated file?)");
          if (!looks_numeric(token)) fail(name, where, "'", printable(token), "' is not a number");
          return token;
        };
        for (const PlyProperty& property : element.properties) {
          if (!property.is_list) {
            value();
            continue;
          }
          const std::string_view count_token = value();
          const std::optional<int64_t> count = parse_integer(count_token);
          if (!count || *count < 0)
            fail(name, where, "list length '", printable(count_token), "' is not a count");
          if (is_face_indices(element, property)) {
            face_indices.clear();
            for (int64_t corner = 0; corner < *count; ++corner) {
              const std::string_view token = value();
              const std::optional<int64_t> index = parse_integer(token);
              if (!index)
                fail(name, where, "vertex index '", printable(token), "' is not an integer");
              face_indices.push_back(*index);
            }
            check_face(
                item, *count, [&](int64_t corner) { return face_indices[size_t(corner)]; }, where);
          } else {
            for (int64_t entry = 0; entry < *count; ++entry) value();
          }
        }
      }
    }
  } else {
    const bool big_endian = *format == PlyFormat::BinaryBigEndian;
    const char* const end = bytes.data() + bytes.size();
    const char* p = bytes.data() + std::min(lines.offset(), bytes.size());
    auto truncated = [&](const PlyElement& element, uint64_t item) {
      fail(name, "truncated: item ", item, " of the ", element.count, " items of element ",
           element.name, " ends past the end of the file (", bytes.size(), " bytes)");
    };
    for (const PlyElement& element : elements) {
      bool fixed_size = true;
      uint64_t item_size = 0;
      for (const PlyProperty& property : element.properties) {
        fixed_size = fixed_size && !property.is_list;
        item_size += property.type.size;
      }
      if (fixed_size) {
        // No loop over the items, so a huge count costs nothing before it fails.
        const uint64_t remaining = uint64_t(end - p);
        if (item_size != 0 && element.count > remaining / item_size)
          truncated(element, remaining / item_size);
        p += element.count * item_size;
        continue;
      }
      // Every item of an element with a list holds at least one byte (its count), so this
      // loop ends within the file's size.
      for (uint64_t item = 0; item < element.count; ++item) {
        for (const PlyProperty& property : element.properties) {
          if (!property.is_list) {
            if (uint64_t(end - p) < property.type.size) truncated(element, item);
            p += property.type.size;
            continue;
          }
          if (uint64_t(end - p) < property.count_type.size) truncated(element, item);
          const int64_t count = read_integer(p, property.count_type, big_endian);
          p += property.count_type.size;
          if (count < 0)
            fail(name, "element ", element.name, " item ", item, ": list length ", count);
          if (uint64_t(count) > uint64_t(end - p) / property.type.size) truncated(element, item);
          if (is_face_indices(element, property)) {
            if (!property.type.integer)
              fail(name, "element face: property ", property.name, " has a floating-point type");
            const char* first = p;
            check_face(
                item, count,
                [&](int64_t corner) {
                  return read_integer(first + corner * property.type.size, property.type,
                                      big_endian);
                },
                "");
          }
          p += uint64_t(count) * property.type.size;
        }
      }
    }
  }
  if (faces == 0) fail(name, "has no faces");
  return facts;
}

// ---- glTF ----

namespace {

using nlohmann::json;

struct TooDeep {};

// The value of object[key] as an index or count, when it is one.
std::optional<uint64_t> unsigned_member(const json& object, const char* key) {
  if (!object.is_object()) return std::nullopt;
  const auto found = object.find(key);
  if (found == object.end() || !found->is_number_unsigned()) return std::nullopt;
  return found->get<uint64_t>();
}

int hex_digit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

// RFC 3986, section 2.1: "%" HEXDIG HEXDIG is the byte it spells, every other character
// itself. Neither nlohmann-json nor Assimp 5.2.5 has a decoder to call.
std::string percent_decoded(const std::string& name, const std::string& field,
                            std::string_view uri) {
  std::string decoded;
  decoded.reserve(uri.size());
  for (size_t i = 0; i < uri.size(); ++i) {
    if (uri[i] != '%') {
      decoded += uri[i];
      continue;
    }
    const int high = i + 2 < uri.size() ? hex_digit(uri[i + 1]) : -1;
    const int low = i + 2 < uri.size() ? hex_digit(uri[i + 2]) : -1;
    if (high < 0 || low < 0)
      fail(name, field, " '", printable(uri), "' is not a valid URI: the '%' at offset ", i,
           " is not followed by two hexadecimal digits (RFC 3986 percent-encoding)");
    decoded += char(high * 16 + low);
    i += 2;
  }
  // Assimp passes names on as C strings, which would end at the NUL.
  if (decoded.find('\0') != std::string::npos)
    fail(name, field, " '", printable(uri), "' holds a NUL byte, which no file name can");
  return decoded;
}

}  // namespace

FileFacts check_gltf(std::string_view text, const std::string& name) {
  json document;
  try {
    document = json::parse(text.begin(), text.end(), [](int depth, json::parse_event_t, json&) {
      if (depth > kMaxJsonNesting) throw TooDeep{};
      return true;
    });
  } catch (const json::exception& error) {
    // what() is "[json.exception.parse_error.101] parse error at line L, column C: ...",
    // or for a number too large for a double "[json.exception.out_of_range.406] number
    // overflow parsing '1e999'"; the text it quotes is the file's, so made printable.
    std::string_view what = error.what();
    const size_t bracket = what.find("] ");
    if (bracket != std::string_view::npos) what.remove_prefix(bracket + 2);
    fail(name, "malformed glTF JSON: ", printable(what, 400));
  } catch (const TooDeep&) {
    fail(name, "glTF JSON nested more than ", kMaxJsonNesting, " levels deep");
  }
  if (!document.is_object()) fail(name, "glTF JSON is not an object");
  const auto asset = document.find("asset");
  if (asset == document.end() || !asset->is_object() || !asset->contains("version") ||
      !(*asset)["version"].is_string())
    fail(name, "has no asset.version; load_mesh reads glTF 2.0");
  const std::string version = (*asset)["version"].get<std::string>();
  if (!version.starts_with("2."))
    fail(name, "is glTF version ", version, "; load_mesh reads glTF 2.0");

  const json empty = json::array();
  const auto member_array = [&](const char* key) -> const json& {
    const auto found = document.find(key);
    if (found == document.end()) return empty;
    if (!found->is_array()) fail(name, key, " is not an array");
    return *found;
  };
  const json& accessors = member_array("accessors");
  const json& meshes = member_array("meshes");
  if (meshes.empty()) fail(name, "has no meshes");
  auto accessor_count = [&](const std::string& where, uint64_t accessor) {
    if (accessor >= accessors.size())
      fail(name, where, " names accessor ", accessor, " but the file has ", accessors.size());
    const std::optional<uint64_t> count = unsigned_member(accessors[accessor], "count");
    if (!count) fail(name, "accessors[", accessor, "] has no count");
    return *count;
  };

  FileFacts facts;
  for (size_t m = 0; m < meshes.size(); ++m) {
    const json& mesh = meshes[m];
    if (!mesh.is_object() || !mesh.contains("primitives") || !mesh["primitives"].is_array())
      fail(name, "meshes[", m, "] has no primitives array");
    const json& primitives = mesh["primitives"];
    for (size_t p = 0; p < primitives.size(); ++p) {
      const json& primitive = primitives[p];
      const std::string where =
          "meshes[" + std::to_string(m) + "].primitives[" + std::to_string(p) + "]";
      const std::optional<uint64_t> position =
          primitive.is_object() && primitive.contains("attributes")
              ? unsigned_member(primitive["attributes"], "POSITION")
              : std::nullopt;
      if (!position) fail(name, where, " has no POSITION attribute");
      uint64_t mode = 4;  // TRIANGLES, glTF's default
      if (primitive.contains("mode")) {
        const std::optional<uint64_t> given = unsigned_member(primitive, "mode");
        if (!given) fail(name, where, ".mode is not a number");
        mode = *given;
      }
      const std::optional<uint64_t> indices = unsigned_member(primitive, "indices");
      if (primitive.contains("indices") && !indices)
        fail(name, where, ".indices is not an accessor index");
      const uint64_t corners = indices ? accessor_count(where + ".indices", *indices)
                                       : accessor_count(where + ".attributes.POSITION", *position);
      uint64_t triangles = 0;
      if (mode == 4) {
        if (corners % 3 != 0)
          fail(name, where, ": ", corners, " vertices are not a whole number of triangles");
        triangles = corners / 3;
      } else if (mode == 5 || mode == 6) {  // TRIANGLE_STRIP, TRIANGLE_FAN
        triangles = corners >= 3 ? corners - 2 : 0;
      } else if (mode <= 3) {
        fail(name, where, " has mode ", mode, " (points or lines); load_mesh reads triangles only");
      } else {
        fail(name, where, " has mode ", mode, ", which glTF does not define");
      }
      facts.primitive_triangles.push_back(triangles);
      facts.triangles += triangles;
      facts.vertices += accessor_count(where + ".attributes.POSITION", *position);
    }
  }
  for (const char* key : {"buffers", "images"}) {
    const json& entries = member_array(key);
    for (size_t i = 0; i < entries.size(); ++i) {
      const auto uri = entries[i].find("uri");  // end() for an entry that is not an object
      if (uri == entries[i].end()) continue;
      const std::string field = std::string(key) + "[" + std::to_string(i) + "].uri";
      if (!uri->is_string()) fail(name, field, " is not a string");
      const std::string& spelt = uri->get_ref<const std::string&>();
      // Embedded data, which Assimp recognizes by this prefix (glTFCommon's ParseDataURI).
      if (spelt.starts_with("data:")) continue;
      facts.references.push_back({field, spelt, percent_decoded(name, field, spelt)});
    }
  }
  return facts;
}

FileFacts check_glb(std::string_view bytes, const std::string& name) {
  auto u32 = [&](size_t offset) {  // little-endian, as GLB stores its integers
    return uint32_t(read_integer(bytes.data() + offset, PlyType{4, true, false}, false));
  };
  if (bytes.size() < 20) fail(name, "is too short for a GLB file (", bytes.size(), " bytes)");
  if (u32(0) != 0x46546C67) fail(name, "is not a GLB file (it does not start with 'glTF')");
  if (u32(4) != 2) fail(name, "is GLB version ", u32(4), "; load_mesh reads glTF 2.0");
  if (u32(8) != bytes.size())
    fail(name, "the GLB header says ", u32(8), " bytes but the file has ", bytes.size(),
         " (truncated file?)");
  // Chunks: length, type, data. Checked before Assimp sees them: it allocates whatever a
  // chunk length claims.
  size_t offset = 12;
  std::string_view json_chunk;
  for (uint32_t chunk = 0; offset < bytes.size(); ++chunk) {
    if (bytes.size() - offset < 8)
      fail(name, "GLB chunk ", chunk, " at byte ", offset, " has no complete chunk header");
    const uint32_t length = u32(offset), type = u32(offset + 4);
    if (length > bytes.size() - offset - 8)
      fail(name, "GLB chunk ", chunk, " at byte ", offset, " claims ", length, " bytes but only ",
           bytes.size() - offset - 8, " follow");
    if (chunk == 0) {
      if (type != 0x4E4F534A) fail(name, "the first GLB chunk is not JSON");
      json_chunk = bytes.substr(offset + 8, length);
    }
    offset += 8 + size_t(length);
  }
  if (offset == 12) fail(name, "GLB file without chunks");
  return check_gltf(json_chunk, name);
}

}  // namespace shadelab::detail
