// A mesh import that cannot take the calling process down (internal to shadelab::mesh).
// Assimp 5.2.5 can abort, overflow its stack, loop forever or allocate without bound on a
// hostile file (docs/robustness.md); the checks of file_checks.h stop the cases
// known today, and this stops the rest. The import runs in a process of its own, the
// helper program shadelab-import (import_helper_main), which sends the Mesh back through a
// pipe; the parent watches the helper's time and memory and kills it past either limit. A
// crash, a hang or an allocation without bound then ends in a shadelab::Error in the
// caller, who keeps running with all its threads.
//
// Why a program and not fork(): a child forked from a multithreaded process may only call
// async-signal-safe functions, and an import allocates, reads files and throws. Measured:
// forked children of the sanitized test suite deadlocked in the allocator (a lock another
// thread held at the fork) and were killed by the time limit. posix_spawn starts a fresh
// process, with nothing of the caller's state.
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "shadelab/mesh/load_mesh.h"

namespace shadelab::detail {

struct ImportLimits {
  std::chrono::milliseconds time;  // wall time until the helper is killed
  uint64_t memory;                 // bytes the helper may add to its size at start
  uint64_t memory_in_use = 0;      // what the caller already holds against the budget
};

// The helper's path: $SHADELAB_IMPORT_HELPER when set, else the build tree's helper, else
// the installed one (libexec/shadelab/shadelab-import). Throws shadelab::Error "NAME: ..."
// naming the places it looked when none exists.
std::filesystem::path import_helper_path(const std::string& name);

// The helper's command line for importing `path` with `options` under `limits`.
std::vector<std::string> import_helper_command(const std::filesystem::path& path,
                                               const MeshLoadOptions& options,
                                               const ImportLimits& limits);

// Runs `command` (its first element the program's path) and reads the Mesh it writes to
// its standard output. An Error the import raised is rethrown with its message; the
// program's death (a signal, an exit without a whole reply), its time or memory past
// `limits`, and a reply over the memory budget are errors "NAME: ..." saying which.
Mesh run_import_process(const std::vector<std::string>& command, const ImportLimits& limits,
                        const std::string& name);

// shadelab-import's main: imports argv's file in-process and writes the reply to stdout.
int import_helper_main(int argc, char** argv);

}  // namespace shadelab::detail
