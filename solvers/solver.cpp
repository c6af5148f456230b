#include "solvers/solver.hpp"

#include "model/errors.hpp"
#include "model/number_text.hpp"

#include <malloc.h>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <stdexcept>

#include <fcntl.h>
#include <unistd.h>

namespace platoon {
namespace {

/// How often the resident size is read: /proc costs a few microseconds, and the searches
/// add a few megabytes at most in this time (they ask before their large allocations).
constexpr auto kMemoryPollInterval = std::chrono::milliseconds(5);

}  // namespace

std::string to_string(Status status) {
  switch (status) {
    case Status::equilibrium:
      return "equilibrium";
    case Status::local_optimum:
      return "local-optimum";
    case Status::optimal:
      return "optimal";
    case Status::limit_reached:
      return "limit-reached";
    case Status::cycle:
      return "cycle";
  }
  return "unknown";
}

std::string to_string(StopReason reason) {
  switch (reason) {
    case StopReason::none:
      return "";
    case StopReason::time_limit:
      return "time-limit";
    case StopReason::node_limit:
      return "node-limit";
    case StopReason::memory_limit:
      return "memory-limit";
    case StopReason::cancelled:
      return "cancelled";
    case StopReason::size_cap:
      return "size-cap";
    case StopReason::lambda_limit:
      return "lambda-limit";
    case StopReason::path_lost:
      return "path-lost";
  }
  return "unknown";
}

std::string to_string(const OptionValue& value) {
  struct Visitor {
    std::string operator()(bool b) const { return b ? "true" : "false"; }
    std::string operator()(std::int64_t n) const { return std::to_string(n); }
    std::string operator()(double x) const { return shortest_text(x); }
    std::string operator()(const std::string& s) const { return s; }
  };
  return std::visit(Visitor{}, value);
}

const OptionValue& OptionValues::at(const std::string& name) const {
  auto it = values_.find(name);
  // The registry fills every default before a solve: a missing name is a bug.
  if (it == values_.end()) throw std::logic_error("solver option \"" + name + "\" was not resolved");
  return it->second;
}

std::string limit_problem(const std::string& name, const std::string& text) {
  char* end = nullptr;
  const double x = std::strtod(text.c_str(), &end);
  const bool number = !text.empty() && *end == '\0';
  if (name == "time-limit") {
    if (!number || !(x >= 0) || x > 1e9) return "expected a number of seconds in [0, 1e9], got \"" + text + "\"";
  } else if (name == "node-limit") {
    if (!number || !(x >= 0) || x > 0x1p62 || x != std::floor(x)) {
      return "expected a whole number of nodes in [0, 4611686018427387904], got \"" + text + "\"";
    }
  } else if (name == "memory-limit") {
    if (!number || !(x >= 1) || x > 1e7) return "expected MiB of resident memory in [1, 1e7], got \"" + text + "\"";
  } else {
    throw std::logic_error("limit_problem: no limit called " + name);
  }
  return {};
}

Limits checked_limits(double time_seconds, double nodes, double memory_mib) {
  const auto check = [](const char* name, double value) {
    const std::string problem = limit_problem(name, shortest_text(value));
    if (!problem.empty()) throw InvalidInput(name, problem);
  };
  check("time-limit", time_seconds);
  check("node-limit", nodes);
  check("memory-limit", memory_mib);
  Limits limits;
  limits.time_seconds = time_seconds;
  limits.nodes = static_cast<std::int64_t>(nodes);
  limits.memory_bytes = static_cast<std::size_t>(memory_mib * 1024 * 1024);
  return limits;
}

std::size_t resident_bytes() {
  // Opened once and read with pread: opening /proc for every poll cost more than reading.
  static const int fd = ::open("/proc/self/statm", O_RDONLY | O_CLOEXEC);
  static const std::size_t page = static_cast<std::size_t>(::sysconf(_SC_PAGESIZE));
  if (fd < 0) return 0;
  char text[128];
  const ssize_t got = ::pread(fd, text, sizeof text - 1, 0);
  if (got <= 0) return 0;
  text[got] = '\0';
  unsigned long size = 0, resident = 0;
  if (std::sscanf(text, "%lu %lu", &size, &resident) != 2) return 0;
  return static_cast<std::size_t>(resident) * page;
}

StopWatch::StopWatch(const Limits& limits, const std::atomic<bool>* cancel)
    : start_(std::chrono::steady_clock::now()), limits_(limits), cancel_(cancel), memory_checked_(start_) {}

bool StopWatch::should_stop() {
  if (reason_ != StopReason::none) return true;
  if (cancel_ != nullptr && cancel_->load(std::memory_order_relaxed)) return stop(StopReason::cancelled);
  const auto now = std::chrono::steady_clock::now();
  if (limits_.time_seconds > 0 && std::chrono::duration<double>(now - start_).count() >= limits_.time_seconds) {
    return stop(StopReason::time_limit);
  }
  if (now - memory_checked_ >= kMemoryPollInterval) {
    memory_checked_ = now;
    if (memory_above(0)) return stop(StopReason::memory_limit);
  }
  return false;
}

std::size_t StopWatch::memory_headroom() const {
  if (limits_.memory_bytes == 0) return std::numeric_limits<std::size_t>::max();
  const std::size_t resident = resident_bytes();
  return resident < limits_.memory_bytes ? limits_.memory_bytes - resident : 0;
}

bool StopWatch::would_exceed_memory(std::size_t bytes) {
  if (memory_above(bytes)) return stop(StopReason::memory_limit);
  return false;
}

bool StopWatch::memory_above(std::size_t extra) {
  if (limits_.memory_bytes == 0) return false;
  // The resident size is the process's, so one reading serves every watch for a poll
  // interval: a worst-case search solves 10^4 tiny games a second, and reading /proc for
  // each of them took a third of its time. Passing the limit is always confirmed afresh.
  static std::atomic<std::size_t> last_resident{0};
  static std::atomic<std::int64_t> last_read{0};  // steady-clock nanoseconds; 0: never
  const std::int64_t now =
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch()).count();
  const std::int64_t read = last_read.load(std::memory_order_relaxed);
  std::size_t resident = last_resident.load(std::memory_order_relaxed);
  if (read == 0 || now - read >= std::chrono::nanoseconds(kMemoryPollInterval).count()) {
    resident = resident_bytes();
    last_resident.store(resident, std::memory_order_relaxed);
    last_read.store(now, std::memory_order_relaxed);
  }
  if (resident + extra <= limits_.memory_bytes) return false;
  // Memory freed by an earlier solve may still be held by the allocator: hand it back to
  // the system before concluding that this solve is over its limit.
  ::malloc_trim(0);
  resident = resident_bytes();
  last_resident.store(resident, std::memory_order_relaxed);
  return resident + extra > limits_.memory_bytes;
}

std::string StopWatch::message() const {
  switch (reason_) {
    case StopReason::none:
      return "";
    case StopReason::time_limit:
      return "time limit reached";
    case StopReason::node_limit:
      return "node limit reached";
    case StopReason::memory_limit:
      return "memory limit reached";
    case StopReason::cancelled:
      return "interrupted";
    case StopReason::size_cap:
      return "size cap reached";
    case StopReason::lambda_limit:
      return "largest lambda reached";
    case StopReason::path_lost:
      return "the path was lost";
  }
  return "stopped";
}

void mark_stopped(Result& result, const StopWatch& watch, const std::string& where) {
  result.status = Status::limit_reached;
  result.stop = watch.reason();
  result.message = watch.message() + where;
}

}  // namespace platoon
