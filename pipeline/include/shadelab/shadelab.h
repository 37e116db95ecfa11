// Everything a program needs to draw with shadelab's core: state, vertex input, shaders,
// framebuffer, statistics and the Renderer.
#pragma once

#include "shadelab/core/framebuffer.h"
#include "shadelab/core/shader.h"
#include "shadelab/core/state.h"
#include "shadelab/core/statistics.h"
#include "shadelab/core/trace.h"
#include "shadelab/core/types.h"
#include "shadelab/core/vertex_input.h"
#include "shadelab/pipeline/renderer.h"
