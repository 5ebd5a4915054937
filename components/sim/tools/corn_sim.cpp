// corn-sim (run as `corn sim ...`): the simulator's own tools.
//   corn sim render SCENARIO [--frame N] [--out DIR] [name:=value ...]
// renders camera frame N of a scenario and the LiDAR sweep under way at that instant to PNGs a person can
// judge: colour, depth colour-mapped, instance ids, the LiDAR from above, and all four on one sheet.
// SCENARIO is a name of launch_yaml/scenarios/ (or a launch file path); the simulator's parameters are read
// from that launch file exactly as `corn launch` reads them (same validation, file:line errors), name:=value
// overrides included.
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "cli.hpp"
#include "cornfusion/runtime/parameters.hpp"
#include "cornfusion/sim/scene.hpp"
#include "cornfusion/sim/simulation.hpp"
#include "cornfusion/viz/birds_eye.hpp"
#include "cornfusion/viz/depth.hpp"
#include "cornfusion/viz/instances.hpp"
#include "cornfusion/viz/overlay.hpp"
#include "cornfusion/viz/png.hpp"
#include "cornfusion/viz/tiles.hpp"

namespace fs = std::filesystem;
using namespace cornfusion;

namespace {

constexpr const char* kUsage =
    "usage: corn sim render SCENARIO [--frame N] [--out DIR] [name:=value ...]\n"
    "  Renders camera frame N (default 0) of SCENARIO and the LiDAR sweep under way at its instant:\n"
    "  DIR/SCENARIO_fN_{color,depth,instances,lidar_bev,sheet}.png (DIR default: .).\n"
    "  SCENARIO: a name in launch_yaml/scenarios/ (drive, field_row, lab_ranging_points, lab_leaf_curl,\n"
    "  turntable, dense_leaves) or a launch file; name:=value sets its launch arguments (seed:=2).\n";

constexpr const char* kSimulatorClass = "cornfusion::sim::FieldSimulator";

/// The launch file of `scenario`: a path as given, else launch_yaml/scenarios/<scenario>.yaml found from the
/// working directory upwards (so it works from the repository root and from build/).
std::string scenario_file(const std::string& scenario) {
  if (scenario.find('/') != std::string::npos || fs::path(scenario).extension() == ".yaml") return scenario;
  for (fs::path dir = fs::current_path();; dir = dir.parent_path()) {
    const fs::path f = dir / "launch_yaml" / "scenarios" / (scenario + ".yaml");
    if (fs::is_regular_file(f)) return fs::relative(f).string();
    if (dir == dir.root_path()) break;
  }
  throw tools::UsageError("no scenario '" + scenario + "': no launch_yaml/scenarios/" + scenario +
                          ".yaml here or in a directory above");
}

std::string fixed(double v, int digits) {
  std::ostringstream os;
  os << std::fixed << std::setprecision(digits) << v;
  return os.str();
}

int render(tools::Args& args) {
  std::string scenario;
  std::vector<std::string> overrides;
  int64_t frame = 0;
  std::string out_dir = ".";
  while (!args.done()) {
    const std::string w = args.next();
    if (w == "--frame") {
      frame = args.integer(w, 0, 100000000);
    } else if (w == "--out") {
      out_dir = args.value(w);
    } else if (tools::is_override(w)) {
      overrides.push_back(w);
    } else if (tools::is_option(w)) {
      throw tools::UsageError("unknown option '" + w + "'");
    } else if (scenario.empty()) {
      scenario = w;
    } else {
      throw tools::UsageError("one SCENARIO only, got '" + scenario + "' and '" + w + "'");
    }
  }
  if (scenario.empty()) throw tools::UsageError("no SCENARIO");
  const std::string file = scenario_file(scenario);

  tools::load_components();
  const auto launch = tools::load_launch(file, overrides);
  if (!launch) return tools::kExitUsage;
  const runtime::LaunchComponent* sim_component = nullptr;
  for (const auto& p : launch->processes) {
    for (const auto& c : p.components) {
      if (c.class_name == kSimulatorClass) sim_component = &c;
    }
  }
  if (!sim_component) {
    std::cerr << file << ": no " << kSimulatorClass << " component\n";
    return tools::kExitUsage;
  }
  const sim::SimulationParams params =
      runtime::ParamBinder<sim::SimulationParams>().build(sim_component->options.parameters);
  if (params.camera_rate_hz <= 0.0) {
    std::cerr << file << ": the camera is off (camera_rate_hz = 0): nothing to render\n";
    return tools::kExitUsage;
  }

  sim::Simulation simulation(params);
  const sim::CameraShot shot = simulation.camera_frame(frame);
  const double t_s = static_cast<double>(shot.t_ns) * 1e-9;
  const sim::RgbdFrame& f = shot.frame;


  const cv::Mat color = viz::to_bgr(f.rgb8, viz::ChannelOrder::kRgb);
  viz::DepthColorOptions dopt;
  dopt.legend = true;
  const cv::Mat depth = viz::depth_to_color(f.depth_mm, params.depth_min_m, 3.0, dopt);
  const cv::Mat instances = viz::instance_to_color(f.instance_id, f.object_class);

  std::vector<viz::Tile> tiles = {{color, "colour (rgb8)"},
                                  {depth, "aligned depth, 16UC1 mm (0.3-3 m; black = invalid)"},
                                  {instances, "ground truth instances (greens leaves, reds stalks)"}};
  cv::Mat bev;
  std::size_t lidar_points = 0;
  std::map<uint8_t, std::size_t> lidar_by_class;
  if (simulation.lidar()) {
    const auto k = static_cast<int64_t>(std::floor(t_s * params.lidar_rate_hz));
    const sim::LidarSweep sweep = simulation.lidar_sweep(k);
    const sim::LidarScan& s = sweep.scan;
    lidar_points = s.size();
    std::vector<uint8_t> cls(s.size(), sim::kClassSoil);
    for (std::size_t i = 0; i < s.size(); ++i) {
      cls[i] = simulation.instance_class(s.instance_id[i]);
      ++lidar_by_class[cls[i]];
    }
    viz::BevOptions bopt;
    bopt.ahead_m = 4.0;
    bopt.behind_m = 1.0;
    bopt.left_m = 1.5;
    bopt.right_m = 1.5;
    bopt.pixels_per_m = 160.0;
    bopt.color_by = viz::BevColorBy::kLabel;
    viz::BevValues values;
    values.label = viz::ConstSpan<uint32_t>(s.instance_id);
    values.object_class = viz::ConstSpan<uint8_t>(cls);
    bev = viz::birds_eye_view(s.x_m, s.y_m, s.z_m, bopt, values);
    tiles.push_back({bev, "LiDAR sweep " + std::to_string(k) + " from above, lidar_link (x up), by instance"});
  }

  fs::create_directories(out_dir);
  const std::string base = (fs::path(out_dir) / (params.scenario + "_f" + std::to_string(frame) + "_")).string();
  viz::write_png(base + "color.png", color);
  viz::write_png(base + "depth.png", depth);
  viz::write_png(base + "instances.png", instances);
  if (!bev.empty()) viz::write_png(base + "lidar_bev.png", bev);
  viz::TileOptions topt;
  topt.columns = 2;
  topt.cell_width_px = 480;
  viz::write_png(base + "sheet.png", viz::tile_images(tiles, topt));

  std::size_t leaf_px = 0;
  std::size_t stalk_px = 0;
  for (int r = 0; r < f.object_class.rows; ++r) {
    for (int c = 0; c < f.object_class.cols; ++c) {
      const uint8_t k = f.object_class.at<uint8_t>(r, c);
      leaf_px += k == sim::kClassLeaf;
      stalk_px += k == sim::kClassStalk;
    }
  }
  const auto truth_t0 = std::chrono::steady_clock::now();
  const std::vector<sim::ObjectTruth> truth = simulation.object_truth(shot);
  const double truth_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - truth_t0).count();
  const Eigen::Vector3d p = shot.T_world_base.translation();
  std::cout << "scenario " << params.scenario << " (" << file << "), seed " << params.seed << ": "
            << simulation.field().plants.size() << " plants, " << simulation.scene().triangle_count() << " triangles\n"
            << "frame " << frame << " at sim time " << fixed(t_s, 3) << " s: robot at (" << fixed(p.x(), 3) << ", "
            << fixed(p.y(), 3) << ", " << fixed(p.z(), 3) << ") m, site " << shot.state.site << ", step "
            << shot.state.step << "\n"
            << "camera: " << leaf_px << " leaf px, " << stalk_px << " stalk px of " << f.object_class.total()
            << "; LiDAR: " << lidar_points << " points (" << lidar_by_class[sim::kClassLeaf] << " leaf, "
            << lidar_by_class[sim::kClassStalk] << " stalk)\n"
            << "ground truth: " << truth.size() << " leaves and stalks in view (" << fixed(truth_ms, 1) << " ms)";
  for (const sim::ObjectTruth& t : truth) {
    if (t.visible_pixels < 500) continue;
    std::cout << "\n  " << (t.object_class == sim::kClassStalk ? "stalk" : "leaf ") << " " << t.instance_id << " of plant "
              << t.plant_id << ": " << t.visible_pixels << " px, mean distance " << fixed(t.range.mean_forward_distance_m, 3)
              << " m, left/right/top/bottom " << fixed(t.range.left.depth_m, 3) << " / " << fixed(t.range.right.depth_m, 3)
              << " / " << fixed(t.range.top.depth_m, 3) << " / " << fixed(t.range.bottom.depth_m, 3) << " m";
  }
  std::cout << "\n"
            << "wrote " << base << "{color,depth,instances" << (bev.empty() ? "" : ",lidar_bev") << ",sheet}.png\n";
  return tools::kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  const std::vector<std::string> words(argv + 1, argv + argc);
  if (words.empty() || words[0] == "--help" || words[0] == "-h" || words[0] == "help") {
    (words.empty() ? std::cerr : std::cout) << kUsage;
    return words.empty() ? tools::kExitUsage : tools::kExitOk;
  }
  if (words[0] != "render") {
    std::cerr << "corn sim: unknown command '" << words[0] << "'\n" << kUsage;
    return tools::kExitUsage;
  }
  try {
    tools::Args args(std::vector<std::string>(words.begin() + 1, words.end()));
    return render(args);
  } catch (const tools::UsageError& e) {
    std::cerr << "corn sim render: " << e.what() << "\n" << kUsage;
    return tools::kExitUsage;
  } catch (const std::exception& e) {
    std::cerr << "corn sim render: " << e.what() << "\n";
    return tools::kExitFailure;
  }
}
