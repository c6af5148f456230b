#pragma once
/// The processes a study runs on: this one alone, or the ranks of an MPI launch
/// (`mpirun -np K platoon study ...`). This is the study library's only view of MPI: in a
/// build without it (PLATOON_WITH_MPI off), and in a process no MPI launcher started,
/// every process is rank 0 of 1 and nothing here talks to anyone.
///
/// The traffic is a work queue held by rank 0: another rank asks for an item, solves it
/// and sends the row back. Only the thread that created the ranks calls MPI
/// (MPI_THREAD_FUNNELED), so solver threads never touch it.

#include <cstdint>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace platoon {

/// What a rank other than 0 tells rank 0.
struct RankMessage {
  enum class Kind { request, row, failure, bye };
  Kind kind = Kind::request;
  int from = 0;
  std::uint64_t item = 0;  ///< row: which item
  std::string text;        ///< row: the encoded row; failure: what went wrong
};

/// Thrown on a rank when the study stops because of what another rank reported; rank 0
/// says why, so this rank stays quiet and exits with `status`.
class RankStopped : public std::runtime_error {
 public:
  explicit RankStopped(int status) : std::runtime_error("stopped by another rank"), status_(status) {}
  int status() const { return status_; }

 private:
  int status_;
};

class Ranks {
 public:
  /// This process's ranks. On the first call, MPI is initialised when the build has it
  /// and an MPI launcher started the process (Open MPI, MPICH or PMIx variables).
  static Ranks& world();

  int rank() const { return rank_; }
  int size() const { return size_; }
  bool distributed() const { return size_ > 1; }
  /// False in a build without MPI. Such a build started by an MPI launcher still learns
  /// its rank and size from the launcher's variables, so that it can refuse to run as K
  /// processes that would each write the whole study.
  bool has_mpi() const;
  /// "Open MPI v4.1.4" or the like; empty when not distributed.
  const std::string& library() const { return library_; }

  /// Collective: runs `step` here; if it threw on any rank, throws on every rank. Rank 0
  /// throws the first failing rank's error (an InvalidInput stays one, prefixed with the
  /// rank when it is not 0); the other ranks throw RankStopped.
  void agree(const std::function<void()>& step);

  // Rank 0.
  /// A message from another rank, or none waiting.
  std::optional<RankMessage> poll();
  /// Answers a request: the next items, or none (no more work).
  void send_items(int to, const std::vector<std::uint64_t>& items);

  // Other ranks.
  /// Asks rank 0 for work and waits for its answer (empty: no more work). Waits by
  /// polling with short sleeps rather than in MPI_Recv, which spins in Open MPI and would
  /// take the core from this rank's solver threads.
  std::vector<std::uint64_t> request_items();
  void send_row(std::uint64_t item, const std::string& text);
  void send_failure(const std::string& what);
  void send_bye();

  /// Ends every rank at once (MPI_Abort) after an error on this one that the others
  /// cannot know of; nothing when not distributed.
  void abort(int status);

  Ranks(const Ranks&) = delete;
  Ranks& operator=(const Ranks&) = delete;
  ~Ranks();

 private:
  Ranks();
  int rank_ = 0;
  int size_ = 1;
  bool initialised_ = false;
  std::string library_;
};

}  // namespace platoon
