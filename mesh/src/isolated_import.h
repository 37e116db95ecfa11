// A mesh import that cannot take the calling process down (internal to shadelab::mesh).
// Assimp 5.2.5 can abort, overflow its stack, loop forever or allocate without bound on a
// hostile file (../shared/design/LIBRARIES.md); the checks of file_checks.h stop the cases
// known today, and this stops the rest. The import runs in a child process (fork) and
// sends its Mesh back through a pipe; the parent watches the child's time and memory and
// kills it past either limit. A crash, a hang or an allocation without bound then ends in
// a shadelab::Error in the caller, who keeps running with all its threads.
//
// Why fork: the child inherits the checked file's name and the import code without a
// helper program to install and find, and a forked child of a multithreaded process is
// safe here because it only runs the import on its one thread (glibc's malloc is
// fork-safe) and leaves with _exit, never running the parent's exit handlers.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <string>

#include "shadelab/mesh/mesh.h"

namespace shadelab::detail {

struct ImportLimits {
  std::chrono::milliseconds time;  // wall time until the child is killed
  uint64_t memory;                 // bytes the child may add to what it shares with the parent
  uint64_t memory_in_use = 0;      // what the caller already holds against the memory budget
};

// Runs `import` in a child process and returns its Mesh. An Error the import throws is
// rethrown with its message; the child's death (a signal, an exit without a result), its
// time or its memory past `limits`, and a result over the memory budget are errors
// "NAME: ..." saying which. Not reentrant with fork-unsafe work in the caller's other
// threads: it is for load_mesh only.
Mesh import_in_child_process(const std::function<Mesh()>& import, const ImportLimits& limits,
                             const std::string& name);

}  // namespace shadelab::detail
