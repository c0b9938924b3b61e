// Render speed: one stereo pair + left depth at 720x480 (the floor: 1200 pairs in <= 5 min on
// 2 cores, i.e. <= 500 ms of wall time per pair per core pair). Also see `flexstereo sim --duration 60`.
#include <benchmark/benchmark.h>

#include "flexstereo/sim/simulator.hpp"

using namespace flexstereo::sim;

static void BM_RenderStereoPair(benchmark::State& state) {
  SimOptions o;
  o.duration_s = 10.0;
  FlightSimulator sim(o);
  std::vector<Truth> frames;
  SimEvent e;
  while (sim.next(e)) {
    if (e.has_frame) frames.push_back(e.truth);
  }
  sim.scene();
  size_t i = 0;
  for (auto _ : state) {
    StereoFrame f = sim.render(frames[i++ % frames.size()], state.range(0) == 2);
    benchmark::DoNotOptimize(f.left.data);
  }
}
BENCHMARK(BM_RenderStereoPair)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_MAIN();
