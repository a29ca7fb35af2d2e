// The trade-off bench's library (io/tradeoff.h): --vary parsing, the combinations they make, the
// Pareto front, and sph sweep's case files.
#include "io/tradeoff.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "temp_dir.h"

namespace sph::io {
namespace {

namespace fs = std::filesystem;
const fs::path kSeed = fs::path(SPH_SOURCE_DIR) / "cases" / "seed_box.json";

TEST(ParseVary, SplitsJsonValuesAtTopLevelCommas) {
  const VarySpec s = parse_vary("gravity=[0,-9.81,0], [0,-1.62,0]");
  ASSERT_EQ(s.keys, std::vector<std::string>{"gravity"});
  ASSERT_EQ(s.values.size(), 2u);
  EXPECT_EQ(nlohmann::json::parse(s.values[0]), nlohmann::json::parse("[0,-9.81,0]"));
  EXPECT_EQ(nlohmann::json::parse(s.values[1]), nlohmann::json::parse("[0,-1.62,0]"));

  const VarySpec t = parse_vary("time.dt=0.01,5e-3");
  ASSERT_EQ(t.values.size(), 2u);
  EXPECT_DOUBLE_EQ(nlohmann::json::parse(t.values[1]).get<double>(), 0.005);

  // Bare words are strings, as for --set; a comma inside a quoted string does not split.
  const VarySpec u = parse_vary("fluid.equation_of_state=tait,\"mul,ler\"");
  ASSERT_EQ(u.values.size(), 2u);
  EXPECT_EQ(nlohmann::json::parse(u.values[0]), "tait");
  EXPECT_EQ(nlohmann::json::parse(u.values[1]), "mul,ler");
}

TEST(ParseVary, LinkedKeysTakeOneArrayEntryPerKey) {
  const VarySpec s = parse_vary("particles.spacing,particles.support_radius=[0.2,0.6],[0.1,0.3]");
  EXPECT_EQ(s.keys, (std::vector<std::string>{"particles.spacing", "particles.support_radius"}));
  ASSERT_EQ(s.values.size(), 2u);
  EXPECT_THROW(parse_vary("a,b=[1,2],[3]"), CaseError);
  EXPECT_THROW(parse_vary("a,b=1,2"), CaseError);
}

TEST(ParseVary, BadSpecsNameTheVary) {
  for (const char* bad :
       {"time.dt", "=1,2", "time.dt=", "time.dt=1,,2", "time.dt=1,1", "gravity=[0,-9.81,0",
        "gravity=[0]]", "name=\"open", "a,a=[1,2]", "gravity=[0,-9.81,0,]"}) {
    try {
      parse_vary(bad);
      ADD_FAILURE() << bad << " was accepted";
    } catch (const CaseError& e) {
      EXPECT_NE(std::string(e.what()).find(std::string("--vary ") + bad), std::string::npos)
          << e.what();
    }
  }
}

TEST(Combinations, CartesianProductLastFastest) {
  const std::vector<VarySpec> specs = {parse_vary("time.dt=0.01,0.02"),
                                       parse_vary("a,b=[1,\"x\"],[2,\"y\"],[3,\"z\"]")};
  const std::vector<Combination> c = combinations(specs);
  ASSERT_EQ(c.size(), 6u);
  for (std::size_t k = 0; k < 6; ++k) {
    EXPECT_EQ(c[k].choice, (std::vector<std::size_t>{k / 3, k % 3}));
    ASSERT_EQ(c[k].overrides.size(), 3u);
  }
  EXPECT_EQ(c[0].overrides, (std::vector<std::string>{"time.dt=0.01", "a=1", "b=\"x\""}));
  EXPECT_EQ(c[5].overrides, (std::vector<std::string>{"time.dt=0.02", "a=3", "b=\"z\""}));
  EXPECT_EQ(c[4].label, "0.02, 2/y");
  EXPECT_THROW(combinations({parse_vary("time.dt=1,2"), parse_vary("x,time.dt=[1,2]")}), CaseError);
}

TEST(Combinations, UnknownKeyOrBadValueIsACaseErrorNamingTheCombination) {
  const std::vector<VarySpec> unknown = {parse_vary("time.dt=0.01,0.02"), parse_vary("time.ned=1")};
  try {
    load_combinations(kSeed, {}, unknown, combinations(unknown));
    ADD_FAILURE() << "an unknown key was accepted";
  } catch (const CaseError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("time.ned"), std::string::npos) << m;
    EXPECT_NE(m.find("run_000"), std::string::npos) << m;
  }
  const std::vector<VarySpec> bad = {parse_vary("time.dt=0.01,-0.02")};
  try {
    load_combinations(kSeed, {}, bad, combinations(bad));
    ADD_FAILURE() << "a negative dt was accepted";
  } catch (const CaseError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("run_001"), std::string::npos) << m;
    EXPECT_NE(m.find("-0.02"), std::string::npos) << m;
  }
  const std::vector<VarySpec> good = {parse_vary("time.dt=0.01,0.02")};
  const std::vector<Case> ok = load_combinations(kSeed, {"time.end=0.5"}, good, combinations(good));
  ASSERT_EQ(ok.size(), 2u);
  EXPECT_DOUBLE_EQ(ok[1].scene.time.dt, 0.02);
  EXPECT_DOUBLE_EQ(ok[1].scene.time.end, 0.5);  // the user's --set applies to every run
}

TEST(ParetoFront, KeepsExactlyTheNonDominatedPoints) {
  // cost, error
  const std::vector<double> x = {1, 2, 3, 4, 2.5, 5, NAN, 0.5};
  const std::vector<double> y = {5, 3, 3, 1, 4, 1, 0, NAN};
  // 0 (cheapest finite), 1 (better error), 3 (best error); 2 ties 1 on error at a higher cost,
  // 4 is dominated by 1, 5 ties 3 at a higher cost; 6 and 7 have a NaN.
  EXPECT_EQ(pareto_front(x, y), (std::vector<std::size_t>{0, 1, 3}));
  EXPECT_EQ(pareto_front({2, 1}, {1, 2}), (std::vector<std::size_t>{1, 0}));  // ascending cost
  EXPECT_EQ(pareto_front({1, 1}, {1, 1}), (std::vector<std::size_t>{0, 1}));  // equal: both
}

TEST(Sweep, WritesLoadableCasesWithTheCombinationsValues) {
  test::TempDir dir("sweep");
  const std::vector<VarySpec> specs = {
      parse_vary("time.dt=0.015,0.0075"),
      parse_vary("particles.spacing,particles.support_radius=[0.2,0.6],[0.25,0.75]")};
  const fs::path out = dir.path() / "s";
  const std::vector<fs::path> files = write_sweep(kSeed, {"time.end=0.5"}, specs, out);
  ASSERT_EQ(files.size(), 4u);
  const double dts[] = {0.015, 0.015, 0.0075, 0.0075}, hs[] = {0.6, 0.75, 0.6, 0.75};
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_EQ(files[k].filename(), "run_00" + std::to_string(k) + ".json");
    const Case c = load_case(files[k]);
    EXPECT_DOUBLE_EQ(c.scene.time.dt, dts[k]);
    EXPECT_FLOAT_EQ(c.scene.particles.support_radius, float(hs[k]));
    EXPECT_DOUBLE_EQ(c.scene.time.end, 0.5);
  }
  std::ifstream in(out / "sweep.csv");
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "file,time.dt,\"particles.spacing,particles.support_radius\"");
  std::getline(in, line);
  EXPECT_EQ(line, "run_000.json,0.015,\"[0.2,0.6]\"");
  int rows = 1;
  while (std::getline(in, line)) ++rows;
  EXPECT_EQ(rows, 4);
}

TEST(Sweep, BadVaryWritesNothing) {
  test::TempDir dir("sweep_bad");
  const fs::path out = dir.path() / "s";
  const std::vector<VarySpec> specs = {parse_vary("time.dt=0.015,0")};
  EXPECT_THROW(write_sweep(kSeed, {}, specs, out), CaseError);
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
}  // namespace sph::io
