// bench_sim_rig: simulated seconds per second of CPU for the default rig (camera 30 Hz + LiDAR 10 Hz + IMU
// 200 Hz) over a scenario, per sensor and together, on one thread — what FieldSimulator does per sim second,
// without the publishing. The target: >= 1.5 sim s per s for the whole rig on one core.
//   build/bin/bench_sim_rig [SCENARIO_SIM_SECONDS=3] [--truth] [--checksum]
// The scenario is `drive` (config/scenarios/drive.yaml's values are SimulationParams' defaults). --truth adds
// the per-object ground truth with every 3rd camera frame (what the component does while someone reads it).
// --checksum prints a hash (FNV-1a) of every camera frame's images: two builds that print the same
// checksums rendered the same frames bit for bit (for optimisations meant to keep the outputs).
#include <time.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "bench_machine.hpp"
#include "cornfusion/sim/scene.hpp"
#include "cornfusion/sim/simulation.hpp"
#include "frame_checksum.hpp"

namespace {

using cornfusion::bench::cpu_model;
using cornfusion::bench::load_average;

double thread_cpu_s() { return 1e-3 * cornfusion::bench::thread_cpu_ms(); }

}  // namespace

int main(int argc, char** argv) {
  double sim_seconds = 3.0;
  bool truth = false;
  bool checksum = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--truth") {
      truth = true;
    } else if (a == "--checksum") {
      checksum = true;
    } else {
      sim_seconds = std::atof(argv[i]);
    }
  }
  std::printf("bench_sim_rig: scenario drive, %.1f sim s, one thread, thread CPU time%s\n", sim_seconds,
              truth ? ", per-object truth every 3rd frame" : "");
  std::printf("machine: %s, load average %s\n", cpu_model().c_str(), load_average().c_str());

  cornfusion::sim::SimulationParams p;  // drive: the defaults
  const double t_build0 = thread_cpu_s();
  cornfusion::sim::Simulation sim(p);
  std::printf("field + scene: %zu plants, %zu triangles, built in %.0f ms\n", sim.field().plants.size(),
              sim.scene().triangle_count(), 1e3 * (thread_cpu_s() - t_build0));
  std::printf("camera stand-ins: %zu objects (largest error %.2f mm)\n", sim.scene().stand_in_count(),
              1e3 * sim.scene().stand_in_max_error_m());

  const auto end_ns = static_cast<int64_t>(sim_seconds * 1e9);
  double camera_s = 0, lidar_s = 0, imu_s = 0, truth_s = 0;
  int64_t frames = 0, sweeps = 0, samples = 0;
  std::vector<double> frame_ms;  // camera CPU time per frame
  for (int64_t k = 0; sim.camera_time_ns(k) < end_ns; ++k) {
    const double t0 = thread_cpu_s();
    const cornfusion::sim::CameraShot shot = sim.camera_frame(k);
    frame_ms.push_back(1e3 * (thread_cpu_s() - t0));
    camera_s += frame_ms.back() / 1e3;
    ++frames;
    if (checksum) {
      std::printf("  frame %lld checksum %016llx\n", static_cast<long long>(k),
                  static_cast<unsigned long long>(cornfusion::bench::frame_checksum(shot.frame)));
    }
    if (truth && k % 3 == 0) {
      const double t1 = thread_cpu_s();
      (void)sim.object_truth(shot);
      truth_s += thread_cpu_s() - t1;
    }
  }
  for (int64_t k = 0; sim.lidar_start_ns(k + 1) <= end_ns; ++k) {
    const double t0 = thread_cpu_s();
    (void)sim.lidar_sweep(k);
    lidar_s += thread_cpu_s() - t0;
    ++sweeps;
  }
  for (int64_t k = 0; sim.imu_time_ns(k) < end_ns; ++k) {
    const double t0 = thread_cpu_s();
    (void)sim.imu_sample(k);
    imu_s += thread_cpu_s() - t0;
    ++samples;
  }
  const double total = camera_s + lidar_s + imu_s + truth_s;
  auto line = [&](const char* what, int64_t n, double cpu_s) {
    std::printf("  %-26s %5lld events  %8.2f ms each  %7.2f sim s per CPU s\n", what, static_cast<long long>(n),
                n > 0 ? 1e3 * cpu_s / static_cast<double>(n) : 0.0, cpu_s > 0 ? sim_seconds / cpu_s : 0.0);
  };
  line("camera 640x480 @ 30 Hz", frames, camera_s);
  if (frame_ms.size() > 1) {
    // The first frame also builds the sun shadow map and classifies every triangle it shows for the shadows;
    // the later ones show what a frame costs once a drive is under way (median, and the least: the machine's
    // quietest moment).
    std::vector<double> later(frame_ms.begin() + 1, frame_ms.end());
    std::sort(later.begin(), later.end());
    std::printf("    first frame %.1f ms; later frames median %.2f ms, least %.2f ms\n", frame_ms.front(),
                later[later.size() / 2], later.front());
  }
  line("LiDAR 16x1800 @ 10 Hz", sweeps, lidar_s);
  line("IMU @ 200 Hz", samples, imu_s);
  if (truth) line("per-object truth @ 10 Hz", frames / 3 + 1, truth_s);
  std::printf("  whole rig: %.2f sim s per CPU s (target >= 1.5); camera share %.0f %%\n", sim_seconds / total,
              100.0 * camera_s / total);
  if (frames > 1) {
    // Under way: the whole rig at the later frames' mean (the first frame's start-up left out, as the scene's
    // build is), the LiDAR and the IMU as measured.
    const double later_s = camera_s - frame_ms.front() / 1e3;
    const double per_sim_s = later_s / static_cast<double>(frames - 1) * (static_cast<double>(frames) / sim_seconds) +
                             (lidar_s + imu_s + truth_s) / sim_seconds;
    std::printf("  whole rig under way (without the first frame): %.2f sim s per CPU s\n", 1.0 / per_sim_s);
  }
  return 0;
}
