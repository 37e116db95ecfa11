#include "scene.h"

#include <cstdarg>
#include <cstdio>

namespace shadelab::conformance {
namespace {

// scene.h's shader, in C++.
struct CheckShader {
  struct Uniforms {};
  static constexpr std::array varyings{
      sl::Varying{"smooth", 4, sl::Qualifier::Smooth},
      sl::Varying{"noperspective", 4, sl::Qualifier::NoPerspective},
      sl::Varying{"flat", 4, sl::Qualifier::Flat}};
  static constexpr uint32_t color_outputs = 4;
  static void vertex(const sl::VertexAttributes& in, const Uniforms&, sl::VertexOutput<12>& out) {
    const vec4 instance = in[3];
    out.position = in[0] + vec4(instance.x * (2.0f / float(kW)) * in[0].w,
                                instance.y * (2.0f / float(kH)) * in[0].w, 0.0f, 0.0f);
    out.write(0, in[1]);
    out.write(4, in[1]);
    out.write(8, in[2] + vec4(0.0f, 0.0f, 0.0f, 1000.0f * float(in.instance_id()) + instance.z));
  }
  static void fragment(const sl::Fragment<12>& in, const Uniforms&, sl::FragmentOutput& out) {
    out.color[0] = in.read<4>(0);
    out.color[1] = in.read<4>(4);
    out.color[2] = in.read<4>(8);
    const vec4 frag_coord = in.frag_coord();
    out.color[3] =
        vec4(frag_coord.z, frag_coord.w,
             float(2 * in.primitive_id() + (in.front_facing() ? 1u : 0u)), 1.0f / 256.0f);
  }
};

}  // namespace

std::string fmt(const char* format, ...) {
  char buffer[1024];
  va_list args;
  va_start(args, format);
  std::vsnprintf(buffer, sizeof buffer, format, args);
  va_end(args);
  return buffer;
}

std::string str(const vec4& v) {
  return fmt("(%.9g, %.9g, %.9g, %.9g)", v.x, v.y, v.z, v.w);
}

Scene counting_scene(const std::string& name, const std::vector<ClipTriangle>& triangles,
                     bool one_draw_per_triangle) {
  Scene scene;
  scene.name = name;
  std::vector<Vertex> vertices;
  for (size_t t = 0; t < triangles.size(); ++t)
    for (const vec4& p : triangles[t])
      vertices.push_back({p, vec4(0.0f), vec4(float(t + 1), 0.0f, 0.0f, 0.0f)});
  if (one_draw_per_triangle) {
    for (size_t t = 0; t < triangles.size(); ++t) {
      DrawCall draw;
      draw.additive = true;
      draw.vertices.assign(vertices.begin() + 3 * t, vertices.begin() + 3 * t + 3);
      scene.draws.push_back(draw);
    }
  } else {
    DrawCall draw;
    draw.additive = true;
    draw.vertices = vertices;
    scene.draws.push_back(draw);
  }
  return scene;
}

VertexStreams::VertexStreams(const std::vector<Vertex>& vertices) {
  for (const Vertex& v : vertices) {
    pos.insert(pos.end(), {v.pos.x, v.pos.y, v.pos.z, v.pos.w});
    attr.insert(attr.end(), {v.attr.x, v.attr.y, v.attr.z, v.attr.w});
    flat.insert(flat.end(), {v.flat.x, v.flat.y, v.flat.z, v.flat.w});
  }
}

Image render_shadelab(const Scene& scene) {
  sl::Renderer renderer({.threads = 1});
  sl::Framebuffer framebuffer(kW, kH, {.color_attachments = 4, .depth = true});
  for (uint32_t a = 0; a < 4; ++a) framebuffer.clear_color(vec4(0.0f), a);
  framebuffer.clear_depth(1.0f);
  for (const DrawCall& draw : scene.draws) {
    const VertexStreams streams(draw.vertices);
    std::vector<sl::VertexAttribute> attributes;
    for (const sl::VertexAttribute& a : streams.attributes()) attributes.push_back(a);
    std::vector<float> instances;
    for (const vec4& v : draw.instances) instances.insert(instances.end(), {v.x, v.y, v.z, v.w});
    if (!draw.instances.empty()) attributes.push_back({instances, 4, draw.divisor});
    sl::DrawInput input;
    input.attributes = attributes;
    input.instance_count = draw.instance_count;
    input.base_instance = draw.base_instance;
    input.count = uint32_t(draw.vertices.size());
    if (!draw.indices.empty()) {
      input.indices = std::span<const uint32_t>(draw.indices);
      input.count = uint32_t(draw.indices.size());
      input.base_vertex = draw.base_vertex;
    }
    sl::PipelineState state;
    state.primitive_restart.index = draw.restart_index;
    state.topology = draw.topology;
    state.provoking_vertex = draw.provoking;
    state.viewport = scene.viewport;
    state.rasterizer.front_face = draw.front_face;
    state.rasterizer.cull = draw.cull;
    state.depth.test = true;
    state.depth.func = sl::CompareFunc::Always;
    state.depth.write = true;
    if (draw.additive) {
      state.blend.enabled = true;
      state.blend.src_rgb = state.blend.dst_rgb = sl::BlendFactor::One;
      state.blend.src_alpha = state.blend.dst_alpha = sl::BlendFactor::One;
    }
    renderer.draw<CheckShader>(framebuffer, state, input, {});
  }
  Image image;
  for (uint32_t a = 0; a < 4; ++a)
    image.color[a].assign(framebuffer.color_data(a),
                          framebuffer.color_data(a) + framebuffer.pixel_count());
  image.depth.assign(framebuffer.depth_data(),
                     framebuffer.depth_data() + framebuffer.pixel_count());
  return image;
}

}  // namespace shadelab::conformance
