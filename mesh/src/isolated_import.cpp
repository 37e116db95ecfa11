#include "isolated_import.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <new>
#include <optional>
#include <sstream>
#include <string_view>

#include "file_checks.h"
#include "shadelab/core/memory_budget.h"

extern char** environ;

// Sanitizers reserve terabytes of address space for their shadow memory, so an address-
// space limit cannot bound a sanitized helper; the parent's watch of its resident memory
// still does.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define SHADELAB_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || \
    __has_feature(memory_sanitizer)
#define SHADELAB_SANITIZED 1
#endif
#endif

namespace shadelab::detail {
namespace {

// How often the parent looks at the helper's clock and memory while it waits: often enough
// that a helper allocating as fast as it can passes its limit by a few hundred MiB at most.
constexpr std::chrono::milliseconds kWatchInterval{10};

// The reply's first bytes: what follows is a mesh or an error text. The values name the
// protocol's version too: a helper of another version is "garbled", never misread.
enum class Reply : uint32_t { Mesh = 0x4D534831, Error = 0x45525231 };
struct ReplyHeader {
  Reply kind;
  uint32_t unused = 0;
  uint64_t vertices_or_length = 0;
  uint64_t triangles = 0;
};

// /proc/PID/statm field `field` (0: address space, 1: resident) in bytes; 0 if unreadable.
uint64_t statm_bytes(pid_t pid, int field) {
  char path[64];
  std::snprintf(path, sizeof path, "/proc/%d/statm", int(pid));
  FILE* file = std::fopen(path, "r");
  if (!file) return 0;
  unsigned long long values[2] = {0, 0};
  const int read = std::fscanf(file, "%llu %llu", &values[0], &values[1]);
  std::fclose(file);
  if (read != 2) return 0;
  return uint64_t(values[field]) * uint64_t(sysconf(_SC_PAGE_SIZE));
}

// ---- The helper ----

bool write_all(int fd, const void* data, size_t size) {
  const char* bytes = static_cast<const char*>(data);
  while (size > 0) {
    const ssize_t written = ::write(fd, bytes, size);
    if (written < 0 && errno == EINTR) continue;
    if (written <= 0) return false;
    bytes += written;
    size -= size_t(written);
  }
  return true;
}

bool write_error(int fd, std::string_view text) {
  const ReplyHeader header{Reply::Error, 0, text.size(), 0};
  return write_all(fd, &header, sizeof header) && write_all(fd, text.data(), text.size());
}

bool write_mesh(int fd, const Mesh& mesh) {
  const ReplyHeader header{Reply::Mesh, 0, mesh.vertex_count(), mesh.triangle_count()};
  return write_all(fd, &header, sizeof header) &&
         write_all(fd, mesh.positions.data(), mesh.positions.size() * sizeof(float)) &&
         write_all(fd, mesh.normals.data(), mesh.normals.size() * sizeof(float)) &&
         write_all(fd, mesh.indices.data(), mesh.indices.size() * sizeof(uint32_t));
}

// ---- The parent ----

// The helper, killed and reaped unless it already was, and the pipe's read end.
class Helper {
 public:
  Helper(pid_t pid, int fd) : pid_(pid), fd_(fd) {}
  Helper(const Helper&) = delete;
  Helper& operator=(const Helper&) = delete;
  ~Helper() {
    if (!reaped_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    close(fd_);
  }
  pid_t pid() const { return pid_; }
  int fd() const { return fd_; }
  // Waits for the helper to end (it has closed the pipe) and returns its wait status.
  int reap() {
    int status = 0;
    while (waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
    }
    reaped_ = true;
    return status;
  }

 private:
  pid_t pid_;
  int fd_;
  bool reaped_ = false;
};

class ReplyReader {
 public:
  ReplyReader(Helper& helper, const ImportLimits& limits, const std::string& name)
      : helper_(helper), limits_(limits), name_(name), start_(std::chrono::steady_clock::now()) {}

  // Reads `size` bytes; false when the helper closed the pipe first. Throws past a limit.
  bool read(void* data, size_t size) {
    char* bytes = static_cast<char*>(data);
    while (size > 0) {
      watch();
      pollfd ready{helper_.fd(), POLLIN, 0};
      const int events = poll(&ready, 1, int(kWatchInterval.count()));
      if (events < 0 && errno != EINTR)
        fail(name_, "the import's pipe failed: ", std::strerror(errno));
      if (events <= 0) continue;
      const ssize_t got = ::read(helper_.fd(), bytes, size);
      if (got < 0 && errno == EINTR) continue;
      if (got <= 0) return false;
      bytes += got;
      size -= size_t(got);
    }
    return true;
  }

  // Why the helper ended without a whole reply.
  [[noreturn]] void fail_ended() {
    const int status = helper_.reap();
    if (WIFSIGNALED(status))
      fail(name_, "the import crashed (signal ", WTERMSIG(status), ", ",
           strsignal(WTERMSIG(status)), "); Assimp cannot read this file");
    fail(name_, "the import ended with exit status ", WIFEXITED(status) ? WEXITSTATUS(status) : -1,
         " and no result; Assimp cannot read this file");
  }

 private:
  void watch() {
    const auto elapsed = std::chrono::steady_clock::now() - start_;
    if (elapsed > limits_.time)
      fail(name_, "the import did not finish within ",
           std::chrono::duration<double>(limits_.time).count(),
           " s and was stopped (the import time limit: MeshLoadOptions::time_limit, "
           "shadelab --import-time-limit)");
    const uint64_t resident = statm_bytes(helper_.pid(), 1);
    // The first look is the size the fresh process started with (its program and libraries).
    if (!resident_at_start_ && resident != 0) resident_at_start_ = resident;
    if (resident_at_start_ && resident > *resident_at_start_ &&
        resident - *resident_at_start_ > limits_.memory)
      fail(name_, "the import used more than ", format_bytes(limits_.memory),
           " of memory and was stopped (the memory budget: set_memory_budget, "
           "shadelab --memory-budget)");
  }

  Helper& helper_;
  const ImportLimits& limits_;
  const std::string& name_;
  const std::chrono::steady_clock::time_point start_;
  std::optional<uint64_t> resident_at_start_;
};

bool exists(const char* path) {
  std::error_code error;
  return std::filesystem::is_regular_file(path, error);
}

}  // namespace

std::filesystem::path import_helper_path(const std::string& name) {
  if (const char* given = std::getenv("SHADELAB_IMPORT_HELPER"); given && *given) {
    if (!exists(given)) fail(name, "SHADELAB_IMPORT_HELPER is ", given, ", which is not a file");
    return given;
  }
  // The build tree's first: a program built beside the library uses the helper of the same
  // build, even where another version is installed.
  for (const char* candidate : {SHADELAB_IMPORT_HELPER_BUILD, SHADELAB_IMPORT_HELPER_INSTALL})
    if (exists(candidate)) return candidate;
  fail(name, "cannot find shadelab-import, the program load_mesh imports in (looked for ",
       SHADELAB_IMPORT_HELPER_BUILD, " and ", SHADELAB_IMPORT_HELPER_INSTALL,
       "); set SHADELAB_IMPORT_HELPER to its path, or MeshLoadOptions::isolate_import = false");
}

std::vector<std::string> import_helper_command(const std::filesystem::path& path,
                                               const MeshLoadOptions& options,
                                               const ImportLimits& limits) {
  std::vector<std::string> command = {import_helper_path(path.string()).string(),
                                      "--memory-budget",
                                      std::to_string(memory_budget()),
                                      "--memory-limit",
                                      std::to_string(limits.memory),
                                      "--memory-in-use",
                                      std::to_string(limits.memory_in_use)};
  for (const std::filesystem::path& folder : options.reference_folders)
    command.insert(command.end(), {"--reference-folder", folder.string()});
  command.insert(command.end(), {"--file", path.string()});
  return command;
}

Mesh run_import_process(const std::vector<std::string>& command, const ImportLimits& limits,
                        const std::string& name) {
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) fail(name, "cannot start the import: ", std::strerror(errno));
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, fds[1], STDOUT_FILENO);
  std::vector<char*> argv;
  for (const std::string& argument : command) argv.push_back(const_cast<char*>(argument.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int spawned = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  close(fds[1]);
  if (spawned != 0) {
    close(fds[0]);
    fail(name, "cannot start the import (", command[0], "): ", std::strerror(spawned));
  }
  Helper helper(pid, fds[0]);
  ReplyReader reader(helper, limits, name);

  ReplyHeader header{};
  if (!reader.read(&header, sizeof header)) reader.fail_ended();
  if (header.kind == Reply::Error) {
    if (header.vertices_or_length > 65536) fail(name, "the import's error message is garbled");
    std::string text(header.vertices_or_length, '\0');
    if (!reader.read(text.data(), text.size())) reader.fail_ended();
    throw Error(text);
  }
  if (header.kind != Reply::Mesh) fail(name, "the import's reply is garbled");
  const uint64_t vertices = header.vertices_or_length, triangles = header.triangles;
  if (vertices > kMaxMeshVertices || triangles > kMaxMeshTriangles)
    fail(name, "the import's reply is garbled (", vertices, " vertices, ", triangles,
         " triangles)");
  std::ostringstream what;
  what << name << ": the mesh of " << vertices << " vertices and " << triangles << " triangles";
  if (limits.memory_in_use != 0)
    what << " (with " << format_bytes(limits.memory_in_use) << " in use)";
  check_memory_budget(limits.memory_in_use + mesh_bytes(vertices, triangles), what.str());

  Mesh mesh;
  mesh.positions.resize(3 * vertices);
  mesh.normals.resize(3 * vertices);
  mesh.indices.resize(3 * triangles);
  if (!reader.read(mesh.positions.data(), mesh.positions.size() * sizeof(float)) ||
      !reader.read(mesh.normals.data(), mesh.normals.size() * sizeof(float)) ||
      !reader.read(mesh.indices.data(), mesh.indices.size() * sizeof(uint32_t)))
    reader.fail_ended();
  helper.reap();
  return mesh;
}

int import_helper_main(int argc, char** argv) {
  // The arguments import_helper_command writes; anything else is a usage error.
  uint64_t budget = 0, memory_limit = 0;
  MeshLoadOptions options;
  options.isolate_import = false;
  std::optional<std::filesystem::path> file;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string_view option = argv[i];
    const char* value = argv[i + 1];
    if (option == "--memory-budget") {
      budget = std::strtoull(value, nullptr, 10);
    } else if (option == "--memory-limit") {
      memory_limit = std::strtoull(value, nullptr, 10);
    } else if (option == "--memory-in-use") {
      options.memory_in_use = std::strtoull(value, nullptr, 10);
    } else if (option == "--reference-folder") {
      options.reference_folders.emplace_back(value);
    } else if (option == "--file") {
      file = value;
    } else {
      file.reset();  // an option import_helper_command never writes
      break;
    }
  }
  if (!file || budget == 0 || memory_limit == 0) {
    std::fprintf(stderr,
                 "shadelab-import: the program load_mesh runs its imports in, not for use by "
                 "hand\n");
    return 2;
  }
  set_memory_budget(budget);
  // A crash is reported by the parent; a core file of it would only fill the disk.
  const rlimit no_core{0, 0};
  setrlimit(RLIMIT_CORE, &no_core);
#ifndef SHADELAB_SANITIZED
  // A hard bound besides the parent's watch: allocations past it fail at once.
  if (const uint64_t address_space = statm_bytes(getpid(), 0); address_space != 0) {
    const rlimit bound{rlim_t(address_space + memory_limit), rlim_t(address_space + memory_limit)};
    setrlimit(RLIMIT_AS, &bound);
  }
#endif
  const std::string name = file->string();
  bool sent = false;
  try {
    sent = write_mesh(STDOUT_FILENO, load_mesh(*file, options));
  } catch (const Error& error) {
    sent = write_error(STDOUT_FILENO, error.what());
  } catch (const std::bad_alloc&) {
    sent = write_error(STDOUT_FILENO, name + ": the import needed more than its memory limit of " +
                                          format_bytes(memory_limit));
  } catch (const std::exception& error) {
    sent = write_error(STDOUT_FILENO, name + ": the import failed: " + error.what());
  }
  return sent ? 0 : 3;
}

}  // namespace shadelab::detail
