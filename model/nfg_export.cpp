#include "model/nfg_export.hpp"

#include <limits>
#include <memory>
#include <sstream>

#include "model/errors.hpp"
#include "model/exact_payoffs.hpp"
#include "model/game_state.hpp"
#include "model/number_text.hpp"

namespace platoon {
namespace {

std::string quoted(const std::string& text) {
  std::string out = "\"";
  for (char c : text) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

}  // namespace

std::uint64_t nfg_payoff_count(const Game& game) {
  std::uint64_t total = static_cast<std::uint64_t>(game.vehicle_count());
  for (int i = 0; i < game.vehicle_count(); ++i) {
    const auto actions = static_cast<std::uint64_t>(game.action_count(i));
    if (total > std::numeric_limits<std::uint64_t>::max() / actions) return std::numeric_limits<std::uint64_t>::max();
    total *= actions;
  }
  return total;
}

void write_nfg(const Game& game, std::ostream& out, std::uint64_t limit, bool rational) {
  const std::uint64_t count = nfg_payoff_count(game);
  if (count > limit) {
    throw InvalidInput("export-nfg",
                       "the strategic form would have " +
                           (count == std::numeric_limits<std::uint64_t>::max() ? std::string("more than 1.8e19")
                                                                               : std::to_string(count)) +
                           " payoffs, more than the limit of " + std::to_string(limit));
  }
  const int n = game.vehicle_count();
  // Tabulated before anything is written: an unsupported model leaves no half a file.
  std::unique_ptr<ExactPayoffs> exact;
  if (rational) exact = std::make_unique<ExactPayoffs>(game);
  out << "NFG 1 R " << quoted(game.instance().name) << " {";
  for (int i = 0; i < n; ++i) out << " " << quoted(game.vehicle(i).id);
  out << " }\n{";
  for (int i = 0; i < n; ++i) {
    out << " {";
    for (int t = game.first_slot(i); t <= game.last_slot(i); ++t) {
      out << " " << quoted(shortest_text(game.slot_time(t)));
    }
    out << " }";
  }
  out << " }\n\"\"\n\n";
  // Walk the profiles like an odometer, first player fastest: one move per step on average.
  Profile s(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) s[static_cast<std::size_t>(i)] = game.first_slot(i);
  GameState state(game, s);
  for (;;) {
    for (int i = 0; i < n; ++i) {
      if (exact) {
        const int slot = state.slot_of(i);
        Rational u = -exact->deviation(i, slot);
        for (int e : game.path(i)) u += exact->saving(e, state.count(slot, e));
        out << rational_text(u);
      } else {
        out << shortest_text(state.utility(i));
      }
      out << (i + 1 < n ? " " : "\n");
    }
    int i = 0;
    while (i < n && state.slot_of(i) == game.last_slot(i)) {
      state.move(i, game.first_slot(i));
      ++i;
    }
    if (i == n) break;
    state.move(i, state.slot_of(i) + 1);
  }
}

}  // namespace platoon
