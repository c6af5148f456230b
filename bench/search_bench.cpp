// Benchmarks of the worst-case search (study/worst_case.hpp): exact evaluations of each
// loss per second on the paper's box (times U(0, 1500), +-500 s), one core.
#include <benchmark/benchmark.h>

#include "model/generator.hpp"
#include "study/worst_case.hpp"

namespace {

using namespace platoon;

/// One evaluation as the search makes it: the instance at a random point of the box, built
/// and measured exactly (args: N, the measure's index in loss_measures()).
void BM_LossEvaluation(benchmark::State& state) {
  const SearchConfig config = parse_search_config("{}");
  const InstanceBox box(config, static_cast<int>(state.range(0)));
  const LossMeasure measure = loss_measures()[static_cast<std::size_t>(state.range(1))];
  Rng rng(1);
  std::vector<double> unit(static_cast<std::size_t>(box.dimension()));
  std::int64_t skipped = 0;
  for (auto _ : state) {
    for (double& x : unit) x = rng.uniform();
    const LossValue v = measure_loss(Game(box.instance(unit)), measure, config.solve_limits);
    skipped += v.value ? 0 : 1;
    benchmark::DoNotOptimize(v);
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["skipped"] = benchmark::Counter(static_cast<double>(skipped), benchmark::Counter::kAvgIterations);
  state.SetLabel(to_string(measure));
}
BENCHMARK(BM_LossEvaluation)->ArgsProduct({{2, 4, 6, 8}, {0, 1, 2, 3}})->Unit(benchmark::kMicrosecond);

}  // namespace
