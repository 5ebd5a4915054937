// Cost of constructing (and copying) message objects; built twice: against the plain generated
// types and against types generated with fastddsgen -typeobject. run_typeobject_bench.sh compares.
#include <benchmark/benchmark.h>

#include "sensor_msgs/msg/Image.h"
#include "sensor_msgs/msg/Imu.h"
#include "sensor_msgs/msg/PointCloud2.h"
#include "std_msgs/msg/Header.h"

#ifndef CORNFUSION_BENCH_VARIANT
#define CORNFUSION_BENCH_VARIANT "plain"
#endif

template <typename Msg>
static void BM_Construct(benchmark::State& state) {
  for (auto _ : state) {
    Msg m;
    benchmark::DoNotOptimize(m);
    benchmark::ClobberMemory();
  }
}

template <typename Msg>
static void BM_CopySmall(benchmark::State& state) {
  Msg src;
  for (auto _ : state) {
    Msg m(src);
    benchmark::DoNotOptimize(m);
    benchmark::ClobberMemory();
  }
}

BENCHMARK_TEMPLATE(BM_Construct, std_msgs::msg::Header);
BENCHMARK_TEMPLATE(BM_Construct, sensor_msgs::msg::Imu);
BENCHMARK_TEMPLATE(BM_Construct, sensor_msgs::msg::Image);
BENCHMARK_TEMPLATE(BM_Construct, sensor_msgs::msg::PointCloud2);
BENCHMARK_TEMPLATE(BM_CopySmall, sensor_msgs::msg::Imu);

int main(int argc, char** argv) {
  benchmark::AddCustomContext("variant", CORNFUSION_BENCH_VARIANT);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
