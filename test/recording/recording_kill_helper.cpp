// For test_record_play's kill test: a graph that records Imu messages (frame_id = "0", "1", ... in order)
// into ARGV[1] with small chunks, publishing for at most 60 s. The test kills it with SIGKILL mid-way.
#include <chrono>
#include <iostream>
#include <string>

#include "cornfusion/runtime/container.hpp"
#include "cornfusion/runtime/loader.hpp"
#include "sensor_msgs/msg/Imu.h"

using namespace cornfusion;

namespace {
class Source : public runtime::Component {
 public:
  explicit Source(const runtime::ComponentContext& ctx) : Component(ctx) {
    imu = publisher<sensor_msgs::msg::Imu>("/imu/data");
  }
  runtime::Publisher<sensor_msgs::msg::Imu> imu;
};
}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  runtime::load_component_libraries({std::string(CORNFUSION_BINARY_DIR) + "/lib/components"});
  runtime::ContainerOptions o;
  o.dds.enabled = false;
  o.diagnostics_period_s = 0.0;
  runtime::Container c(o);
  runtime::ComponentOptions so;
  so.name = "source";
  auto& src = c.add<Source>(so);
  runtime::ComponentOptions ro;
  ro.name = "recorder";
  ro.parameters = {{"output", std::string(argv[1])}, {"topics", std::vector<std::string>{"/imu/data"}},
                   {"chunk_size_kb", int64_t{2}}, {"flush_period_s", 0.05}, {"discovery_period_s", 0.01}};
  auto& rec = c.add("cornfusion::recording::Recorder", ro);
  c.start();
  if (!runtime::Container::wait_for([&] { for (const auto& e : c.endpoints()) if (!e.is_publisher) return true; return false; },
                                    std::chrono::seconds(10))) {
    return 1;
  }
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  for (uint64_t k = 0; std::chrono::steady_clock::now() < end; ++k) {
    sensor_msgs::msg::Imu m;
    m.header().frame_id(std::to_string(k));
    src.imu.publish(std::move(m));
    // In order: the next one when this one is written.
    runtime::Container::wait_for([&] { auto n = rec.counters(); return n["messages"] == k + 1; }, std::chrono::seconds(5));
    if (k == 0) std::cout << "recording" << std::endl;
  }
  return 0;
}
