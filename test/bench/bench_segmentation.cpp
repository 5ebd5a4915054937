// Segmentation backends, per frame: the yolov8_onnx backend's stages separately — letterbox + blob, the
// OpenCV DNN forward pass to the raw head tensors (the baseline), the C++ decoding (DFL boxes + threshold +
// NMS + masks) and the contours of the InstanceSet — on the real YOLOv8n-seg at 320 px and bus.jpg
// (../shared/data/yolov8n-seg/, skipped when absent); and the oracle on a synthetic 640 x 480 truth frame,
// its full error model against the same frame with every error off (the baseline).
// Wall time (OpenCV DNN uses every core) and, for the oracle, also process CPU time (steadier on a shared
// machine), medians (and minima) over `rounds` runs.
// Usage: bench_segmentation [rounds (default 20)]
#include <time.h>

#include <algorithm>
#include <cmath>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "cornfusion/segmentation/oracle.hpp"
#include "cornfusion/segmentation/yolo_segmenter.hpp"

#include "bench_machine.hpp"

namespace seg = cornfusion::segmentation;

namespace {

using cornfusion::bench::cpu_model;
using cornfusion::bench::load_average;


struct Stat {
  double median = 0.0;
  double min = 0.0;
};

double process_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

/// Wall time of `fn` (or, with `cpu`, the CPU time of all the process's threads) over `rounds` calls.
Stat time_ms(int rounds, const std::function<void()>& fn, bool cpu = false) {
  std::vector<double> v;
  for (int i = 0; i < rounds; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = cpu ? process_cpu_ms() : 0.0;
    fn();
    v.push_back(cpu ? process_cpu_ms() - c0
                    : std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return {n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]), v.front()};
}



void row(const char* what, const Stat& s, double baseline_median) {
  std::printf("  %-46s %8.2f ms  (min %7.2f)  %5.1f %% of the baseline\n", what, s.median, s.min,
              baseline_median > 0.0 ? 100.0 * s.median / baseline_median : 0.0);
}

void bench_yolo(int rounds) {
  const std::string dir = CORNFUSION_YOLO_DATA_DIR;
  const std::string model = dir + "/yolov8n-seg-coco-320.onnx";
  cv::Mat bgr = cv::imread(dir + "/bus.jpg", cv::IMREAD_COLOR);
  if (!std::ifstream(model).good() || bgr.empty()) {
    std::printf("yolov8_onnx: skipped (no %s or bus.jpg)\n", model.c_str());
    return;
  }
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  seg::YoloOptions o;
  o.model_path = model;
  seg::YoloSegmenter s(o);
  // Warm up (first forward allocates), then the stages one by one.
  for (int i = 0; i < 3; ++i) s.detect(rgb);
  seg::Letterbox lb;
  seg::HeadTensors head = s.forward_raw(rgb, &lb);
  const Stat forward = time_ms(rounds, [&] { head = s.forward_raw(rgb, &lb); });
  const Stat forward_cpu = time_ms(rounds, [&] { head = s.forward_raw(rgb, &lb); }, true);
  std::vector<seg::Candidate> cand;
  const Stat boxes = time_ms(rounds, [&] { cand = seg::decode_raw_head(head, 0.25f); });
  std::vector<seg::Candidate> kept;
  const Stat nms = time_ms(rounds, [&] { kept = seg::nms_per_class(cand, 0.45f, 300); });
  std::vector<seg::Detection> dets;
  const Stat masks = time_ms(rounds, [&] {
    dets.clear();
    for (const auto& c : kept) dets.push_back(seg::to_detection(c, head.protos, lb, rgb.cols, rgb.rows, 0.5f));
  });
  const std::vector<cornfusion::common::ObjectClass> all_leaf(80, cornfusion::common::ObjectClass::kLeaf);
  const Stat contours = time_ms(rounds, [&] { seg::to_instance_set(dets, all_leaf, rgb.cols, rgb.rows, true); });
  // detect() end to end, with its own split (YoloTimings).
  std::vector<double> pre, fwd, dec;
  const Stat whole = time_ms(rounds, [&] {
    const seg::YoloOutput out = s.detect(rgb);
    pre.push_back(out.timings.preprocess_ms);
    fwd.push_back(out.timings.forward_ms);
    dec.push_back(out.timings.decode_ms);
  });
  const auto stat = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return Stat{v[v.size() / 2], v.front()};
  };
  std::printf("yolov8_onnx: YOLOv8n-seg, input %d px, bus.jpg %dx%d -> %zu candidates > 0.25, %zu detections; "
              "OpenCV threads %d\n",
              s.input_size(), rgb.cols, rgb.rows, cand.size(), kept.size(), cv::getNumThreads());
  std::printf("  baseline: OpenCV DNN forward to the raw head tensors\n");
  row("forward (baseline)", forward, forward.median);
  row("forward, CPU time of all threads", forward_cpu, forward.median);
  row("decode: DFL boxes + scores over 2100 anchors", boxes, forward.median);
  row("decode: per-class NMS", nms, forward.median);
  row("decode: masks (sigmoid(c . P), crop, resample)", masks, forward.median);
  row("contours -> InstanceSet", contours, forward.median);
  row("detect() end to end", whole, forward.median);
  row("  of which letterbox + blob", stat(pre), forward.median);
  row("  of which forward", stat(fwd), forward.median);
  row("  of which decode (boxes, NMS, masks)", stat(dec), forward.median);
}

void bench_oracle(int rounds) {
  // A 640 x 480 truth frame: 40 leaves (ribbons 60-220 px long, half of each a thin, edge-on stretch) and 8
  // stalks crossed by leaves.
  cv::Mat ids(480, 640, CV_32SC1, cv::Scalar(1)), cls(480, 640, CV_8UC1, cv::Scalar(0));
  cv::Mat rgb(480, 640, CV_8UC3, cv::Scalar(90, 70, 50));
  cv::RNG rng(7);
  for (int k = 0; k < 8; ++k) {
    const cv::Rect r(40 + 75 * k, 20, 10, 440);
    ids(r).setTo(1000 + k);
    cls(r).setTo(2);
  }
  for (int k = 0; k < 40; ++k) {
    const cv::Point a(rng.uniform(0, 640), rng.uniform(0, 480));
    const double len = rng.uniform(60.0, 220.0), dir = rng.uniform(0.0, 2.0 * CV_PI);
    const cv::Point b(a.x + static_cast<int>(len * std::cos(dir)), a.y + static_cast<int>(len * std::sin(dir)));
    const cv::Point m((a.x + b.x) / 2, (a.y + b.y) / 2);
    cv::Mat one = cv::Mat::zeros(480, 640, CV_8UC1);
    cv::line(one, a, m, cv::Scalar(255), rng.uniform(8, 20));
    cv::line(one, m, b, cv::Scalar(255), 3);
    ids.setTo(2000 + k, one);
    cls.setTo(1, one);
    rgb.setTo(cv::Scalar(40, 140 + k, 40), one);
  }
  seg::OracleParams off;
  off.leaf_fragment_probability = 0.0;
  off.boundary_jitter_px = 0.0;
  off.min_area_px = 0.0;
  off.small_area_px = 0.0;
  off.miss_probability = 0.0;
  off.class_confusion_probability = 0.0;
  seg::OracleResult r;
  int64_t stamp = 0;
  const Stat base = time_ms(rounds, [&] { r = seg::oracle_segment(ids, cls, rgb, off, 1, stamp += 33'333'333); });
  const std::size_t n_off = r.set.instances.size();
  const Stat full = time_ms(rounds, [&] { r = seg::oracle_segment(ids, cls, rgb, seg::OracleParams{}, 1, stamp += 33'333'333); });
  const Stat base_cpu = time_ms(rounds, [&] { seg::oracle_segment(ids, cls, rgb, off, 1, stamp += 33'333'333); }, true);
  seg::OracleParams no_jitter;
  no_jitter.boundary_jitter_px = 0.0;
  const Stat no_jitter_cpu = time_ms(rounds, [&] { seg::oracle_segment(ids, cls, rgb, no_jitter, 1, stamp += 33'333'333); }, true);
  const Stat full_cpu = time_ms(rounds, [&] { seg::oracle_segment(ids, cls, rgb, seg::OracleParams{}, 1, stamp += 33'333'333); }, true);
  std::printf("oracle: 640x480, %zu truth instances -> %zu instances (errors off), %zu (defaults: %zu pieces missed, "
              "%zu leaves fragmented)\n",
              r.truth_instances, n_off, r.set.instances.size(), r.missed, r.fragmented);
  std::printf("  baseline: the oracle with every error off (truth -> masks, contours)\n");
  row("errors off (baseline), wall", base, base.median);
  row("default error model, wall", full, base.median);
  row("errors off (baseline), CPU", base_cpu, base_cpu.median);
  row("defaults without boundary jitter, CPU", no_jitter_cpu, base_cpu.median);
  row("default error model, CPU", full_cpu, base_cpu.median);
}

}  // namespace

int main(int argc, char** argv) {
  const int rounds = argc > 1 ? std::max(1, std::atoi(argv[1])) : 20;
  std::printf("bench_segmentation: wall time, medians (min) over %d runs\n", rounds);
  std::printf("machine: %s, %u hardware threads, load average %s\n", cpu_model().c_str(),
              std::thread::hardware_concurrency(), load_average().c_str());
  bench_yolo(rounds);
  bench_oracle(rounds);
  return 0;
}
