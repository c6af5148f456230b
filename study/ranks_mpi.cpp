// The ranks of an MPI launch (Open MPI in the Debian build). Rank 0 holds the work queue;
// the messages are small (an item number, a CSV row), so plain blocking sends suffice.
// Only the C API is used: no C++ bindings (Open MPI and MPICH would pull in their libraries).
#define OMPI_SKIP_MPICXX 1
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <thread>
#include <vector>

#include "model/errors.hpp"
#include "study/ranks.hpp"

namespace platoon {
namespace {

enum Tag : int { kRequest = 1, kItem, kRow, kFailure, kBye, kAgree };

/// Started by an MPI launcher: mpirun/mpiexec of Open MPI or MPICH, or srun with PMI/PMIx.
bool launched_by_mpi() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"}) {
    if (std::getenv(name) != nullptr) return true;
  }
  return false;
}

void send_text(int tag, std::uint64_t item, const std::string& text) {
  std::vector<char> bytes(sizeof item + text.size());
  std::memcpy(bytes.data(), &item, sizeof item);
  std::memcpy(bytes.data() + sizeof item, text.data(), text.size());
  MPI_Send(bytes.data(), static_cast<int>(bytes.size()), MPI_BYTE, 0, tag, MPI_COMM_WORLD);
}

}  // namespace

Ranks::Ranks() {
  if (!launched_by_mpi()) return;
  int provided = 0;
  MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
  initialised_ = true;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
  char version[MPI_MAX_LIBRARY_VERSION_STRING];
  int length = 0;
  MPI_Get_library_version(version, &length);
  library_.assign(version, static_cast<std::size_t>(length));
  if (const std::size_t comma = library_.find(','); comma != std::string::npos) library_.resize(comma);
}

bool Ranks::has_mpi() const { return true; }

Ranks::~Ranks() {
  if (initialised_) MPI_Finalize();
}

Ranks& Ranks::world() {
  static Ranks ranks;
  return ranks;
}

void Ranks::abort(int status) {
  if (distributed()) MPI_Abort(MPI_COMM_WORLD, status);
}

void Ranks::agree(const std::function<void()>& step) {
  if (!distributed()) {
    step();
    return;
  }
  std::exception_ptr failure;
  std::string what;
  int invalid_input = 0;
  try {
    step();
  } catch (const InvalidInput& e) {
    failure = std::current_exception();
    what = e.what();
    invalid_input = 1;
  } catch (const std::exception& e) {
    failure = std::current_exception();
    what = e.what();
  }
  int mine = failure ? rank_ : size_, first = size_;
  MPI_Allreduce(&mine, &first, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
  if (first == size_) return;
  // Every rank exits with the status of the first failure: 2 for bad input, 70 for a bug.
  int status = invalid_input != 0 ? 2 : 70;
  MPI_Bcast(&status, 1, MPI_INT, first, MPI_COMM_WORLD);
  if (rank_ == 0 && first == 0) std::rethrow_exception(failure);
  // The first failing rank is not 0: it sends rank 0 its reason, which rank 0 reports.
  if (first != 0 && rank_ == first) {
    send_text(kAgree, 0, what);
  } else if (first != 0 && rank_ == 0) {
    MPI_Status probe;
    MPI_Probe(first, kAgree, MPI_COMM_WORLD, &probe);
    int count = 0;
    MPI_Get_count(&probe, MPI_BYTE, &count);
    std::vector<char> bytes(static_cast<std::size_t>(count));
    MPI_Recv(bytes.data(), count, MPI_BYTE, first, kAgree, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    const std::string reason(bytes.data() + sizeof(std::uint64_t), bytes.size() - sizeof(std::uint64_t));
    if (status == 2) throw InvalidInput("rank " + std::to_string(first), reason);
    throw std::runtime_error("rank " + std::to_string(first) + ": " + reason);
  }
  throw RankStopped(status);
}

std::optional<RankMessage> Ranks::poll() {
  int waiting = 0;
  MPI_Status status;
  MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &waiting, &status);
  if (waiting == 0) return std::nullopt;
  int count = 0;
  MPI_Get_count(&status, MPI_BYTE, &count);
  std::vector<char> bytes(static_cast<std::size_t>(count));
  MPI_Recv(bytes.data(), count, MPI_BYTE, status.MPI_SOURCE, status.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  RankMessage m;
  m.from = status.MPI_SOURCE;
  switch (status.MPI_TAG) {
    case kRequest:
      m.kind = RankMessage::Kind::request;
      return m;
    case kBye:
      m.kind = RankMessage::Kind::bye;
      return m;
    case kRow:
      m.kind = RankMessage::Kind::row;
      break;
    case kFailure:
      m.kind = RankMessage::Kind::failure;
      break;
    default:
      throw std::logic_error("unexpected MPI message tag " + std::to_string(status.MPI_TAG));
  }
  if (bytes.size() < sizeof m.item) throw std::logic_error("short MPI message");
  std::memcpy(&m.item, bytes.data(), sizeof m.item);
  m.text.assign(bytes.data() + sizeof m.item, bytes.size() - sizeof m.item);
  return m;
}

void Ranks::send_items(int to, const std::vector<std::uint64_t>& items) {
  MPI_Send(items.data(), static_cast<int>(items.size()), MPI_UINT64_T, to, kItem, MPI_COMM_WORLD);
}

std::vector<std::uint64_t> Ranks::request_items() {
  MPI_Send(nullptr, 0, MPI_BYTE, 0, kRequest, MPI_COMM_WORLD);
  MPI_Status status;
  for (;;) {
    int arrived = 0;
    MPI_Iprobe(0, kItem, MPI_COMM_WORLD, &arrived, &status);
    if (arrived != 0) break;
    std::this_thread::sleep_for(std::chrono::microseconds(50));
  }
  int count = 0;
  MPI_Get_count(&status, MPI_UINT64_T, &count);
  std::vector<std::uint64_t> items(static_cast<std::size_t>(count));
  MPI_Recv(items.data(), count, MPI_UINT64_T, 0, kItem, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  return items;
}

void Ranks::send_row(std::uint64_t item, const std::string& text) { send_text(kRow, item, text); }
void Ranks::send_failure(const std::string& what) { send_text(kFailure, 0, what); }
void Ranks::send_bye() { MPI_Send(nullptr, 0, MPI_BYTE, 0, kBye, MPI_COMM_WORLD); }

}  // namespace platoon
