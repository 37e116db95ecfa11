#include "shadelab/core/memory_budget.h"

#include <unistd.h>

#include <atomic>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "shadelab/core/types.h"

namespace shadelab {
namespace {

// 0: not set, the default applies.
std::atomic<uint64_t> configured_budget{0};

uint64_t default_budget() {
  const long pages = sysconf(_SC_PHYS_PAGES);
  const long page_size = sysconf(_SC_PAGE_SIZE);
  // Without an answer from the system, 4 GiB: what a small machine can spare.
  if (pages <= 0 || page_size <= 0) return uint64_t(4) << 30;
  return uint64_t(pages) * uint64_t(page_size) / 2;
}

}  // namespace

uint64_t memory_budget() {
  const uint64_t configured = configured_budget.load(std::memory_order_relaxed);
  if (configured != 0) return configured;
  static const uint64_t fallback = default_budget();
  return fallback;
}

void set_memory_budget(uint64_t bytes) {
  configured_budget.store(bytes, std::memory_order_relaxed);
}

void check_memory_budget(uint64_t bytes, std::string_view what) {
  const uint64_t budget = memory_budget();
  if (bytes <= budget) return;
  std::ostringstream message;
  message << what << " needs " << format_bytes(bytes) << ", more than the memory budget of "
          << format_bytes(budget) << " (shadelab --memory-budget, set_memory_budget)";
  throw Error(message.str());
}

std::string format_bytes(uint64_t bytes) {
  static constexpr const char* kUnits[] = {"KiB", "MiB", "GiB", "TiB", "PiB", "EiB"};
  if (bytes < 1024) return std::to_string(bytes) + (bytes == 1 ? " byte" : " bytes");
  double value = double(bytes) / 1024;
  int unit = 0;
  while (value >= 1024 && unit + 1 < int(std::size(kUnits))) {
    value /= 1024;
    ++unit;
  }
  char text[32];
  std::snprintf(text, sizeof text,
                value < 10    ? "%.2f %s"
                : value < 100 ? "%.1f %s"
                              : "%.0f %s",
                value, kUnits[unit]);
  return text;
}

uint64_t parse_bytes(std::string_view text) {
  auto invalid = [&](const char* why) -> Error {
    return Error("memory size '" + std::string(text) + "' " + why +
                 "; write bytes or a number with KiB, MiB, GiB or TiB, e.g. 4GiB");
  };
  double number = 0;
  const char* end = text.data() + text.size();
  const auto [unit_start, error] = std::from_chars(text.data(), end, number);
  if (error != std::errc() || !std::isfinite(number)) throw invalid("does not start with a number");
  std::string unit(unit_start, end);
  while (!unit.empty() && unit.front() == ' ') unit.erase(unit.begin());
  for (char& c : unit) c = char(std::toupper(static_cast<unsigned char>(c)));
  int shift = -1;
  if (unit.empty() || unit == "B") shift = 0;
  if (unit == "K" || unit == "KB" || unit == "KIB") shift = 10;
  if (unit == "M" || unit == "MB" || unit == "MIB") shift = 20;
  if (unit == "G" || unit == "GB" || unit == "GIB") shift = 30;
  if (unit == "T" || unit == "TB" || unit == "TIB") shift = 40;
  if (shift < 0) throw invalid("has an unknown unit");
  const double bytes = std::ldexp(number, shift);
  if (!(bytes >= 1)) throw invalid("is less than one byte");
  if (bytes >= 0x1p63) throw invalid("is too large");
  return uint64_t(bytes);
}

}  // namespace shadelab
