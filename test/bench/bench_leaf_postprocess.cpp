// Leaf post-processing cost per camera frame with 20 instances (DESIGN §5 steps 4-6), per step, and the
// expansion method compared: the paper's equidistant circles vs the exact offset (Clipper).
// Frame: 640 x 480; 7 leaves seen as 2 fragments each (10 px apart), 2 whole leaves, 4 stalks; masks
// from ellipses 50-80 px long; aligned depth with the leaves at 0.5-1.0 m. Neighbouring leaves touch in the
// image, so LeafMerge joins some of them (11 instances out) and OverlapCheck separates them again by
// depth (13 out: 7 leaves, 2 whole leaves, 4 stalks). Baseline in the same run: the
// corn_msgs round trip (to_msg + from_msg) of the same 20 instances, which every stage pays anyway.
// Thread CPU time per call, median of `kRuns` (after 3 warm-up calls); the ratio column is
// step / baseline. Plain main: run build-post/bin/bench_leaf_postprocess (or after `make bench`).
#include <algorithm>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "cornfusion/common/instances.hpp"
#include "cornfusion/leaf_postprocess/leaf_merge.hpp"
#include "cornfusion/leaf_postprocess/mask_postprocess.hpp"
#include "cornfusion/leaf_postprocess/overlap_check.hpp"

#include "bench_machine.hpp"

namespace lp = cornfusion::leaf_postprocess;
namespace cc = cornfusion::common;

namespace {

using cornfusion::bench::cpu_model;
using cornfusion::bench::cpuinfo_field;
using cornfusion::bench::load_average;
using cornfusion::bench::thread_cpu_ms;


constexpr int kRuns = 30;


double median_ms(const std::function<void()>& fn) {
  for (int i = 0; i < 3; ++i) fn();
  std::vector<double> t;
  for (int i = 0; i < kRuns; ++i) {
    const double t0 = thread_cpu_ms();
    fn();
    t.push_back(thread_cpu_ms() - t0);
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}



/// An instance with an elliptic mask (centre, semi-axes, angle) and a rough 32-vertex contour of it.
cc::Instance ellipse_instance(uint32_t id, cc::ObjectClass cls, cv::Point2f c, cv::Size axes, double deg) {
  cc::Instance in;
  in.id = id;
  in.object_class = cls;
  in.score = 0.7f;
  const cv::RotatedRect rr(c, cv::Size2f(2.0f * static_cast<float>(axes.width), 2.0f * static_cast<float>(axes.height)),
                           static_cast<float>(deg));
  in.box = rr.boundingRect() & cv::Rect(0, 0, 640, 480);
  in.mask = cv::Mat::zeros(in.box.size(), CV_8UC1);
  cv::ellipse(in.mask, cv::RotatedRect(c - cv::Point2f(static_cast<float>(in.box.x), static_cast<float>(in.box.y)), rr.size, rr.angle),
              cv::Scalar(255), cv::FILLED);
  std::vector<cv::Point> poly;
  cv::ellipse2Poly(cv::Point(static_cast<int>(c.x), static_cast<int>(c.y)), axes, static_cast<int>(deg), 0, 360, 12, poly);
  cc::Contour contour;
  for (const cv::Point& p : poly) contour.emplace_back(static_cast<float>(p.x), static_cast<float>(p.y));
  in.contours.push_back(contour);
  return in;
}

struct Frame {
  cc::InstanceSet raw;
  lp::DepthFrame depth;
};

Frame make_frame() {
  Frame f;
  f.raw.image_width = 640;
  f.raw.image_height = 480;
  f.raw.source = "bench";
  f.depth.depth_mm = cv::Mat(480, 640, CV_16UC1, cv::Scalar(2500));
  f.depth.fx_px = f.depth.fy_px = 600.0;
  f.depth.cx_px = 320.0;
  f.depth.cy_px = 240.0;
  uint32_t id = 1;
  for (int k = 0; k < 7; ++k) {  // leaves in two fragments, 10 px apart along their axis
    const float x = 60.0f + 80.0f * static_cast<float>(k), y = 100.0f + 40.0f * static_cast<float>(k % 3);
    const double deg = 10.0 * k - 30.0;
    const double z = 0.5 + 0.08 * k;
    const cv::Point2f axis(static_cast<float>(std::cos(deg * CV_PI / 180.0)), static_cast<float>(std::sin(deg * CV_PI / 180.0)));
    f.raw.instances.push_back(ellipse_instance(id++, cc::ObjectClass::kLeaf, cv::Point2f(x, y) - 35.0f * axis, cv::Size(30, 12), deg));
    f.raw.instances.push_back(ellipse_instance(id++, cc::ObjectClass::kLeaf, cv::Point2f(x, y) + 35.0f * axis, cv::Size(30, 12), deg));
    cv::ellipse(f.depth.depth_mm, cv::RotatedRect(cv::Point2f(x, y), cv::Size2f(140, 26), static_cast<float>(deg)),
                cv::Scalar(1000.0 * z), cv::FILLED);
  }
  for (int k = 0; k < 2; ++k) {
    f.raw.instances.push_back(ellipse_instance(id++, cc::ObjectClass::kLeaf, cv::Point2f(150.0f + 300.0f * static_cast<float>(k), 330.0f), cv::Size(40, 15), 20.0));
  }
  for (int k = 0; k < 4; ++k) {
    f.raw.instances.push_back(ellipse_instance(id++, cc::ObjectClass::kStalk, cv::Point2f(100.0f + 140.0f * static_cast<float>(k), 400.0f), cv::Size(6, 60), 0.0));
  }
  return f;
}

}  // namespace

int main() {
  std::printf("machine: %s, %s cores listed, load average %s\n", cpu_model().c_str(),
              cpuinfo_field("cpu cores").c_str(), load_average().c_str());
  std::printf("leaf post-processing, 640 x 480 frame, 20 instances (16 leaf fragments, 4 stalks); thread CPU time, "
              "median of %d\n",
              kRuns);
  const Frame f = make_frame();
  std_msgs::msg::Header h;
  const double baseline = median_ms([&] { cc::from_msg(cc::to_msg(f.raw, h)); });

  const lp::MaskPostprocessParams mp;
  const cc::InstanceSet post = lp::postprocess_masks(f.raw, mp).instances;
  const double t_mask = median_ms([&] { lp::postprocess_masks(f.raw, mp); });

  struct Row {
    std::string name;
    double ms;
    std::size_t out;
  };
  std::vector<Row> rows;
  cc::InstanceSet merged;
  for (const char* method : {"exact_offset", "circles"}) {
    for (const char* outline : {"closing", "inflated"}) {
      lp::LeafMergeParams p;
      p.method = method;
      p.outline = outline;
      p.radius_px = 8.0;
      const lp::LeafMergeResult r = lp::merge_leaves(post, p);
      if (std::string(method) == "exact_offset" && std::string(outline) == "closing") merged = r.instances;
      rows.push_back({std::string("LeafMerge ") + method + " / " + outline + " (r 8 px)",
                      median_ms([&] { lp::merge_leaves(post, p); }), r.instances.instances.size()});
    }
  }
  {
    lp::LeafMergeParams p;
    p.radius_m = 0.01;
    rows.push_back({"LeafMerge exact_offset / closing, radius_m 1 cm", median_ms([&] { lp::merge_leaves(post, p, &f.depth); }),
                    lp::merge_leaves(post, p, &f.depth).instances.instances.size()});
  }
  const lp::OverlapCheckParams op;
  const double t_check = median_ms([&] { lp::check_overlap(merged, f.depth, op); });

  const auto row = [&](const std::string& name, double ms, std::size_t out) {
    std::printf("  %-50s %8.3f ms  x%6.1f baseline  -> %zu instances\n", name.c_str(), ms, ms / baseline, out);
  };
  row("baseline: corn_msgs round trip (to_msg + from_msg)", baseline, f.raw.instances.size());
  row("MaskPostprocess (open 3 px, 24 edges)", t_mask, post.instances.size());
  for (const Row& r : rows) row(r.name, r.ms, r.out);
  row("OverlapCheck (stride 2 px, tolerance 2 cm)", t_check, lp::check_overlap(merged, f.depth, op).instances.instances.size());
  std::printf("  circles / exact_offset (closing): x%.2f\n", rows[2].ms / rows[0].ms);
  return 0;
}
