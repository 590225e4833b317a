// SPDX-License-Identifier: MIT
// Rendering speed (Google Benchmark): top and oblique views of a 10^6-grain bed at 2048 x 2048.
// Run: build/release/bench/render_bench [--benchmark_format=json]
#include <benchmark/benchmark.h>

#include "render/views.h"
#include "tests/render/synthetic_bed.h"

namespace {

using namespace cratersim;

const GrainField& million_grain_bed()
{
    // 50 layers of 2.5 mm grains in the paper's 400 mm container: about 1.0e6 grains.
    static const GrainField bed = testing::synthetic_bed(0.2, 1.25e-3, 50, 0.06, 0.03);
    return bed;
}

void BM_TopView(benchmark::State& state)
{
    const GrainField& bed = million_grain_bed();
    render::ViewOptions o;
    o.width = static_cast<int>(state.range(0));
    o.height = o.width;
    o.cull_hidden = state.range(1) != 0;
    std::size_t drawn = 0;
    double gl_s = 0;
    for (auto _ : state) {
        const auto r = render::render_top_view(bed, o);
        drawn = r.info.grains_drawn;
        gl_s = r.info.render_s;
        benchmark::DoNotOptimize(r.image.rgb.data());
    }
    state.counters["grains"] = static_cast<double>(bed.size());
    state.counters["grains_drawn"] = static_cast<double>(drawn);
    state.counters["gl_pass_s"] = gl_s;
}
BENCHMARK(BM_TopView)->Args({2048, 1})->Args({2048, 0})->Unit(benchmark::kMillisecond)->Iterations(2)->UseRealTime();

void BM_ObliqueView(benchmark::State& state)
{
    const GrainField& bed = million_grain_bed();
    render::ObliqueOptions o;
    o.view.width = static_cast<int>(state.range(0));
    o.view.height = o.view.width;
    for (auto _ : state) {
        const auto r = render::render_oblique_view(bed, render::SphereShape{{0, -0.005, 0}, 0.0125}, o);
        benchmark::DoNotOptimize(r.image.rgb.data());
    }
}
BENCHMARK(BM_ObliqueView)->Arg(2048)->Unit(benchmark::kMillisecond)->Iterations(2)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
