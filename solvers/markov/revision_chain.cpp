#include "solvers/markov/revision_chain.hpp"

#include <algorithm>
#include <boost/graph/compressed_sparse_row_graph.hpp>
#include <boost/graph/strong_components.hpp>
#include <cstring>
#include <numeric>
#include <unordered_map>

#include "solvers/markov/sparse_lu.hpp"

namespace platoon {
namespace {

/// State numbers by profile: open addressing over the chain's own flat profile storage, so
/// a profile is stored once however many steps lead to it.
class ProfileIndex {
 public:
  explicit ProfileIndex(const RevisionChain& chain) : chain_(chain), table_(1024, -1) {}

  /// The state of `profile`, or -1.
  int find(std::span<const int> profile, std::uint64_t hash) const {
    for (std::size_t k = hash & (table_.size() - 1);; k = (k + 1) & (table_.size() - 1)) {
      const int s = table_[k];
      if (s < 0) return -1;
      if (std::equal(profile.begin(), profile.end(), chain_.profile(s).begin())) return s;
    }
  }
  /// Records that state `s` (already stored in the chain) has this hash.
  void insert(int s, std::uint64_t hash) {
    if (2 * (used_ + 1) > table_.size()) grow();
    place(s, hash);
    ++used_;
  }
  static std::uint64_t hash(std::span<const int> profile) {
    std::uint64_t h = 0x9e3779b97f4a7c15ULL;
    for (const int v : profile) {
      h ^= static_cast<std::uint64_t>(static_cast<std::uint32_t>(v)) + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2);
    }
    h ^= h >> 33;
    h *= 0xff51afd7ed558ccdULL;
    h ^= h >> 33;
    return h;
  }

 private:
  void place(int s, std::uint64_t hash) {
    std::size_t k = hash & (table_.size() - 1);
    while (table_[k] >= 0) k = (k + 1) & (table_.size() - 1);
    table_[k] = s;
  }
  void grow() {
    std::vector<int> old(table_.size() * 2, -1);
    old.swap(table_);
    for (const int s : old) {
      if (s >= 0) place(s, hash(chain_.profile(s)));
    }
  }

  const RevisionChain& chain_;
  std::vector<int> table_;
  std::size_t used_ = 0;
};

using StepGraph = boost::compressed_sparse_row_graph<boost::directedS>;

/// Component of every state and the number of components.
int strong_components_of(const RevisionChain& chain, std::vector<int>& component) {
  std::vector<std::pair<int, int>> edges;
  edges.reserve(chain.target.size());
  for (int s = 0; s < chain.states(); ++s) {
    for (auto k = chain.row_start[static_cast<std::size_t>(s)]; k < chain.row_start[static_cast<std::size_t>(s) + 1];
         ++k) {
      edges.emplace_back(s, chain.target[static_cast<std::size_t>(k)]);
    }
  }
  const StepGraph graph(boost::edges_are_sorted, edges.begin(), edges.end(), static_cast<std::size_t>(chain.states()));
  component.assign(static_cast<std::size_t>(chain.states()), -1);
  return static_cast<int>(boost::strong_components(
      graph, boost::make_iterator_property_map(component.begin(), boost::get(boost::vertex_index, graph))));
}

/// Expected visits to each state of a component that mass `inflow` enters, for the chain
/// restricted to it (leaving it ends the count): x (I - Q_C) = inflow, solved as
/// (I - Q_C)^T x = inflow.
std::vector<double> expected_visits(const RevisionChain& chain, const std::vector<int>& members,
                                    const std::vector<int>& local, const std::vector<int>& component, int c,
                                    const std::vector<double>& inflow) {
  const auto n = static_cast<std::int64_t>(members.size());
  SparseMatrix a(n);
  std::vector<double> b(members.size());
  for (std::size_t k = 0; k < members.size(); ++k) {
    const int s = members[k];
    a.add(static_cast<std::int64_t>(k), static_cast<std::int64_t>(k), chain.leave[static_cast<std::size_t>(s)]);
    b[k] = inflow[static_cast<std::size_t>(s)];
    for (auto e = chain.row_start[static_cast<std::size_t>(s)]; e < chain.row_start[static_cast<std::size_t>(s) + 1];
         ++e) {
      const int t = chain.target[static_cast<std::size_t>(e)];
      if (component[static_cast<std::size_t>(t)] != c) continue;
      a.add(local[static_cast<std::size_t>(t)], static_cast<std::int64_t>(k),
            -chain.probability[static_cast<std::size_t>(e)]);
    }
  }
  return a.solve(b, std::size_t{1} << 40);
}

/// The stationary distribution of the chain restricted to a closed component: pi (I - P) =
/// 0 with one equation replaced by sum pi = 1.
std::vector<double> closed_stationary(const RevisionChain& chain, const std::vector<int>& members,
                                      const std::vector<int>& local) {
  const auto n = static_cast<std::int64_t>(members.size());
  SparseMatrix a(n);
  for (std::size_t k = 0; k < members.size(); ++k) {
    const int s = members[k];
    // Row j of (I - P)^T holds column j of I - P; row 0 becomes the normalisation.
    a.add(0, static_cast<std::int64_t>(k), 1.0);
    if (k != 0)
      a.add(static_cast<std::int64_t>(k), static_cast<std::int64_t>(k), chain.leave[static_cast<std::size_t>(s)]);
    for (auto e = chain.row_start[static_cast<std::size_t>(s)]; e < chain.row_start[static_cast<std::size_t>(s) + 1];
         ++e) {
      const int j = local[static_cast<std::size_t>(chain.target[static_cast<std::size_t>(e)])];
      if (j != 0) a.add(j, static_cast<std::int64_t>(k), -chain.probability[static_cast<std::size_t>(e)]);
    }
  }
  std::vector<double> b(members.size(), 0.0);
  b[0] = 1;
  return a.solve(b, std::size_t{1} << 40);
}

}  // namespace

void StepList::add_move(std::span<const int> from, int i, int slot, double probability) {
  if (!room()) return;
  slots_.insert(slots_.end(), from.begin(), from.end());
  slots_[slots_.size() - from.size() + static_cast<std::size_t>(i)] = slot;
  probabilities_.push_back(probability);
}

void StepList::add(std::span<const int> to, double probability) {
  if (!room()) return;
  slots_.insert(slots_.end(), to.begin(), to.end());
  probabilities_.push_back(probability);
}

RevisionChain explore(RevisionProcess& process, const Profile& start, std::int64_t max_states, StopWatch& watch) {
  RevisionChain chain;
  chain.width = process.width();
  chain.slots = start;
  chain.row_start.push_back(0);
  ProfileIndex index(chain);
  index.insert(0, ProfileIndex::hash(start));
  std::int64_t found = 1;
  StepList steps(chain.width);
  Profile from(start.size());
  for (int s = 0; s < static_cast<int>(found); ++s) {
    if (watch.count_node()) {
      chain.complete = false;
      chain.stop = watch.reason();
      break;
    }
    // What one state's steps may hold: a third of the headroom, since a growing vector
    // holds its old and its doubled buffer. Read afresh (a /proc read) every 1,024 states,
    // and at every state whose steps are large enough to make the read negligible.
    if ((s & 1023) == 0 || steps.wanted_bytes() > (std::size_t{1} << 20)) {
      steps.cap_bytes(watch.memory_headroom() / 3);
    }
    const std::span<const int> here = chain.profile(s);
    std::copy(here.begin(), here.end(), from.begin());  // the storage may move below
    steps.clear();
    process.steps(from, steps);
    // A state of a wide game takes long to expand: the clock is looked at after each one
    // whose steps were large, not only every 64 states.
    const bool wide = steps.wanted_bytes() > (std::size_t{1} << 20);
    if ((steps.over() && watch.would_exceed_memory(steps.wanted_bytes())) || (wide && watch.should_stop())) {
      chain.complete = false;
      chain.stop = watch.reason();
      break;
    }
    double leave = 0;
    for (std::size_t k = 0; k < steps.size(); ++k) {
      const std::span<const int> to = steps.profile(k);
      const std::uint64_t h = ProfileIndex::hash(to);
      int t = index.find(to, h);
      if (t < 0) {
        if (found >= max_states) {
          chain.complete = false;
          chain.stop = StopReason::size_cap;
          break;
        }
        if (watch.would_exceed_memory(to.size() * sizeof(int) * 4)) {
          chain.complete = false;
          chain.stop = watch.reason();
          break;
        }
        t = static_cast<int>(found++);
        chain.slots.insert(chain.slots.end(), to.begin(), to.end());
        index.insert(t, h);
      }
      chain.target.push_back(t);
      chain.probability.push_back(steps.probability(k));
      leave += steps.probability(k);
    }
    if (!chain.complete) break;
    chain.row_start.push_back(static_cast<std::int64_t>(chain.target.size()));
    chain.leave.push_back(leave);
  }
  return chain;
}

Absorption absorb(const RevisionChain& chain) {
  const auto n = static_cast<std::size_t>(chain.states());
  std::vector<int> component;
  Absorption out;
  out.components = strong_components_of(chain, component);
  const auto components = static_cast<std::size_t>(out.components);

  // Members of each component, and the condensation's edges for a topological order.
  std::vector<std::vector<int>> members(components);
  for (std::size_t s = 0; s < n; ++s) members[static_cast<std::size_t>(component[s])].push_back(static_cast<int>(s));
  std::vector<int> indegree(components, 0);
  std::vector<bool> leaves(components, false);
  for (std::size_t s = 0; s < n; ++s) {
    for (auto e = chain.row_start[s]; e < chain.row_start[s + 1]; ++e) {
      const int c = component[s], d = component[static_cast<std::size_t>(chain.target[static_cast<std::size_t>(e)])];
      if (c != d) {
        ++indegree[static_cast<std::size_t>(d)];
        leaves[static_cast<std::size_t>(c)] = true;
      }
    }
  }
  std::vector<int> ready;
  for (std::size_t c = 0; c < components; ++c) {
    if (indegree[c] == 0) ready.push_back(static_cast<int>(c));
    out.largest_component = std::max(out.largest_component, static_cast<int>(members[c].size()));
  }

  std::vector<double> inflow(n, 0.0);
  inflow[0] = 1;
  std::vector<int> local(n, -1);
  while (!ready.empty()) {
    const int c = ready.back();
    ready.pop_back();
    const std::vector<int>& in = members[static_cast<std::size_t>(c)];
    for (std::size_t k = 0; k < in.size(); ++k) local[static_cast<std::size_t>(in[k])] = static_cast<int>(k);
    if (!leaves[static_cast<std::size_t>(c)]) {
      SinkComponent sink;
      sink.states = in;
      for (const int s : in) sink.probability += inflow[static_cast<std::size_t>(s)];
      sink.stationary = in.size() == 1 ? std::vector<double>{1.0} : closed_stationary(chain, in, local);
      out.sinks.push_back(std::move(sink));
    } else {
      std::vector<double> visits;
      if (in.size() == 1) {
        const auto s = static_cast<std::size_t>(in[0]);
        visits = {inflow[s] / chain.leave[s]};
      } else {
        visits = expected_visits(chain, in, local, component, c, inflow);
      }
      for (std::size_t k = 0; k < in.size(); ++k) {
        const auto s = static_cast<std::size_t>(in[k]);
        out.expected_steps += visits[k];
        out.expected_moves += visits[k] * chain.leave[s];
        for (auto e = chain.row_start[s]; e < chain.row_start[s + 1]; ++e) {
          const auto t = static_cast<std::size_t>(chain.target[static_cast<std::size_t>(e)]);
          if (component[t] != c) inflow[t] += visits[k] * chain.probability[static_cast<std::size_t>(e)];
        }
      }
    }
    // Successor components whose every predecessor is done are ready.
    for (const int s : in) {
      for (auto e = chain.row_start[static_cast<std::size_t>(s)]; e < chain.row_start[static_cast<std::size_t>(s) + 1];
           ++e) {
        const int d = component[static_cast<std::size_t>(chain.target[static_cast<std::size_t>(e)])];
        if (d != c && --indegree[static_cast<std::size_t>(d)] == 0) ready.push_back(d);
      }
    }
  }
  std::sort(out.sinks.begin(), out.sinks.end(),
            [](const SinkComponent& a, const SinkComponent& b) { return a.states.front() < b.states.front(); });
  return out;
}

}  // namespace platoon
