#include <gtest/gtest.h>

#include <sstream>

#include "model/errors.hpp"
#include "model/evaluation.hpp"
#include "model/nfg_export.hpp"
#include "tests/support.hpp"

namespace platoon {
namespace {

TEST(NfgExport, PayoffsAreTheUtilitiesWithTheFirstPlayerFastest) {
  Rng rng(17);
  for (int g = 0; g < 50; ++g) {
    const Game game(testing::random_small_instance(rng, 4, 5));
    std::ostringstream out;
    write_nfg(game, out);
    std::istringstream in(out.str());
    std::string line;
    std::getline(in, line);
    EXPECT_EQ(line.rfind("NFG 1 R ", 0), 0u);
    std::getline(in, line);  // strategies
    std::getline(in, line);  // comment
    std::getline(in, line);  // blank
    for (long long code = 0; code < testing::profile_count(game); ++code) {
      const Evaluation ev = evaluate(game, testing::decode_profile(game, code));
      for (int i = 0; i < game.vehicle_count(); ++i) {
        double payoff = 0;
        ASSERT_TRUE(in >> payoff);
        EXPECT_NEAR(payoff, ev.utilities[static_cast<std::size_t>(i)], 1e-9);
      }
    }
    double extra = 0;
    EXPECT_FALSE(in >> extra) << "one outcome per profile, no more";
  }
}

TEST(NfgExport, RefusesAboveTheLimit) {
  Rng rng(18);
  const Game game(testing::random_small_instance(rng, 4, 5));
  std::ostringstream out;
  EXPECT_THROW(write_nfg(game, out, nfg_payoff_count(game) - 1), InvalidInput);
  EXPECT_TRUE(out.str().empty());
}

}  // namespace
}  // namespace platoon
