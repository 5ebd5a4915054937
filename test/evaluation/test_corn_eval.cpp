// corn eval end to end: the shipped evaluation launch files run (simulator -> recognition stages -> Evaluator,
// in one process, lockstep) for a few frames and write a report of the documented structure. No figures are
// asserted: accuracy is judged from the reports (docs/results.md).
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "cornfusion/runtime/launch.hpp"
#include "cornfusion/runtime/loader.hpp"
#include "cornfusion/runtime/registry.hpp"

namespace {

std::string read(const std::filesystem::path& p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

class CornEval : public ::testing::TestWithParam<const char*> {};

TEST_P(CornEval, RunsAFewFramesAndWritesTheReport) {
  const std::string scenario = GetParam();
  const auto out = std::filesystem::temp_directory_path() / ("cornfusion_corn_eval_" + scenario);
  std::filesystem::remove_all(out);
  // From the source tree (launch_yaml/eval/ and config/ are found from the working directory).
  const std::string cmd = "cd " + std::string(CORNFUSION_SOURCE_DIR) + " && " + std::string(CORNFUSION_BINARY_DIR) +
                          "/bin/corn eval " + scenario + " --frames 4 --out " + out.string() + " > " + out.string() +
                          ".log 2>&1";
  std::filesystem::create_directories(out.parent_path());
  const int rc = std::system(cmd.c_str());
  ASSERT_EQ(rc, 0) << cmd << "\n" << read(out.string() + ".log");
  const auto summary = nlohmann::json::parse(read(out / "summary.json"));
  EXPECT_EQ(summary["scenario"], scenario);
  EXPECT_GE(summary["frames_evaluated"].get<int>(), 4);
  for (const char* key : {"icp_raw_pct", "icp_post_pct"}) {
    ASSERT_TRUE(summary.contains(key)) << key;
    // A number when leaves were counted, null otherwise (e.g. field_row's first frames are between sites).
    EXPECT_TRUE(summary[key].is_number() || summary[key].is_null()) << key;
  }
  EXPECT_TRUE(summary["paper"].contains("icp_lab_pct"));
  if (scenario == "lab_ranging_points" || scenario == "field_row") {  // the ranging series, split at 30 cm
    for (const char* mode : {"fused", "lidar", "depth"}) {
      ASSERT_TRUE(summary["range_unranged"][mode].is_number_unsigned()) << mode;
      for (const char* split : {"below_30cm", "beyond_30cm"}) {
        ASSERT_TRUE(summary["range_err_cm"][mode].contains(split)) << mode << " " << split;
        ASSERT_TRUE(summary["hull_err_max_cm"][mode].contains(split)) << mode << " " << split;
      }
    }
  }
  if (scenario == "turntable" || scenario == "field_row") {  // stalk clustering: FILL-DBSCAN and the 3D baseline
    for (const char* series : {"fill_dbscan", "dbscan_3d"}) {
      for (const char* key : {"stalks_clustered", "stalks_total", "stalk_groups_clustered", "stalk_plants_clustered"}) {
        ASSERT_TRUE(summary[key].contains(series)) << key << " " << series;
        EXPECT_TRUE(summary[key][series].is_number_unsigned()) << key << " " << series;
      }
      EXPECT_LE(summary["stalks_clustered"][series].get<int>(), summary["stalks_total"][series].get<int>());
    }
    ASSERT_TRUE(summary.contains("stalk_tracks"));
    EXPECT_TRUE(summary["stalk_tracks"]["id_switches"].is_number_unsigned());
    EXPECT_EQ(read(out / "stalk_frames.csv")
                  .rfind("stamp_ns,site,step,series,plant_id,instances,stalks_holding,instances_lost,foreign_instances,"
                         "stalk_id,outcome\n",
                         0),
              0u);
  }
  if (scenario == "turntable") {
    // Stalk frames trail the camera frames (the fusion stages wait for the LiDAR sweep), so after 4 camera frames
    // none may have been scored yet: the section and the keys are there, the figures come from full runs.
    EXPECT_NE(read(out / "report.md").find("## Stalk clustering"), std::string::npos);
  }
  const std::string csv = read(out / "icp_frames.csv");
  EXPECT_EQ(csv.rfind("stamp_ns,site,step,series,truth_id,visible_px,coverage,iou,fragments,complete\n", 0), 0u);
  const std::string md = read(out / "report.md");
  EXPECT_NE(md.find("# Evaluation: " + scenario), std::string::npos) << md;
  EXPECT_NE(md.find("| **all** |"), std::string::npos) << md;
  // The report printed at the end is the final one.
  EXPECT_NE(read(out.string() + ".log").find("# Evaluation: " + scenario), std::string::npos);
  std::filesystem::remove_all(out);
  std::filesystem::remove(out.string() + ".log");
}

INSTANTIATE_TEST_SUITE_P(Shipped, CornEval, ::testing::Values("lab_leaf_curl", "field_row", "lab_ranging_points", "turntable"));

// corn eval --compare: two experiment files of a group run into OUT/<stem>/ and one table compares their summaries,
// nested figures by their dotted paths.
TEST(CornEvalCompare, RunsEveryFileAndPrintsOneTableWithTheNestedFigures) {
  const auto out = std::filesystem::temp_directory_path() / "cornfusion_corn_eval_compare";
  std::filesystem::remove_all(out);
  std::filesystem::create_directories(out);
  const std::string cmd = "cd " + std::string(CORNFUSION_SOURCE_DIR) + " && " + std::string(CORNFUSION_BINARY_DIR) +
                          "/bin/corn eval --compare launch_yaml/experiments/fusion_inverse_error.yaml "
                          "launch_yaml/experiments/fusion_noise_model.yaml --frames 3 --out " +
                          out.string() + " > " + out.string() + "/log 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd << "\n" << read(out / "log");
  const std::string log = read(out / "log");
  EXPECT_NE(log.find("| key | fusion_inverse_error | fusion_noise_model |"), std::string::npos) << log;
  EXPECT_NE(log.find("| range_err_cm.fused.beyond_30cm |"), std::string::npos) << log;
  EXPECT_NE(log.find("| frames_evaluated |"), std::string::npos) << log;
  EXPECT_EQ(log.find("| paper."), std::string::npos) << log;
  for (const char* run : {"fusion_inverse_error", "fusion_noise_model"}) {
    EXPECT_TRUE(std::filesystem::exists(out / run / "summary.json")) << run;
  }
  std::filesystem::remove_all(out);
}

// Every shipped top-level launch file loads and validates against the built components (classes, parameters,
// includes), so a stage rename or a parameter change cannot leave a launch file behind unnoticed.
TEST(ShippedLaunchFiles, AllLoad) {
  cornfusion::runtime::load_component_libraries({std::string(CORNFUSION_BINARY_DIR) + "/lib/components"});
  const std::filesystem::path root = std::string(CORNFUSION_SOURCE_DIR) + "/launch_yaml";
  int files = 0;
  for (const auto& dir : {root, root / "scenarios", root / "eval", root / "experiments"}) {
    if (!std::filesystem::is_directory(dir)) continue;
    for (const auto& e : std::filesystem::directory_iterator(dir)) {
      if (e.path().extension() != ".yaml") continue;
      SCOPED_TRACE(e.path().string());
      EXPECT_NO_THROW(cornfusion::runtime::load_launch_file(e.path().string(), {},
                                                            cornfusion::runtime::ComponentRegistry::instance()));
      ++files;
    }
  }
  EXPECT_GE(files, 11);  // demo, 6 scenarios, 4 evaluations at least
}

}  // namespace
