#include "isolated_import.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <new>
#include <optional>
#include <sstream>
#include <string_view>

#include "file_checks.h"
#include "shadelab/pipeline/memory_budget.h"

// Sanitizers reserve terabytes of address space for their shadow memory, so an address-
// space limit cannot bound a sanitized child; the parent's watch of its resident memory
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

// How often the parent looks at the child's clock and memory while it waits: often enough
// that a child allocating as fast as it can passes its limit by a few hundred MiB at most.
constexpr std::chrono::milliseconds kWatchInterval{10};

// The message's first bytes: what follows is a mesh or an error text.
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

// ---- The child ----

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

[[noreturn]] void run_child(int fd, const std::function<Mesh()>& import, const ImportLimits& limits,
                            const std::string& name) {
  // A crash is reported by the parent; a core file of it would only fill the disk.
  const rlimit no_core{0, 0};
  setrlimit(RLIMIT_CORE, &no_core);
#ifndef SHADELAB_SANITIZED
  // A hard bound besides the parent's watch: allocations past it fail at once.
  const uint64_t address_space = statm_bytes(getpid(), 0);
  if (address_space != 0) {
    const rlimit bound{rlim_t(address_space + limits.memory),
                       rlim_t(address_space + limits.memory)};
    setrlimit(RLIMIT_AS, &bound);
  }
#endif
  // First the resident memory the child starts with (what it shares with the parent),
  // which the parent's watch then subtracts.
  const uint64_t resident_at_start = statm_bytes(getpid(), 1);
  bool sent = write_all(fd, &resident_at_start, sizeof resident_at_start);
  try {
    const Mesh mesh = import();
    const ReplyHeader header{Reply::Mesh, 0, mesh.vertex_count(), mesh.triangle_count()};
    sent = sent && write_all(fd, &header, sizeof header) &&
           write_all(fd, mesh.positions.data(), mesh.positions.size() * sizeof(float)) &&
           write_all(fd, mesh.normals.data(), mesh.normals.size() * sizeof(float)) &&
           write_all(fd, mesh.indices.data(), mesh.indices.size() * sizeof(uint32_t));
  } catch (const Error& error) {
    sent = sent && write_error(fd, error.what());
  } catch (const std::bad_alloc&) {
    sent = sent && write_error(fd, name + ": the import needed more than its memory limit of " +
                                       format_bytes(limits.memory));
  } catch (const std::exception& error) {
    sent = sent && write_error(fd, name + ": the import failed: " + error.what());
  }
  // _exit: the parent's exit handlers and static destructors belong to the parent.
  _exit(sent ? 0 : 3);
}

// ---- The parent ----

// The child, killed and reaped unless it already was, and the pipe's read end.
class Child {
 public:
  Child(pid_t pid, int fd) : pid_(pid), fd_(fd) {}
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;
  ~Child() {
    if (!reaped_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    close(fd_);
  }
  pid_t pid() const { return pid_; }
  int fd() const { return fd_; }
  // Waits for the child to end (it has closed the pipe) and returns its wait status.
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
  ReplyReader(Child& child, const ImportLimits& limits, const std::string& name)
      : child_(child), limits_(limits), name_(name), start_(std::chrono::steady_clock::now()) {}

  // From the child's first message on, its memory is watched too.
  void watch_memory_above(uint64_t resident_at_start) { resident_at_start_ = resident_at_start; }

  // Reads `size` bytes; false when the child closed the pipe first. Throws past a limit.
  bool read(void* data, size_t size) {
    char* bytes = static_cast<char*>(data);
    while (size > 0) {
      watch();
      pollfd ready{child_.fd(), POLLIN, 0};
      const int events = poll(&ready, 1, int(kWatchInterval.count()));
      if (events < 0 && errno != EINTR)
        fail(name_, "the import's pipe failed: ", std::strerror(errno));
      if (events <= 0) continue;
      const ssize_t got = ::read(child_.fd(), bytes, size);
      if (got < 0 && errno == EINTR) continue;
      if (got <= 0) return false;
      bytes += got;
      size -= size_t(got);
    }
    return true;
  }

  // Why the child ended without a whole reply.
  [[noreturn]] void fail_ended() {
    const int status = child_.reap();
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
    if (!resident_at_start_) return;
    const uint64_t resident = statm_bytes(child_.pid(), 1);
    if (resident > *resident_at_start_ && resident - *resident_at_start_ > limits_.memory)
      fail(name_, "the import used more than ", format_bytes(limits_.memory),
           " of memory and was stopped (the memory budget: set_memory_budget, "
           "shadelab --memory-budget)");
  }

  Child& child_;
  const ImportLimits& limits_;
  const std::string& name_;
  const std::chrono::steady_clock::time_point start_;
  std::optional<uint64_t> resident_at_start_;
};

}  // namespace

Mesh import_in_child_process(const std::function<Mesh()>& import, const ImportLimits& limits,
                             const std::string& name) {
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) fail(name, "cannot start the import: ", std::strerror(errno));
  const pid_t pid = fork();
  if (pid < 0) {
    const int error = errno;
    close(fds[0]);
    close(fds[1]);
    fail(name, "cannot start the import: ", std::strerror(error));
  }
  if (pid == 0) {
    close(fds[0]);
    run_child(fds[1], import, limits, name);
  }
  close(fds[1]);
  Child child(pid, fds[0]);
  ReplyReader reader(child, limits, name);

  uint64_t resident_at_start = 0;
  if (!reader.read(&resident_at_start, sizeof resident_at_start)) reader.fail_ended();
  reader.watch_memory_above(resident_at_start);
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
  child.reap();
  return mesh;
}

}  // namespace shadelab::detail
