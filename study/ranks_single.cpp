// The ranks of a build without MPI: one process, rank 0 of 1.
#include <cstdlib>
#include <stdexcept>

#include "study/ranks.hpp"

namespace platoon {

namespace {

int launcher_variable(const char* open_mpi, const char* pmi, int otherwise) {
  for (const char* name : {open_mpi, pmi}) {
    if (const char* value = std::getenv(name)) return std::atoi(value);
  }
  return otherwise;
}

}  // namespace

Ranks::Ranks()
    : rank_(launcher_variable("OMPI_COMM_WORLD_RANK", "PMI_RANK", 0)),
      size_(launcher_variable("OMPI_COMM_WORLD_SIZE", "PMI_SIZE", 1)) {}

bool Ranks::has_mpi() const { return false; }
Ranks::~Ranks() = default;

Ranks& Ranks::world() {
  static Ranks ranks;
  return ranks;
}

void Ranks::abort(int) {}

void Ranks::agree(const std::function<void()>& step) { step(); }

std::optional<RankMessage> Ranks::poll() { return std::nullopt; }

void Ranks::send_items(int, const std::vector<std::uint64_t>&) { throw std::logic_error("no other ranks"); }
std::vector<std::uint64_t> Ranks::request_items() { throw std::logic_error("no rank 0 to ask"); }
void Ranks::send_row(std::uint64_t, const std::string&) { throw std::logic_error("no rank 0 to send to"); }
void Ranks::send_failure(const std::string&) { throw std::logic_error("no rank 0 to send to"); }
void Ranks::send_bye() { throw std::logic_error("no rank 0 to send to"); }

}  // namespace platoon
