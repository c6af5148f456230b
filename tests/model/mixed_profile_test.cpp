// Mixed profiles: expected utilities, E[W], E[Phi] and their derivatives against brute-force
// expectations over every pure profile, and the potential identity in mixed strategies.
#include "model/mixed_profile.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>

#include "model/evaluation.hpp"
#include "model/generator.hpp"
#include "model/subgames.hpp"
#include "tests/support.hpp"

namespace platoon {
namespace {

/// A random interior mix: each vehicle's weights uniform on (0.05, 1), normalised; now and
/// then a vehicle plays one slot for sure, to reach the ends of the deconvolution.
std::vector<double> random_mix(const MixedGame& mixed, Rng& rng) {
  const Game& g = mixed.game();
  std::vector<double> p(static_cast<std::size_t>(mixed.size()));
  for (int i = 0; i < g.vehicle_count(); ++i) {
    const int k = g.action_count(i);
    double total = 0;
    const bool pure = rng.below(5) == 0;
    const int sure = static_cast<int>(rng.below(static_cast<std::uint64_t>(k)));
    for (int a = 0; a < k; ++a) {
      double& x = p[static_cast<std::size_t>(mixed.offset(i) + a)];
      x = pure ? (a == sure ? 1.0 : 0.0) : rng.uniform(0.05, 1.0);
      total += x;
    }
    for (int a = 0; a < k; ++a) p[static_cast<std::size_t>(mixed.offset(i) + a)] /= total;
  }
  return p;
}

double probability(const MixedGame& mixed, const std::vector<double>& p, const Profile& s, int skip = -1) {
  double prob = 1;
  for (int j = 0; j < mixed.game().vehicle_count(); ++j) {
    if (j != skip) prob *= p[static_cast<std::size_t>(mixed.index(j, s[j]))];
  }
  return prob;
}

TEST(MixedProfile, ExpectationsEqualBruteForceOverEveryProfile) {
  Rng rng(314);
  int games = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const Game game(testing::random_small_instance(rng, 4, 6));
    if (testing::profile_count(game) > 4000) continue;
    ++games;
    const MixedGame mixed(game);
    const std::vector<double> p = random_mix(mixed, rng);
    std::vector<double> utilities;
    mixed.expected_utilities(p, utilities);
    const MixedFigures figures = mixed.expected_figures(p);
    std::vector<double> brute(static_cast<std::size_t>(mixed.size()), 0.0);
    double welfare = 0, potential = 0;
    for (long long code = 0; code < testing::profile_count(game); ++code) {
      Profile s = testing::decode_profile(game, code);
      const Evaluation e = evaluate(game, s);
      const double prob = probability(mixed, p, s);
      welfare += prob * e.welfare;
      potential += prob * e.potential;
      // u_i(a) against the others' mix: every profile of the others, i moved to a.
      for (int i = 0; i < game.vehicle_count(); ++i) {
        if (s[i] != game.first_slot(i)) continue;  // each profile of the others once
        const double others = probability(mixed, p, s, i);
        for (int a = game.first_slot(i); a <= game.last_slot(i); ++a) {
          Profile moved = s;
          moved[i] = a;
          brute[static_cast<std::size_t>(mixed.index(i, a))] += others * evaluate(game, moved).utilities[i];
        }
      }
    }
    SCOPED_TRACE(trial);
    EXPECT_NEAR(figures.welfare, welfare, 1e-9 * (1 + std::abs(welfare)));
    EXPECT_NEAR(figures.potential, potential, 1e-9 * (1 + std::abs(potential)));
    for (int k = 0; k < mixed.size(); ++k) EXPECT_NEAR(utilities[k], brute[k], 1e-9 * (1 + std::abs(brute[k])));
  }
  EXPECT_GT(games, 100);
}

TEST(MixedProfile, ThePotentialsSlopesAreTheExpectedUtilities) {
  // Phi is an exact potential, so E[Phi] (multilinear in the p_i) changes with p_i(a) at
  // the rate u_i(a): the identity that makes logit equilibria stationary points of
  // E[Phi] + (1/lambda) sum H(p_i). Checked by exact differences (E[Phi] is linear in
  // each p_i), up to rounding.
  Rng rng(2718);
  for (int trial = 0; trial < 100; ++trial) {
    const Game game(testing::random_small_instance(rng, 5, 6));
    const MixedGame mixed(game);
    std::vector<double> p = random_mix(mixed, rng);
    std::vector<double> utilities;
    mixed.expected_utilities(p, utilities);
    const double base = mixed.expected_figures(p).potential;
    for (int k = 0; k < mixed.size(); ++k) {
      const double h = 0.25;
      p[static_cast<std::size_t>(k)] += h;
      const double slope = (mixed.expected_figures(p).potential - base) / h;
      p[static_cast<std::size_t>(k)] -= h;
      EXPECT_NEAR(slope, utilities[k], 1e-9 * (1 + std::abs(utilities[k]))) << trial << " " << k;
    }
  }
}

/// Each vehicle's slots weighted 1, 1 + 1e-6, 1 + 1e-4 or 1 + 1e-2 at random: pairs whose
/// probabilities are equal or nearly so, where the slopes' partial fractions would cancel.
std::vector<double> nearly_tied_mix(const MixedGame& mixed, Rng& rng) {
  const Game& g = mixed.game();
  std::vector<double> p(static_cast<std::size_t>(mixed.size()));
  const double weights[] = {1, 1 + 1e-6, 1 + 1e-4, 1 + 1e-2};
  for (int i = 0; i < g.vehicle_count(); ++i) {
    const int k = g.action_count(i);
    double total = 0;
    for (int a = 0; a < k; ++a) {
      double& x = p[static_cast<std::size_t>(mixed.offset(i) + a)];
      x = weights[rng.below(4)];
      total += x;
    }
    for (int a = 0; a < k; ++a) p[static_cast<std::size_t>(mixed.offset(i) + a)] /= total;
  }
  return p;
}

TEST(MixedProfile, SlopesAreTheUtilitiesSlopes) {
  Rng rng(1618);
  for (int trial = 0; trial < 150; ++trial) {
    const Game game(testing::random_small_instance(rng, 7, 6));
    const MixedGame mixed(game);
    // Interior and partly pure mixes; uniform ones (every pair tied); nearly tied ones.
    std::vector<double> p = trial % 3 == 0   ? random_mix(mixed, rng)
                            : trial % 3 == 1 ? mixed.uniform()
                                             : nearly_tied_mix(mixed, rng);
    std::vector<double> utilities, moved;
    std::vector<double> slopes;
    mixed.expected_utilities(p, utilities, &slopes);
    std::vector<double> jacobian(static_cast<std::size_t>(mixed.size() * mixed.size()), 0.0);
    for (std::size_t e = 0; e < slopes.size(); ++e) {
      const SlotPair pair = mixed.slot_pairs()[e];
      jacobian[static_cast<std::size_t>(pair.first * mixed.size() + pair.second)] += slopes[e];
      jacobian[static_cast<std::size_t>(pair.second * mixed.size() + pair.first)] += slopes[e];
    }
    for (int column = 0; column < mixed.size(); ++column) {
      const double h = 0.5;  // u_i is linear in each p_j (j != i): exact differences
      p[static_cast<std::size_t>(column)] += h;
      mixed.expected_utilities(p, moved);
      p[static_cast<std::size_t>(column)] -= h;
      for (int row = 0; row < mixed.size(); ++row) {
        // Vehicle i's own probabilities do not enter u_i: their column is structurally 0.
        const double slope = (moved[row] - utilities[row]) / h;
        EXPECT_NEAR(jacobian[static_cast<std::size_t>(row * mixed.size() + column)], slope,
                    1e-9 * (1 + std::abs(slope)))
            << trial << " " << row << " " << column;
      }
    }
  }
}

TEST(MixedProfile, PureProfilesGiveTheirOwnFigures) {
  const Game game = testing::paper_game(10, 600, 3);
  const MixedGame mixed(game);
  const Profile s = game.preferred_profile();
  const Evaluation e = evaluate(game, s);
  const MixedFigures f = mixed.expected_figures(mixed.pure(s));
  EXPECT_NEAR(f.welfare, e.welfare, 1e-9);
  EXPECT_NEAR(f.potential, e.potential, 1e-9);
  std::vector<double> u;
  mixed.expected_utilities(mixed.pure(s), u);
  for (int i = 0; i < game.vehicle_count(); ++i) EXPECT_NEAR(u[mixed.index(i, s[i])], e.utilities[i], 1e-9);
  const std::vector<double> uniform = mixed.uniform();
  for (int i = 0; i < game.vehicle_count(); ++i) {
    EXPECT_DOUBLE_EQ(uniform[mixed.index(i, game.first_slot(i))], 1.0 / game.action_count(i));
  }
}

/// Whether some permutation of the vehicles with a bijection of each one's slots keeps
/// what each vehicle's choice depends on (brute force): the differences between its slots'
/// utilities against every play of the others (its utilities up to a function of the
/// others' slots, which moves no logit equilibrium). The identity, and permutations of
/// vehicles of one slot alone (they have no choice), do not count.
bool has_automorphism(const Game& game) {
  const int n = game.vehicle_count();
  const long long profiles = testing::profile_count(game);
  std::vector<std::vector<double>> u(static_cast<std::size_t>(profiles));
  for (long long code = 0; code < profiles; ++code) {
    u[static_cast<std::size_t>(code)] = evaluate(game, testing::decode_profile(game, code)).utilities;
  }
  const auto encode = [&](const Profile& s) {
    long long code = 0;
    for (int i = n - 1; i >= 0; --i) code = code * game.action_count(i) + (s[i] - game.first_slot(i));
    return code;
  };
  std::vector<int> to(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) to[static_cast<std::size_t>(i)] = i;
  std::vector<std::vector<int>> bijection(static_cast<std::size_t>(n));
  const auto keeps_utilities = [&]() {
    for (long long code = 0; code < profiles; ++code) {
      const Profile s = testing::decode_profile(game, code);
      Profile image(s.size());
      for (int i = 0; i < n; ++i) {
        const auto k = static_cast<std::size_t>(i);
        image[to[k]] = game.first_slot(to[k]) + bijection[k][static_cast<std::size_t>(s[i] - game.first_slot(i))];
      }
      const std::vector<double>& mapped = u[static_cast<std::size_t>(encode(image))];
      for (int i = 0; i < n; ++i) {
        const auto k = static_cast<std::size_t>(i);
        // Against the same play of the others with vehicle i at its first slot.
        Profile base = s;
        base[i] = game.first_slot(i);
        Profile base_image = image;
        base_image[to[k]] = game.first_slot(to[k]) + bijection[k][0];
        const double a = u[static_cast<std::size_t>(code)][k] - u[static_cast<std::size_t>(encode(base))][k];
        const double b = mapped[static_cast<std::size_t>(to[k])] -
                         u[static_cast<std::size_t>(encode(base_image))][static_cast<std::size_t>(to[k])];
        if (std::abs(a - b) > 1e-12 * (1 + std::abs(a))) return false;
      }
    }
    return true;
  };
  // Every bijection of vehicle i's slots onto its image's, then the next vehicle's.
  std::function<bool(int, bool)> search = [&](int i, bool identity) -> bool {
    if (i == n) return !identity && keeps_utilities();
    const auto k = static_cast<std::size_t>(i);
    bijection[k].resize(static_cast<std::size_t>(game.action_count(i)));
    for (std::size_t a = 0; a < bijection[k].size(); ++a) bijection[k][a] = static_cast<int>(a);
    do {
      bool same = identity && (to[k] == i || game.action_count(i) == 1);
      for (std::size_t a = 0; a < bijection[k].size() && same; ++a) same = bijection[k][a] == static_cast<int>(a);
      if (search(i + 1, same)) return true;
    } while (std::next_permutation(bijection[k].begin(), bijection[k].end()));
    return false;
  };
  do {
    bool fits = true;
    for (int i = 0; i < n && fits; ++i)
      fits = game.action_count(i) == game.action_count(to[static_cast<std::size_t>(i)]);
    if (fits && search(0, true)) return true;
  } while (std::next_permutation(to.begin(), to.end()));
  return false;
}

TEST(MixedProfile, AGameSaidWithoutSymmetryHasNone) {
  // Sound against brute force over every permutation of vehicles and slots on small games
  // (many of them symmetric: whole-ten-second times, zero costs, zero or level saving
  // tables), symmetries that keep payoffs only up to the others' play included (the
  // refinement on payoffs alone called 77 of these games asymmetric); and it must not be so
  // timid that it rarely says so.
  Rng rng(99991);
  int rigid = 0, said = 0, symmetric = 0;
  for (int trial = 0; trial < 6000; ++trial) {
    const Game game(testing::random_small_instance(rng, 4, 5));
    if (testing::profile_count(game) > 300) continue;
    bool small = true;
    for (int i = 0; i < game.vehicle_count(); ++i) small = small && game.action_count(i) <= 4;
    if (!small) continue;
    SCOPED_TRACE(trial);
    const bool brute = has_automorphism(game);
    const bool without = MixedGame(game).without_symmetry();
    if (without) {
      EXPECT_FALSE(brute);
    }
    symmetric += brute ? 1 : 0;
    rigid += brute ? 0 : 1;
    said += without ? 1 : 0;
  }
  EXPECT_GT(symmetric, 900);                                   // 1,020 when written
  EXPECT_GT(10 * said, 9 * rigid) << said << " of " << rigid;  // 4,980 of 4,980 when written
  // Generated days have no symmetry; a copy of a truck makes one.
  const Game day = testing::paper_game(30, 2592, 2);
  EXPECT_TRUE(MixedGame(day).without_symmetry());
  Instance twin = day.instance();
  twin.vehicles.push_back(twin.vehicles[3]);
  twin.vehicles.back().id = "twin";
  EXPECT_FALSE(MixedGame(Game(twin)).without_symmetry());
}

}  // namespace
}  // namespace platoon

namespace platoon {
namespace {

TEST(MixedProfile, AnIndependentSubgamesFiguresAreTheWholeGamesShare) {
  // Each independent sub-game's mixed game gives its players the whole game's utilities,
  // and the sub-games' E[W] and E[Phi] add up to the whole game's.
  Rng rng(2718);
  int split = 0;
  for (int trial = 0; trial < 30; ++trial) {
    const Game game(testing::random_small_instance(rng, 8, 7));
    const std::vector<std::vector<int>> groups = independent_subgames(game);
    if (groups.size() < 2) continue;
    ++split;
    const MixedGame whole(game);
    const std::vector<double> p = random_mix(whole, rng);
    std::vector<double> u;
    whole.expected_utilities(p, u);
    double welfare = 0, potential = 0;
    for (const std::vector<int>& group : groups) {
      const MixedGame part(game, group);
      ASSERT_EQ(part.players(), static_cast<int>(group.size()));
      std::vector<double> q(static_cast<std::size_t>(part.size()));
      for (int k = 0; k < part.players(); ++k) {
        for (int s = part.first_slot(k); s <= part.last_slot(k); ++s) {
          q[static_cast<std::size_t>(part.index(k, s))] = p[static_cast<std::size_t>(whole.index(part.vehicle(k), s))];
        }
      }
      std::vector<double> v;
      part.expected_utilities(q, v);
      for (int k = 0; k < part.players(); ++k) {
        for (int s = part.first_slot(k); s <= part.last_slot(k); ++s) {
          EXPECT_NEAR(v[static_cast<std::size_t>(part.index(k, s))],
                      u[static_cast<std::size_t>(whole.index(part.vehicle(k), s))], 1e-12);
        }
      }
      const MixedFigures f = part.expected_figures(q);
      welfare += f.welfare;
      potential += f.potential;
    }
    const MixedFigures all = whole.expected_figures(p);
    EXPECT_NEAR(welfare, all.welfare, 1e-9 * (1 + std::abs(all.welfare)));
    EXPECT_NEAR(potential, all.potential, 1e-9 * (1 + std::abs(all.potential)));
  }
  EXPECT_GT(split, 5);
}

}  // namespace
}  // namespace platoon
