// corn-oracle-sweep: calibrates the oracle segmenter's error model (oracle.hpp) against the leaf ICP of an
// evaluation launch file (docs/algorithms/segmentation.md, "Calibration").
//   corn-oracle-sweep EVAL.yaml [--stride N] [--no-post] [--links CSV] [--variant NAME[:key=value,...]] ...
//                     [name:=value ...]
// Reads the simulator's, the segmenter's, the post-processing stages' and the Evaluator's parameters from the
// launch file exactly as `corn eval` does (name:=value sets its launch arguments), renders the frames the
// Evaluator would score once (every N-th of them), then for every variant (the launch file's segmenter
// parameters with the variant's oracle parameters changed, and its post-processing parameters: keys masks.*,
// merge.*, overlap.* for MaskPostprocess, LeafMerge, OverlapCheck) runs the oracle, the leaf post-processing chain
// (mask post-processing -> merge -> overlap check, in-process, on the same frames) and the ICP of the raw and the
// post-processed instances, and prints one Markdown table row per variant, plus the raw ICP by visible size.
// The same stages and ICP code as `corn eval`, without the transport: figures agree with a full run within the
// sampling noise of the error model (different random draws: the stamps are the frames' sim times).
// --links CSV: every pair of leaf fragments whose expanded contours overlap (LeafMerge's candidates), per variant,
// with what decided it, its depth measurements and whether the two came from one truth leaf (oracle ids).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

#include <opencv2/core.hpp>

#include "cli.hpp"
#include "cornfusion/evaluation/icp.hpp"
#include "cornfusion/leaf_postprocess/depth.hpp"
#include "cornfusion/leaf_postprocess/leaf_merge.hpp"
#include "cornfusion/leaf_postprocess/mask_postprocess.hpp"
#include "cornfusion/leaf_postprocess/overlap_check.hpp"
#include "cornfusion/runtime/parameters.hpp"
#include "cornfusion/segmentation/oracle.hpp"
#include "cornfusion/segmentation/segmenter_params.hpp"
#include "cornfusion/sim/simulation.hpp"

using namespace cornfusion;

namespace {

constexpr const char* kUsage =
    "usage: corn-oracle-sweep EVAL.yaml [--stride N] [--no-post] [--links CSV] [--variant NAME[:key=value,...]] ...\n"
    "                         [name:=value ...]\n"
    "  Renders the frames the Evaluator of EVAL.yaml scores (every N-th, default 1) and prints the raw and\n"
    "  post-processed leaf ICP of the oracle segmenter for each variant: the launch file's segmenter parameters\n"
    "  with key=value (oracle parameters) changed, and the post-processing parameters with masks.key=value,\n"
    "  merge.key=value, overlap.key=value. Without --variant: one, 'launch'. name:=value sets launch arguments\n"
    "  (seed:=2, segmentation_params:=FILE). --links CSV writes LeafMerge's candidate pairs of every variant.\n";

const runtime::ParamValues* parameters_of(const runtime::LaunchDescription& launch, const std::string& cls) {
  for (const auto& p : launch.processes) {
    for (const auto& c : p.components) {
      if (c.class_name == cls) return &c.options.parameters;
    }
  }
  return nullptr;
}

template <typename T>
T get(const runtime::ParamValues& values, const std::string& name, T fallback) {
  for (const auto& [k, v] : values) {
    if (k != name) continue;
    if (const auto* x = std::get_if<T>(&v)) return *x;
    if constexpr (std::is_same_v<T, double>) {
      if (const auto* i = std::get_if<int64_t>(&v)) return static_cast<double>(*i);
    }
  }
  return fallback;
}

struct Variant {
  std::string name;
  std::vector<std::pair<std::string, std::string>> changes;  ///< Segmenter (oracle) parameters
  std::vector<std::pair<std::string, std::string>> post;  ///< "merge.radius_px" -> "4"
};

bool is_post_key(const std::string& key) {
  return key.rfind("masks.", 0) == 0 || key.rfind("merge.", 0) == 0 || key.rfind("overlap.", 0) == 0;
}

/// `values` with the variant's `prefix` keys set (typed by P's declaration).
/// @throws tools::UsageError for an undeclared key or a value of the wrong type.
template <typename P>
runtime::ParamValues with_changes(runtime::ParamValues values, const std::string& prefix,
                                  const std::vector<std::pair<std::string, std::string>>& post) {
  const runtime::ParamBinder<P> binder;
  for (const auto& [key, text] : post) {
    if (key.rfind(prefix, 0) != 0) continue;
    const std::string name = key.substr(prefix.size());
    const runtime::ParamDescriptor* d = binder.schema().find(name);
    if (d == nullptr) throw tools::UsageError("variant: no parameter '" + key + "'");
    runtime::ParamValue v;
    try {
      switch (d->type) {
        case runtime::ParamType::kBool: v = (text == "true" || text == "1"); break;
        case runtime::ParamType::kInt: v = static_cast<int64_t>(std::stoll(text)); break;
        case runtime::ParamType::kDouble: v = std::stod(text); break;
        case runtime::ParamType::kString: v = text; break;
        default: throw tools::UsageError("variant: '" + key + "' is a list");
      }
    } catch (const std::logic_error&) {
      throw tools::UsageError("variant: '" + key + "=" + text + "' has the wrong type");
    }
    values.erase(std::remove_if(values.begin(), values.end(), [&](const auto& kv) { return kv.first == name; }),
                 values.end());
    values.emplace_back(name, v);
  }
  return values;
}

Variant parse_variant(const std::string& text) {
  Variant v;
  const auto colon = text.find(':');
  v.name = text.substr(0, colon);
  if (colon == std::string::npos) return v;
  std::stringstream ss(text.substr(colon + 1));
  std::string item;
  while (std::getline(ss, item, ',')) {
    const auto eq = item.find('=');
    if (eq == std::string::npos) throw tools::UsageError("variant '" + v.name + "': '" + item + "' is not key=value");
    const std::string key = item.substr(0, eq);
    if (is_post_key(key)) {
      v.post.emplace_back(key, item.substr(eq + 1));
      continue;
    }
    if (runtime::ParamBinder<segmentation::SegmenterParams>().schema().find(key) == nullptr) {
      throw tools::UsageError("variant '" + v.name + "': no oracle parameter '" + key + "'");
    }
    v.changes.emplace_back(key, item.substr(eq + 1));
  }
  return v;
}

struct Frame {
  int64_t stamp_ns = 0;
  int group = 0;
  uint32_t subject = 0;
  cv::Mat ids, cls, rgb, depth_mm;
};

std::string pct(std::size_t complete, std::size_t counted) {
  if (counted == 0) return "–";
  char buf[16];
  std::snprintf(buf, sizeof buf, "%.1f", 100.0 * static_cast<double>(complete) / static_cast<double>(counted));
  return buf;
}

/// One CSV row per LeafMerge candidate pair of a frame (the header is written by run()).
void write_links(std::FILE* out, const std::string& variant, int64_t stamp_ns, const common::InstanceSet& in,
                 const leaf_postprocess::LeafMergeResult& r) {
  using D = leaf_postprocess::LinkCandidate::Decision;
  auto area = [&](std::size_t k) {
    const common::Instance& x = in.instances[k];
    return x.mask.empty() ? 0 : cv::countNonZero(x.mask);
  };
  for (const auto& c : r.candidates) {
    const common::Instance &a = in.instances[c.i], &b = in.instances[c.j];
    const char* decision = c.decision == D::kLinked      ? "linked"
                           : c.decision == D::kTouching  ? "touching"
                           : c.decision == D::kDepthStep ? "depth_step"
                           : c.decision == D::kNoContactDepth ? "no_contact_depth"
                                                         : "gap_behind";
    std::fprintf(out, "%s,%lld,%u,%u,%d,%d,%d,%.2f,%.2f,%s,%.4f,%.4f,%zu,%zu,%zu,%.4f\n", variant.c_str(),
                 static_cast<long long>(stamp_ns), a.id, b.id, a.id / 256 == b.id / 256 ? 1 : 0, area(c.i), area(c.j),
                 r.radius_px[c.i], r.radius_px[c.j], decision, c.contact_depth_i_m, c.contact_depth_j_m, c.gap_px,
                 c.gap_valid_px, c.gap_behind_px, c.gap_median_depth_m);
  }
}

int run(tools::Args& args) {
  std::string file;
  std::vector<std::string> overrides;
  std::vector<Variant> variants;
  int64_t stride = 1;
  bool post = true;
  std::string links_file;
  while (!args.done()) {
    const std::string w = args.next();
    if (w == "--links") {
      links_file = args.value(w);
    } else if (w == "--stride") {
      stride = args.integer(w, 1, 1000);
    } else if (w == "--no-post") {
      post = false;
    } else if (w == "--variant") {
      variants.push_back(parse_variant(args.value(w)));
    } else if (tools::is_override(w)) {
      overrides.push_back(w);
    } else if (tools::is_option(w)) {
      throw tools::UsageError("unknown option '" + w + "'");
    } else if (file.empty()) {
      file = w;
    } else {
      throw tools::UsageError("one launch file only");
    }
  }
  if (file.empty()) throw tools::UsageError("no launch file");
  if (variants.empty()) variants.push_back({"launch", {}, {}});

  tools::load_components();
  const auto launch = tools::load_launch(file, overrides);
  if (!launch) return tools::kExitUsage;
  const auto* sim_values = parameters_of(*launch, "cornfusion::sim::FieldSimulator");
  const auto* seg_values = parameters_of(*launch, "cornfusion::segmentation::Segmenter");
  const auto* eval_values = parameters_of(*launch, "cornfusion::evaluation::Evaluator");
  if (!sim_values || !seg_values || !eval_values) {
    std::cerr << file << ": needs a FieldSimulator, a Segmenter and an Evaluator\n";
    return tools::kExitUsage;
  }
  const sim::SimulationParams sp = runtime::ParamBinder<sim::SimulationParams>().build(*sim_values);
  const uint64_t seed = static_cast<uint64_t>(get<int64_t>(*seg_values, "seed", 1));
  evaluation::IcpParams icp;
  icp.min_visible_px = static_cast<int>(get<int64_t>(*eval_values, "icp_min_visible_px", icp.min_visible_px));
  icp.min_coverage = get<double>(*eval_values, "icp_min_coverage", icp.min_coverage);
  icp.min_iou = get<double>(*eval_values, "icp_min_iou", icp.min_iou);
  icp.boundary_tolerance_px =
      static_cast<int>(get<int64_t>(*eval_values, "icp_boundary_tolerance_px", icp.boundary_tolerance_px));
  const bool only_at_sites = get<bool>(*eval_values, "only_at_sites", false);
  const bool subject_only = get<bool>(*eval_values, "icp_subject_only", false);
  const std::string group_by = get<std::string>(*eval_values, "group_by", "auto");

  runtime::ParamValues mask_values, merge_values, overlap_values;
  if (const auto* v = parameters_of(*launch, "cornfusion::leaf_postprocess::MaskPostprocess")) mask_values = *v;
  if (const auto* v = parameters_of(*launch, "cornfusion::leaf_postprocess::LeafMerge")) merge_values = *v;
  if (const auto* v = parameters_of(*launch, "cornfusion::leaf_postprocess::OverlapCheck")) overlap_values = *v;
  std::FILE* links = nullptr;
  if (!links_file.empty()) {
    links = std::fopen(links_file.c_str(), "w");
    if (links == nullptr) {
      std::cerr << links_file << ": cannot write\n";
      return tools::kExitUsage;
    }
    std::fprintf(links,
                 "variant,stamp_ns,id_i,id_j,same_leaf,area_i_px,area_j_px,radius_i_px,radius_j_px,decision,"
                 "contact_depth_i_m,contact_depth_j_m,gap_px,gap_valid_px,gap_behind_px,gap_median_depth_m\n");
  }

  // The frames the Evaluator scores (every stride-th).
  const auto t0 = std::chrono::steady_clock::now();
  sim::Simulation simulation(sp);
  const int64_t start_ns = static_cast<int64_t>(std::llround(sp.start_time_s * 1e9));
  const auto& k_px = simulation.camera()->intrinsics();
  std::vector<Frame> frames;
  int64_t selected = 0;
  for (int64_t k = 0;; ++k) {
    const int64_t t = simulation.camera_time_ns(k);
    if (t == sim::Simulation::kNever || t > simulation.end_ns()) break;
    const sim::ScenarioState s = simulation.state_at(static_cast<double>(t) * 1e-9);
    if (only_at_sites && s.site == 0) continue;
    if (selected++ % stride != 0) continue;
    sim::CameraShot shot = simulation.camera_frame(k);
    Frame f;
    f.stamp_ns = start_ns + shot.t_ns;
    const int site = static_cast<int>(shot.state.site), step = static_cast<int>(shot.state.step);
    f.group = group_by == "none" ? 0 : group_by == "site" ? site : group_by == "step" ? step : (step != 0 ? step : site);
    f.subject = simulation.subject_instance_id(shot.state);
    f.ids = shot.frame.instance_id;
    f.cls = shot.frame.object_class;
    f.rgb = shot.frame.rgb8;
    if (post) f.depth_mm = shot.frame.depth_mm;
    frames.push_back(std::move(f));
  }
  const double render_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cout << file << ": " << frames.size() << " of " << selected << " scored frames (stride " << stride
            << "), rendered in " << static_cast<int>(render_s) << " s\n\n";

  const std::vector<int> size_bins = {300, 400, 600, 1000, 2000, 5000, 1 << 30};
  std::cout << "| variant | raw ICP % | post ICP % | raw min-max by group | post min-max by group | leaf-frames |"
               " raw by visible px 300/400/600/1k/2k/5k+ | after masks / merge % | post lost: coverage / IoU, gained | s |\n"
               "|---|---:|---:|---|---|---:|---|---|---|---:|\n";
  for (const Variant& v : variants) {
    const auto v0 = std::chrono::steady_clock::now();
    const segmentation::OracleParams op = runtime::ParamBinder<segmentation::SegmenterParams>()
                                              .build(with_changes<segmentation::SegmenterParams>(*seg_values, "", v.changes))
                                              .oracle();
    const auto mpp = runtime::ParamBinder<leaf_postprocess::MaskPostprocessParams>().build(
        with_changes<leaf_postprocess::MaskPostprocessParams>(mask_values, "masks.", v.post));
    const auto lmp = runtime::ParamBinder<leaf_postprocess::LeafMergeParams>().build(
        with_changes<leaf_postprocess::LeafMergeParams>(merge_values, "merge.", v.post));
    const auto ocp = runtime::ParamBinder<leaf_postprocess::OverlapCheckParams>().build(
        with_changes<leaf_postprocess::OverlapCheckParams>(overlap_values, "overlap.", v.post));
    evaluation::IcpTally raw, pst, after_masks, after_merge;  // the post-processing chain stage by stage
    std::size_t lost_coverage = 0, lost_iou = 0, gained = 0;  // leaf-frames complete raw / post only
    std::vector<std::pair<std::size_t, std::size_t>> by_size(size_bins.size() - 1);
    for (const Frame& f : frames) {
      const segmentation::OracleResult r = segmentation::oracle_segment(f.ids, f.cls, f.rgb, op, seed, f.stamp_ns);
      auto score = [&](const common::InstanceSet& set) {
        std::vector<evaluation::LeafRecognition> leaves = evaluation::recognise_leaves(f.ids, f.cls, set, icp);
        if (subject_only) {
          std::vector<evaluation::LeafRecognition> kept;
          for (const auto& l : leaves) {
            if (l.truth_id == f.subject) kept.push_back(l);
          }
          leaves = std::move(kept);
        }
        return leaves;
      };
      const auto leaves = score(r.set);
      raw.add(leaves, f.group);
      for (const auto& l : leaves) {
        for (std::size_t b = 0; b + 1 < size_bins.size(); ++b) {
          if (l.visible_px >= size_bins[b] && l.visible_px < size_bins[b + 1]) {
            ++by_size[b].first;
            by_size[b].second += l.complete ? 1 : 0;
          }
        }
      }
      if (post) {
        leaf_postprocess::DepthFrame d;
        d.depth_mm = f.depth_mm;
        d.fx_px = k_px.fx_px;
        d.fy_px = k_px.fy_px;
        d.cx_px = k_px.cx_px;
        d.cy_px = k_px.cy_px;
        const auto m = leaf_postprocess::postprocess_masks(r.set, mpp);
        after_masks.add(score(m.instances), f.group);
        const auto g = leaf_postprocess::merge_leaves(m.instances, lmp, &d);
        after_merge.add(score(g.instances), f.group);
        if (links != nullptr) write_links(links, v.name, f.stamp_ns, m.instances, g);
        const auto c = leaf_postprocess::check_overlap(g.instances, d, ocp);
        const auto checked = score(c.instances);
        pst.add(checked, f.group);
        for (std::size_t k = 0; k < leaves.size() && k < checked.size(); ++k) {  // both in truth id order
          if (leaves[k].complete && !checked[k].complete) {
            ++(checked[k].best_coverage < icp.min_coverage ? lost_coverage : lost_iou);
          } else if (!leaves[k].complete && checked[k].complete) {
            ++gained;
          }
        }
      }
    }
    auto range = [](const evaluation::IcpTally& t) {
      double lo = 1e9, hi = -1e9;
      for (const auto& [g, n] : t.groups()) {
        const double x = t.icp_pct(g);
        if (std::isfinite(x)) {
          lo = std::min(lo, x);
          hi = std::max(hi, x);
        }
      }
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.1f-%.1f", lo, hi);
      return lo <= hi ? std::string(buf) : std::string("–");
    };
    std::string sizes;
    for (const auto& [n, c] : by_size) sizes += (sizes.empty() ? "" : " / ") + pct(c, n);
    std::string name = v.name;
    for (const auto& [key, value] : v.changes) {
      std::ostringstream os;
      os << value;
      name += (name == v.name ? " (" : ", ") + key + "=" + os.str();
    }
    for (const auto& [key, value] : v.post) name += (name == v.name ? " (" : ", ") + key + "=" + value;
    if (name != v.name) name += ")";
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - v0).count();
    std::cout << "| " << name << " | " << pct(raw.complete(), raw.counted()) << " | "
              << (post ? pct(pst.complete(), pst.counted()) : "–") << " | " << range(raw) << " | "
              << (post ? range(pst) : "–") << " | " << raw.counted() << " | " << sizes << " | "
              << (post ? pct(after_masks.complete(), after_masks.counted()) + " / " +
                             pct(after_merge.complete(), after_merge.counted())
                       : "–")
              << " | "
              << (post ? std::to_string(lost_coverage) + " / " + std::to_string(lost_iou) + ", " + std::to_string(gained)
                       : "–")
              << " | " << static_cast<int>(s) << " |" << std::endl;
  }
  if (links != nullptr) std::fclose(links);
  return tools::kExitOk;
}

}  // namespace

int main(int argc, char** argv) { return tools::run_command("corn-oracle-sweep", kUsage, argc, argv, true, run); }
