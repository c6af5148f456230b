// The loader: every class of bad input is rejected with its JSON path and reason.
#include <gtest/gtest.h>

#include "model/errors.hpp"
#include "model/generator.hpp"
#include "model/instance.hpp"
#include "tests/support.hpp"

namespace platoon {
namespace {

const char* kGood = R"({
  "format": "platoon-instance/1",
  "name": "tiny",
  "network": {"origin": "v1", "edges": [{"from": "v1", "to": "v2", "length": 80000},
                                        {"from": "v2", "to": "v3", "length": 80000}]},
  "saving": {"model": "follower", "kp": 5e-5},
  "deviation": {"model": "linear", "kt": 0.015},
  "vehicles": [{"id": "1", "destination": "v3", "preferred": 812.5, "window": [312.5, 1312.5]},
               {"id": "2", "destination": "v2", "preferred": 0, "window": [0, 0], "fleet": "acme"}]
})";

std::string replace(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

TEST(Instance, LoadsAGoodFile) {
  const Instance inst = parse_instance(kGood, "default");
  EXPECT_EQ(inst.name, "tiny");
  ASSERT_EQ(inst.vehicles.size(), 2u);
  EXPECT_EQ(inst.vehicles[1].fleet, "acme");
  EXPECT_DOUBLE_EQ(inst.vehicles[0].preferred, 812.5);
  EXPECT_EQ(parse_instance(replace(kGood, R"("name": "tiny",)", ""), "fallback").name, "fallback");
}

TEST(Instance, RoundTripsThroughJson) {
  GeneratorOptions o;
  o.network = "random";
  o.nodes = 30;
  o.vehicles = 50;
  o.seed = 5;
  const Instance a = generate_instance(o);
  const std::string text = instance_to_json(a);
  const Instance b = parse_instance(text, "x");
  ASSERT_EQ(a.vehicles.size(), b.vehicles.size());
  for (std::size_t k = 0; k < a.vehicles.size(); ++k) {
    EXPECT_EQ(a.vehicles[k].preferred, b.vehicles[k].preferred);  // exact: round-trip precision
    EXPECT_EQ(a.vehicles[k].earliest, b.vehicles[k].earliest);
  }
  EXPECT_EQ(instance_to_json(b), text);
}

TEST(Instance, GeneratorIsReproducibleFromItsSeed) {
  GeneratorOptions o;
  o.vehicles = 10;
  o.alpha = 1500;
  o.seed = 42;
  EXPECT_EQ(instance_to_json(generate_instance(o)), instance_to_json(generate_instance(o)));
  const Instance inst = generate_instance(o);
  // Pinned values: mt19937_64 is fixed by the standard and the mapping is ours, so these
  // hold on every platform. A change here changes every published study.
  EXPECT_EQ(inst.name, "paper-n10-a1500-s42");
  for (const Vehicle& v : inst.vehicles) {
    EXPECT_GE(v.preferred, 0.0);
    EXPECT_LT(v.preferred, 1500.0);
    EXPECT_NEAR(v.latest - v.preferred, 500.0, 1e-9);
  }
  o.seed = 43;
  EXPECT_NE(instance_to_json(generate_instance(o)), instance_to_json(inst));
  // The draw pinned against a shipped file, byte for byte: instances/paper-n10-a600-s3.json
  // is `platoon generate --vehicles 10 --alpha 600 --seed 3` as first written.
  o.alpha = 600;
  o.seed = 3;
  EXPECT_EQ(instance_to_json(generate_instance(o)),
            testing::slurp(std::string(PLATOON_SOURCE_DIR) + "/instances/paper-n10-a600-s3.json"));
}

struct BadCase {
  const char* what;
  std::string text;
  std::string path;
  std::string words;
};

void PrintTo(const BadCase& c, std::ostream* os) { *os << c.what; }

class InstanceRejects : public ::testing::TestWithParam<BadCase> {};

TEST_P(InstanceRejects, NamesThePathAndTheReason) {
  const BadCase& c = GetParam();
  try {
    parse_instance(c.text, "x");
    FAIL() << "accepted: " << c.what;
  } catch (const InvalidInput& e) {
    EXPECT_EQ(e.path(), c.path) << c.what << ": " << e.what();
    EXPECT_NE(e.reason().find(c.words), std::string::npos) << c.what << ": " << e.what();
  }
}

std::vector<BadCase> bad_cases() {
  const std::string g = kGood;
  return {
      {"syntax", replace(g, R"("name": "tiny",)", R"("name": "tiny")"), "line 4, column 11", "invalid JSON"},
      {"trailing garbage", g + "x", "line 10, column 2", "invalid JSON"},
      {"NaN", replace(g, "5e-5", "NaN"), "line 6, column 41", "invalid JSON"},
      {"Infinity", replace(g, "0.015", "Infinity"), "line 7, column 42", "invalid JSON"},
      {"duplicate key", replace(g, R"("kp": 5e-5)", R"("kp": 5e-5, "kp": 1)"), "saving.kp", "duplicate key"},
      {"duplicate key in array", replace(g, R"("fleet": "acme")", R"("fleet": "acme", "id": "3")"), "vehicles[1].id",
       "duplicate key"},
      {"unknown key", replace(g, R"("name": "tiny",)", R"("name": "tiny", "colour": 1,)"), "colour", "unknown key"},
      {"unknown nested key", replace(g, R"("kt": 0.015)", R"("kt": 0.015, "k": 2)"), "deviation.k", "unknown key"},
      {"missing key", replace(g, R"("origin": "v1", )", ""), "network.origin", "missing"},
      {"missing vehicles", g.substr(0, g.find(",\n  \"vehicles\"")) + "}", "vehicles", "missing"},
      {"wrong type", replace(g, R"("preferred": 812.5)", R"("preferred": "812.5")"), "vehicles[0].preferred",
       "must be a number"},
      {"id not a string", replace(g, R"("id": "1")", R"("id": 1)"), "vehicles[0].id", "must be a string"},
      {"empty id", replace(g, R"("id": "1")", R"("id": "")"), "vehicles[0].id", "non-empty"},
      {"wrong format", replace(g, "platoon-instance/1", "platoon-instance/2"), "format", "expected"},
      {"zero length", replace(g, "80000}]", "0}]"), "network.edges[1].length", "> 0"},
      {"overflowing length", replace(g, "80000}]", "1e999}]"), "network.edges[1].length", "number overflow"},
      {"cycle",
       replace(g, R"({"from": "v2", "to": "v3", "length": 80000})",
               R"({"from": "v3", "to": "v4", "length": 1}, {"from": "v4", "to": "v3", "length": 1})"),
       "network.edges[2]", "cycle"},
      {"two parents",
       replace(g, R"({"from": "v2", "to": "v3", "length": 80000})",
               R"({"from": "v2", "to": "v3", "length": 1}, {"from": "v1", "to": "v3", "length": 1})"),
       "network.edges[2]", "second parent"},
      {"unknown destination", replace(g, R"("destination": "v3")", R"("destination": "v9")"), "vehicles[0].destination",
       "unknown node"},
      {"destination at origin", replace(g, R"("destination": "v3")", R"("destination": "v1")"),
       "vehicles[0].destination", "origin"},
      {"preferred outside", replace(g, "[312.5, 1312.5]", "[900, 1900]"), "vehicles[0].window",
       "preferred 812.5 lies outside [900, 1900]"},
      {"lo > hi", replace(g, "[312.5, 1312.5]", "[1312.5, 312.5]"), "vehicles[0].window", "after"},
      {"duplicate ids", replace(g, R"("id": "2")", R"("id": "1")"), "vehicles[1].id", "duplicate id"},
      {"no vehicles",
       replace(g, R"([{"id": "1", "destination": "v3", "preferred": 812.5, "window": [312.5, 1312.5]},
               {"id": "2", "destination": "v2", "preferred": 0, "window": [0, 0], "fleet": "acme"}])",
               "[]"),
       "vehicles", "at least one"},
      {"negative rate", replace(g, "0.015", "-0.015"), "deviation.kt", ">= 0"},
      {"saving beyond exact figures", replace(g, "5e-5", "1e308"), "saving.kp", "more than the bound of 1e+06 $"},
      {"deviation beyond exact figures", replace(g, "0.015", "1e300"), "deviation.kt", "more than the bound"},
      {"unknown saving model", replace(g, R"("model": "follower")", R"("model": "leader")"), "saving.model",
       "unknown model"},
      {"negative table value",
       replace(g, R"("model": "follower", "kp": 5e-5)", R"("model": "table", "values": [0, -1])"), "saving.values[1]",
       ">= 0"},
      {"not an object", "[1, 2]", "(top)", "must be an object"},
  };
}

INSTANTIATE_TEST_SUITE_P(EveryClass, InstanceRejects, ::testing::ValuesIn(bad_cases()),
                         [](const ::testing::TestParamInfo<BadCase>& info) {
                           std::string name = info.param.what;
                           for (char& ch : name) {
                             if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
                           }
                           return name;
                         });

}  // namespace
}  // namespace platoon
