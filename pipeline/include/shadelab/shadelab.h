// Everything a program needs to draw with shadelab's core: state, vertex input, shaders,
// framebuffer, statistics and the Renderer.
#pragma once

#include "shadelab/pipeline/framebuffer.h"
#include "shadelab/pipeline/renderer.h"
#include "shadelab/pipeline/shader.h"
#include "shadelab/pipeline/state.h"
#include "shadelab/pipeline/statistics.h"
#include "shadelab/pipeline/trace.h"
#include "shadelab/pipeline/types.h"
#include "shadelab/pipeline/vertex_input.h"
