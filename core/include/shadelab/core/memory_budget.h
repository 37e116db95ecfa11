// The memory budget: the most bytes one framebuffer, one loaded mesh or one scene may need.
// Sizes come from input (a scene's resolution, a mesh header's counts), and a file can ask
// for far more memory than the machine has; the budget turns that into a shadelab::Error,
// raised before the memory is allocated, that says what the request would need. It is one
// setting per process, like an rlimit, read by every allocation of input-sized memory:
// Framebuffer's constructor, load_mesh (which also bounds its isolated import by it),
// unweld, and the scene library's running total of a scene's framebuffer and meshes.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "shadelab/api.h"

SHADELAB_API_BEGIN

namespace shadelab {

// The budget in bytes. Until set_memory_budget is called: half the machine's physical
// memory, which leaves the rest to the system and to other programs; a request over it
// would swap or be killed by the kernel rather than fail cleanly.
uint64_t memory_budget();
// Sets the budget (bytes; 0 restores the default). Safe to call from any thread; requests
// checked after the call see the new value.
void set_memory_budget(uint64_t bytes);

// Throws shadelab::Error "WHAT needs N, more than the memory budget of B" when bytes
// exceeds memory_budget(). `what` names the request ("a 16384x16384 framebuffer (colour,
// depth)").
void check_memory_budget(uint64_t bytes, std::string_view what);

// "1.5 GiB", "12.0 MiB", "640 bytes": binary units, three significant figures.
std::string format_bytes(uint64_t bytes);
// A size as a user writes it: a number of bytes, or a number with a unit B, KiB, MiB,
// GiB, TiB (or K, M, G, T, KB, MB, GB, TB, all binary), e.g. "4GiB", "512M", "1.5G".
// Throws shadelab::Error naming the text when it is not one, or is 0 or out of range.
uint64_t parse_bytes(std::string_view text);

}  // namespace shadelab

SHADELAB_API_END
