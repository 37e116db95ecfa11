#include "shadelab/crosscheck/probe.h"

#include <cstdio>
#include <sstream>

#include <nlohmann/json.hpp>

namespace shadelab::crosscheck {
namespace {

using nlohmann::json;

json triple(const auto& values) {
  return json::array({values[0], values[1], values[2]});
}
json color(const glm::vec4& c) {
  return json::array({c.r, c.g, c.b, c.a});
}

// The raster fragment's perspective-correct barycentrics (double reference) in the order of
// the primitive's assembled vertices; none for a piece the clipper made.
std::optional<glm::dvec3> assembled_barycentrics(const FragmentTrace& fragment,
                                                 const ExactReference& exact) {
  if (fragment.clipped) return std::nullopt;
  glm::dvec3 out(0.0);
  for (int v = 0; v < 3; ++v) out[fragment.setup_vertex[v]] = exact.perspective_barycentric[v];
  return out;
}

// The ray-cast hit of the same primitive at the pixel, when there is one.
const PixelHit* matching_hit(const ObjectCast& cast, uint32_t primitive) {
  for (const PixelHit& hit : cast.hits)
    if (hit.primitive == primitive) return &hit;
  return nullptr;
}

// A multisample fragment's samples (core/trace.h's SampleTrace).
json samples_json(const FragmentTrace& f) {
  json samples = json::array();
  for (const SampleTrace& s : f.samples)
    samples.push_back({{"position", {s.x, s.y}},
                       {"edges", triple(s.edge)},
                       {"covered", s.covered},
                       {"depth", s.depth},
                       {"stored_depth", s.stored_depth},
                       {"depth_test", to_string(s.depth_test)},
                       {"written", s.written},
                       {"written_color", s.written ? color(s.written_color) : json(nullptr)}});
  return samples;
}

// Where component c was interpolated: its site (trace.h) and the window position, null for
// a flat one.
json interpolated_at(const FragmentTrace& f, size_t c) {
  const InterpolationSite site = c < f.site.size() ? f.site[c] : InterpolationSite::Centre;
  int sample = -1;
  if (site == InterpolationSite::Centroid) sample = f.centroid_sample;
  if (site == InterpolationSite::Sample) sample = f.sample_id;
  json position = json::array({f.x + 0.5, f.y + 0.5});
  if (sample >= 0) position = {f.samples.at(size_t(sample)).x, f.samples.at(size_t(sample)).y};
  return {{"site", to_string(site)},
          {"sample", sample >= 0 ? json(sample) : json(nullptr)},
          {"position", site == InterpolationSite::None ? json(nullptr) : position}};
}

json fragment_json(const FragmentTrace& f, const std::vector<std::string>& names,
                   const ObjectCast& cast) {
  const ExactReference exact = exact_reference(f);
  json window_fixed = json::array(), window_float = json::array(), setup = json::array(),
       edges = json::array(), exact_ratio = json::array();
  for (int v = 0; v < 3; ++v) {
    window_fixed.push_back({f.fixed_x[v], f.fixed_y[v]});
    window_float.push_back({f.fixed_x[v] / 256.0, f.fixed_y[v] / 256.0});
    setup.push_back(f.setup_vertex[v] < 0 ? json(nullptr) : json(f.setup_vertex[v]));
    edges.push_back({{"value", f.edge[v]}, {"inclusive", f.edge_inclusive[v]}});
    exact_ratio.push_back({exact.numerator[v], exact.denominator});
  }
  json varyings = json::array();
  const size_t components = f.qualifier.size();
  for (size_t c = 0; c < components; ++c) {
    json varying = {{"name", c < names.size() ? names[c] : std::to_string(c)},
                    {"qualifier", to_string(f.qualifier[c])},
                    {"vertices",
                     {f.vertex_varyings[c], f.vertex_varyings[components + c],
                      f.vertex_varyings[2 * components + c]}},
                    {"exact", exact.varyings[c]},
                    {"interpolated_at", interpolated_at(f, c)}};
    // A flat varying takes one vertex's value: which one the user debugging the provoking
    // vertex asks first.
    varying["taken_from"] =
        f.qualifier[c] == Qualifier::Flat ? json(provoking_setup_vertex(f)) : json(nullptr);
    if (c < f.varyings.size()) {
      varying["value"] = f.varyings[c];
      varying["error_ulps"] = exact.error_ulps[c];
    } else {
      varying["value"] = nullptr;
      varying["error_ulps"] = nullptr;
    }
    varyings.push_back(varying);
  }
  json out = {
      {"instance", f.instance},
      {"primitive_id", f.primitive_id},
      {"vertices", triple(f.vertex_index)},
      {"provoking", f.provoking},
      {"convention", to_string(f.convention)},
      {"clipped", f.clipped},
      {"setup_vertices", setup},
      {"front_facing", f.front_facing},
      {"window",
       {{"fixed", window_fixed},
        {"float", window_float},
        {"z", triple(f.window_z)},
        {"w", {1.0 / f.inv_w[0], 1.0 / f.inv_w[1], 1.0 / f.inv_w[2]}}}},
      {"edges", edges},
      {"twice_area", f.twice_area},
      {"covered", f.covered},
      {"helper", f.helper},
      {"screen_barycentrics",
       {{"exact", exact_ratio},
        {"float", triple(f.screen_barycentric)},
        {"double", triple(exact.screen_barycentric)}}},
      {"perspective_barycentrics",
       {{"float", f.interpolated ? triple(f.perspective_barycentric) : json(nullptr)},
        {"double", triple(exact.perspective_barycentric)}}},
      {"varyings", varyings},
      {"frag_w", f.interpolated ? json(f.frag_w) : json(nullptr)},
      {"depth", f.depth},
      {"stored_depth", f.stored_depth},
      {"depth_test", to_string(f.depth_test)},
      {"shaded", f.shaded},
      {"discarded", f.discarded},
      {"shader_color", color(f.shader_color)},
      {"written", f.written},
      {"written_color", f.written ? color(f.written_color) : json(nullptr)},
      {"samples", samples_json(f)},
      {"centroid_sample",
       f.samples.empty() || f.centroid_sample < 0 ? json(nullptr) : json(f.centroid_sample)},
      {"sample_id", f.sample_id >= 0 ? json(f.sample_id) : json(nullptr)},
  };
  // The ray cast's barycentrics for the same primitive, against these.
  const PixelHit* hit = matching_hit(cast, f.primitive_id);
  const std::optional<glm::dvec3> mine = assembled_barycentrics(f, exact);
  if (hit && mine && f.covered)
    out["ray_cast_difference"] = triple(*mine - hit->barycentric);
  else
    out["ray_cast_difference"] = nullptr;
  return out;
}

// A multisample scene's traced render, without the ray cast (whose samples the probe does
// not show yet): the objects' names and draws, no hits and no comparison.
SceneCrosscheck traced_render(const scene::Scene& scene, Renderer& renderer,
                              scene::SceneMeshes& meshes, const TraceRequest& request,
                              const scene::ShaderRegistry& registry) {
  SceneCrosscheck result{scene::render_scene(scene, renderer, meshes, registry, {}, {}, &request),
                         RayCastTarget(1, 1),
                         {},
                         {},
                         {},
                         {},
                         {},
                         0,
                         0,
                         0};
  const std::vector<const scene::ShaderProgram*> programs = scene::object_programs(scene, registry);
  for (size_t i = 0; i < scene.objects.size(); ++i)
    result.objects.push_back({scene.objects[i].name,
                              programs[i]->name(),
                              uint32_t(result.raster.per_object[i].draw_id),
                              {},
                              {}});
  return result;
}

}  // namespace

ProbeResult probe_scene(const scene::Scene& scene, Renderer& renderer, scene::SceneMeshes& meshes,
                        uint32_t image_x, uint32_t image_y, const scene::ShaderRegistry& registry) {
  if (image_x >= scene.width || image_y >= scene.height)
    throw Error(scene.source + ": pixel (" + std::to_string(image_x) + ", " +
                std::to_string(image_y) + ") is outside the " + std::to_string(scene.width) + "x" +
                std::to_string(scene.height) + " image");
  const int32_t window_x = int32_t(image_x), window_y = int32_t(scene.height - 1 - image_y);
  const TraceRequest request{{window_x, window_y, window_x, window_y}};
  std::vector<std::vector<std::string>> component_names;
  for (const scene::ShaderProgram* program : scene::object_programs(scene, registry))
    component_names.push_back(varying_component_names(program->varyings()));
  return ProbeResult{image_x,
                     image_y,
                     window_x,
                     window_y,
                     scene.samples > 1 ? traced_render(scene, renderer, meshes, request, registry)
                                       : crosscheck_scene(scene, renderer, meshes, Tolerance{}, {},
                                                          &request, registry),
                     std::move(component_names)};
}

json probe_json(const scene::Scene& scene, const ProbeResult& probe) {
  const Framebuffer& raster = probe.check.raster.framebuffer;
  const uint32_t x = uint32_t(probe.window_x), y = uint32_t(probe.window_y);
  const size_t i = raster.index(x, y);
  json draws = json::array();
  for (size_t k = 0; k < probe.check.objects.size(); ++k) {
    const ObjectCast& cast = probe.check.objects[k];
    json fragments = json::array();
    for (const FragmentTrace& f : probe.check.raster.traces[k].fragments)
      fragments.push_back(fragment_json(f, probe.component_names[k], cast));
    json hits = json::array();
    for (const PixelHit& hit : cast.hits)
      hits.push_back({{"primitive_id", hit.primitive},
                      {"u", hit.u},
                      {"v", hit.v},
                      {"t", hit.t},
                      {"front_facing", hit.front_facing},
                      {"barycentrics", triple(hit.barycentric)}});
    draws.push_back({{"object", cast.object},
                     {"shader", cast.shader},
                     {"draw_id", cast.draw_id},
                     {"fragments", fragments},
                     {"ray_cast", hits}});
  }
  const uint32_t draw_id = raster.draw_id_data()[i];
  return {{"scene", scene.source},
          {"pixel", {{"image", {probe.image_x, probe.image_y}}, {"window", {x, y}}}},
          {"final",
           {{"color", color(raster.color_data()[i])},
            {"depth", raster.depth_data()[i]},
            {"draw_id", draw_id == kNoDraw ? json(nullptr) : json(draw_id)},
            {"primitive_id", raster.primitive_id_data()[i] == kNoPrimitive
                                 ? json(nullptr)
                                 : json(raster.primitive_id_data()[i])}}},
          {"samples", scene.samples},
          {"crosscheck_class", probe.check.comparison.classes.empty()
                                   ? json(nullptr)
                                   : json(to_string(probe.check.comparison.classes[i]))},
          {"draws", draws}};
}

namespace {

// A multisample fragment's samples, and where its centroid varyings were interpolated.
void print_samples(const json& f, std::ostringstream& out) {
  int index = 0;
  for (const json& s : f["samples"]) {
    out << "    sample " << index++ << " at " << s["position"].dump() << ": edges "
        << s["edges"].dump() << " -> " << (s["covered"].get<bool>() ? "covered" : "not covered");
    if (s["covered"].get<bool>())
      out << "; depth " << s["depth"] << " vs stored " << s["stored_depth"] << ": "
          << s["depth_test"].get<std::string>()
          << (s["written"].get<bool>() ? "; wrote " + s["written_color"].dump() : "; not written");
    out << "\n";
  }
  if (f["samples"].empty()) return;
  bool centroid = false;
  for (const json& v : f["varyings"])
    centroid = centroid || v["qualifier"].get<std::string>().find("centroid") != std::string::npos;
  if (!centroid) return;
  if (f["centroid_sample"].is_null())
    out << "    centroid varyings at the centre: every sample covered (or none: a helper)\n";
  else
    out << "    centroid varyings at sample " << f["centroid_sample"]
        << ": the lowest-numbered covered one of a partly covered pixel\n";
}

}  // namespace

std::string probe_text(const scene::Scene& scene, const ProbeResult& probe, const json& j) {
  std::ostringstream out;
  out << scene.source << ": image pixel (" << probe.image_x << ", " << probe.image_y
      << ") = window (" << probe.window_x << ", " << probe.window_y << "), centre ("
      << probe.window_x + 0.5 << ", " << probe.window_y + 0.5 << ")\n";
  out << "  final colour " << j["final"]["color"].dump() << ", depth " << j["final"]["depth"]
      << ", draw " << j["final"]["draw_id"] << ", primitive " << j["final"]["primitive_id"]
      << "; cross-check: "
      << (j["crosscheck_class"].is_null() ? std::to_string(j["samples"].get<int>()) +
                                                " samples, not cross-checked here "
                                                "(shadelab crosscheck casts each sample)"
                                          : j["crosscheck_class"].get<std::string>())
      << (j["samples"].get<int>() > 1 ? "; colour resolved, depth and ids of sample 0" : "")
      << "\n";
  size_t fragments = 0;
  for (const json& draw : j["draws"]) {
    out << "draw " << draw["draw_id"] << " (" << draw["object"].get<std::string>() << ", "
        << draw["shader"].get<std::string>() << "): " << draw["fragments"].size()
        << " fragment(s)\n";
    for (const json& f : draw["fragments"]) {
      ++fragments;
      out << "  primitive " << f["primitive_id"];
      if (f["instance"].get<uint32_t>() > 0) out << " of instance " << f["instance"];
      out << ": vertices " << f["vertices"].dump() << ", provoking #" << f["provoking"] << " ("
          << f["convention"].get<std::string>() << ")"
          << (f["clipped"].get<bool>() ? ", a piece made by the clipper" : "")
          << (f["front_facing"].get<bool>() ? ", front-facing" : ", back-facing") << "\n";
      if (!f["sample_id"].is_null())
        out << "    shaded for sample " << f["sample_id"] << " (per-sample shading)\n";
      out << "    window (fixed, 1/256 px) " << f["window"]["fixed"].dump() << ", w "
          << f["window"]["w"].dump() << "\n";
      out << "    edges";
      for (const json& e : f["edges"])
        out << " " << e["value"] << (e["inclusive"].get<bool>() ? " (inclusive)" : " (exclusive)");
      out << "; twice the area " << f["twice_area"] << " -> "
          << (f["samples"].empty()
                  ? (f["covered"].get<bool>() ? "covered" : "not covered")
                  : (f["covered"].get<bool>() ? "a sample covered (below)" : "no sample covered"))
          << (f["helper"].get<bool>() ? ", helper invocation" : "") << "\n";
      out << "    screen barycentrics " << f["screen_barycentrics"]["float"].dump() << " (exact "
          << f["screen_barycentrics"]["exact"].dump() << ")\n";
      out << "    perspective barycentrics " << f["perspective_barycentrics"]["float"].dump()
          << " (double " << f["perspective_barycentrics"]["double"].dump() << ")\n";
      for (const json& v : f["varyings"]) {
        out << "    " << v["name"].get<std::string>() << " (" << v["qualifier"].get<std::string>()
            << "): vertices " << v["vertices"].dump() << " -> " << v["value"];
        if (!v["taken_from"].is_null())
          out << " (set-up vertex " << v["taken_from"] << "'s: the provoking vertex's value)";
        const json& at = v["interpolated_at"];
        if (!at["position"].is_null()) {
          out << " at " << at["site"].get<std::string>();
          if (!at["sample"].is_null()) out << " " << at["sample"];
          out << " " << at["position"].dump();
        }
        out << " (double " << v["exact"] << ", " << v["error_ulps"] << " ulp)\n";
      }
      out << "    depth " << f["depth"] << " vs stored " << f["stored_depth"] << ": "
          << f["depth_test"].get<std::string>() << (f["discarded"].get<bool>() ? ", discarded" : "")
          << "; shader colour " << f["shader_color"].dump()
          << (f["written"].get<bool>() ? "; wrote " + f["written_color"].dump() : "; not written")
          << "\n";
      print_samples(f, out);
      if (!f["ray_cast_difference"].is_null())
        out << "    minus the ray cast's barycentrics: " << f["ray_cast_difference"].dump() << "\n";
    }
    for (const json& hit : draw["ray_cast"])
      out << "  ray cast: primitive " << hit["primitive_id"] << ", u " << hit["u"] << ", v "
          << hit["v"] << ", t " << hit["t"] << ", barycentrics " << hit["barycentrics"].dump()
          << "\n";
  }
  if (fragments == 0) out << "  no draw generated a fragment at this pixel\n";
  return out.str();
}

}  // namespace shadelab::crosscheck
