#include <gtest/gtest.h>

#include <sstream>

#include "model/errors.hpp"
#include "model/evaluation.hpp"
#include "model/exact_payoffs.hpp"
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

/// The outcome lines of an .nfg, every payoff as text.
std::vector<std::string> payoff_texts(const std::string& nfg) {
  std::istringstream in(nfg);
  std::string line;
  for (int k = 0; k < 4; ++k) std::getline(in, line);  // header, strategies, comment, blank
  std::vector<std::string> out;
  std::string word;
  while (in >> word) out.push_back(word);
  return out;
}

double rational_as_double(const std::string& text) {
  const std::size_t slash = text.find('/');
  if (slash == std::string::npos) return std::stod(text);
  return std::stod(text.substr(0, slash)) / std::stod(text.substr(slash + 1));
}

TEST(NfgExport, DecimalValuesAreTheWrittenDecimalsExactly) {
  EXPECT_EQ(rational_text(decimal_value(0.005)), "1/200");
  EXPECT_EQ(rational_text(decimal_value(2.5e-5)), "1/40000");
  EXPECT_EQ(rational_text(decimal_value(120000)), "120000");
  EXPECT_EQ(rational_text(decimal_value(-1.5)), "-3/2");
  EXPECT_EQ(rational_text(decimal_value(1e22)), "10000000000000000000000");
  EXPECT_EQ(rational_text(decimal_value(1367.0370718667652)), "3417592679666913/2500000000000");
  EXPECT_EQ(rational_text(decimal_value(0)), "0");
  EXPECT_EQ(decimal_value(0.1) * 3, decimal_value(0.3)) << "0.1 * 3 != 0.3 only in doubles";
}

TEST(NfgExport, RationalPayoffsAreTheUtilities) {
  Rng rng(19);
  for (int g = 0; g < 50; ++g) {
    const Game game(testing::random_small_instance(rng, 4, 5));
    std::ostringstream decimal, rational;
    write_nfg(game, decimal);
    write_nfg(game, rational, kMaxNfgPayoffs, /*rational=*/true);
    const std::vector<std::string> a = payoff_texts(decimal.str()), b = payoff_texts(rational.str());
    ASSERT_EQ(a.size(), b.size());
    EXPECT_EQ(decimal.str().substr(0, decimal.str().find("\n\n")),
              rational.str().substr(0, rational.str().find("\n\n")))
        << "the same players and strategies";
    for (std::size_t k = 0; k < a.size(); ++k) {
      EXPECT_NEAR(rational_as_double(b[k]), std::stod(a[k]), 1e-9 * (1 + std::abs(std::stod(a[k])))) << b[k];
    }
  }
}

TEST(NfgExport, RationalPayoffsKeepTiesTheDoublesBreak) {
  // Joining the other truck saves f(2) d = 1e-4 * 3000 and costs 0.1 * 3: both 3/10, but
  // 0.29999999999999999 and 0.30000000000000004 in doubles.
  const Game game = testing::game_from_json(R"({"format":"platoon-instance/1",
    "network":{"origin":"v1","edges":[{"from":"v1","to":"v2","length":3000}]},
    "saving":{"model":"follower","kp":0.0002},"deviation":{"model":"linear","kt":0.1},
    "vehicles":[{"id":"A","destination":"v2","preferred":0,"window":[0,3]},
                {"id":"B","destination":"v2","preferred":3,"window":[0,3]}]})");
  std::ostringstream decimal, rational;
  write_nfg(game, decimal);
  write_nfg(game, rational, kMaxNfgPayoffs, /*rational=*/true);
  // Profiles, first player fastest: (0,0), (3,0), (0,3), (3,3).
  const std::vector<std::string> a = payoff_texts(decimal.str()), b = payoff_texts(rational.str());
  ASSERT_EQ(b.size(), 8u);
  EXPECT_EQ(b[0], "3/10") << "A with B at its own time";
  EXPECT_EQ(b[1], "0") << "B joins A at 0: saves 3/10, pays 3/10";
  EXPECT_NE(a[1], "0") << "the doubles break the tie (else this test shows nothing)";
  EXPECT_EQ(b[2], "-3/10") << "A alone at 3";
  EXPECT_EQ(b[3], "-3/10") << "B alone at 0";
  EXPECT_EQ(b[4], "0");
  EXPECT_EQ(b[5], "0");
  EXPECT_EQ(b[6], "0") << "A joins B at 3";
  EXPECT_EQ(b[7], "3/10");
}

TEST(NfgExport, RationalExportNamesAModelWithoutAnExactForm) {
  class Opaque final : public SavingModel {
   public:
    double per_metre(int) const override { return 0.001; }
    std::string name() const override { return "opaque"; }
    nlohmann::ordered_json to_json() const override { return {{"model", name()}}; }
  };
  Rng rng(20);
  Instance instance = testing::random_small_instance(rng, 3, 4);
  instance.saving = std::make_shared<Opaque>();
  const Game game(instance);
  std::ostringstream out;
  try {
    write_nfg(game, out, kMaxNfgPayoffs, /*rational=*/true);
    FAIL() << "no exact form";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("opaque"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(out.str().empty()) << "nothing half-written";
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
