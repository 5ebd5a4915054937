// Launch-file loader: a file using every feature loads into the expected description; every kind
// of mistake is a LaunchError naming file, line, column and the key.
#include <gtest/gtest.h>

#include <cstdlib>
#include <ostream>
#include <string>
#include <variant>
#include <vector>

#include "cornfusion/runtime/component.hpp"
#include "cornfusion/runtime/launch.hpp"
#include "cornfusion/runtime/parameters.hpp"
#include "cornfusion/runtime/registry.hpp"

namespace cornfusion_test {

using cornfusion::runtime::Component;
using cornfusion::runtime::ComponentContext;
using cornfusion::runtime::ParamBinder;

struct ToySourceParams {
  double rate_hz = 10.0;
  int64_t seed = 1;
  bool enabled = true;
  std::string mode = "fast";
  std::vector<double> weights = {0.5, 0.5};
  std::vector<int64_t> rings;
  std::vector<std::string> frames = {"base_link"};
  std::string label;
  int count = 3;
  double min_m = 0.0;
  double max_m = 1.0;
  double fov_deg = 90.0;

  static void describe(ParamBinder<ToySourceParams>& p) {
    p.field("rate_hz", &ToySourceParams::rate_hz, "publish rate [Hz]").range(0.1, 100.0);
    p.field("seed", &ToySourceParams::seed, "random seed").min(0);
    p.field("enabled", &ToySourceParams::enabled, "publish at all");
    p.field("mode", &ToySourceParams::mode, "how to make data").choices({"fast", "exact"});
    p.field("weights", &ToySourceParams::weights, "mixing weights").range(0.0, 1.0);
    p.field("rings", &ToySourceParams::rings, "LiDAR rings to keep");
    p.field("frames", &ToySourceParams::frames, "frames to publish");
    p.field("label", &ToySourceParams::label, "free text");
    p.field("count", &ToySourceParams::count, "how many").min(1);
    p.field("min_m", &ToySourceParams::min_m, "lower end [m]");
    p.field("max_m", &ToySourceParams::max_m, "upper end [m]");
    p.field("fov_deg", &ToySourceParams::fov_deg, "field of view [deg]").greater_than(0.0).less_than(180.0);
    p.check("max_m", [](const ToySourceParams& v) -> std::string {
      return v.max_m >= v.min_m ? "" : "must be >= min_m (" + std::to_string(v.min_m) + "), got " + std::to_string(v.max_m);
    });
  }
};

class ToySource : public Component {
 public:
  using Params = ToySourceParams;
  explicit ToySource(const ComponentContext& context) : Component(context) {}
};

class ToySink : public Component {
 public:
  explicit ToySink(const ComponentContext& context) : Component(context) {}
};

}  // namespace cornfusion_test

CORNFUSION_REGISTER_COMPONENT(cornfusion_test::ToySource)
CORNFUSION_REGISTER_COMPONENT(cornfusion_test::ToySink)

namespace {

using cornfusion::runtime::ComponentRegistry;
using cornfusion::runtime::DdsOptions;
using cornfusion::runtime::ExceptionPolicy;
using cornfusion::runtime::LaunchDescription;
using cornfusion::runtime::LaunchError;
using cornfusion::runtime::load_launch_file;
using cornfusion::runtime::ParamValue;
using cornfusion::runtime::Qos;

const std::string kDir = std::string(CORNFUSION_SOURCE_DIR) + "/test/runtime/launch/";

void prepare_environment() {
  setenv("CORNFUSION_TEST_ROBOT_NS", "/robot1", 1);
  unsetenv("CORNFUSION_TEST_SURELY_UNSET_VAR");
}

LaunchDescription load(const std::string& file, const std::vector<std::string>& overrides = {}) {
  prepare_environment();
  return load_launch_file(kDir + file, overrides, ComponentRegistry::instance());
}

const ParamValue* param(const cornfusion::runtime::ComponentOptions& o, const std::string& name) {
  for (const auto& [n, v] : o.parameters) {
    if (n == name) return &v;
  }
  return nullptr;
}

std::vector<std::string> param_names(const cornfusion::runtime::ComponentOptions& o) {
  std::vector<std::string> names;
  for (const auto& nv : o.parameters) names.push_back(nv.first);
  return names;
}

TEST(LaunchFile, LoadsEveryFeature) {
  const LaunchDescription d = load("full.yaml", {"rate:=12", "seed:=42"});
  EXPECT_EQ(d.file, kDir + "full.yaml");
  const std::map<std::string, std::string> args = {
      {"duration_s", "20"}, {"seed", "42"}, {"robot_ns", "/robot1"}, {"frame", "base_link"}, {"rate", "12"}};
  EXPECT_EQ(d.arguments, args);
  EXPECT_TRUE(d.strict_graph);
  ASSERT_EQ(d.processes.size(), 2u);  // its own, then the included file's

  const auto& perception = d.processes[0];
  EXPECT_EQ(perception.name, "perception");
  EXPECT_EQ(perception.container.process_name, "perception");
  EXPECT_EQ(perception.container.threads, 2u);
  EXPECT_TRUE(perception.container.use_sim_time);
  EXPECT_DOUBLE_EQ(perception.container.diagnostics_period_s, 0.5);
  EXPECT_TRUE(perception.respawn);
  EXPECT_DOUBLE_EQ(perception.respawn_delay_s, 2.5);
  EXPECT_EQ(perception.max_respawns, 3);

  for (const auto& p : d.processes) {
    const DdsOptions& dds = p.container.dds;
    EXPECT_TRUE(dds.enabled);
    EXPECT_EQ(dds.domain_id, 7u);
    EXPECT_EQ(dds.discovery, DdsOptions::Discovery::kPeers);
    EXPECT_EQ(dds.initial_peers, (std::vector<std::string>{"10.0.0.2", "10.0.0.3"}));
    EXPECT_EQ(dds.interfaces, (std::vector<std::string>{"10.0.0.1"}));
    EXPECT_EQ(dds.transport, DdsOptions::Transport::kUdp);
    EXPECT_EQ(dds.shm_segment_mb, 32u);
  }

  ASSERT_EQ(perception.components.size(), 2u);
  const auto& source = perception.components[0];
  EXPECT_EQ(source.class_name, "cornfusion_test::ToySource");
  EXPECT_EQ(source.file, kDir + "full.yaml");
  EXPECT_EQ(source.line, 30);
  EXPECT_EQ(source.column, 9);
  const auto& o = source.options;
  EXPECT_EQ(o.name, "source");
  EXPECT_EQ(o.ns, "/robot1");
  // Declaration order; file values, then inline ones over them; substituted text read by type.
  EXPECT_EQ(param_names(o), (std::vector<std::string>{"rate_hz", "seed", "mode", "weights", "rings", "frames", "count"}));
  EXPECT_EQ(*param(o, "rate_hz"), ParamValue(12.0));  // inline $(arg rate) = "12" over the file's 5; int for double
  EXPECT_EQ(*param(o, "seed"), ParamValue(int64_t{42}));
  EXPECT_EQ(*param(o, "mode"), ParamValue(std::string("exact")));
  EXPECT_EQ(*param(o, "weights"), ParamValue(std::vector<double>{0.25, 0.75}));
  EXPECT_EQ(*param(o, "rings"), ParamValue(std::vector<int64_t>{1, 16}));
  EXPECT_EQ(*param(o, "frames"), ParamValue(std::vector<std::string>{"base_link", "camera"}));
  EXPECT_EQ(*param(o, "count"), ParamValue(int64_t{4}));
  const std::map<std::string, std::string> remaps = {{"/robot1/out", "/fused/out"},
                                                     {"/camera/color/image_raw", "/camera/rect/image"}};
  EXPECT_EQ(o.remaps, remaps);

  ASSERT_EQ(o.qos_overrides.size(), 3u);
  Qos out = Qos::sensor_data();  // stored under the name after remapping
  out.depth = 2;
  out.deadline_s = 0.2;
  EXPECT_EQ(o.qos_overrides.at("/fused/out"), out);
  Qos points = Qos::latched();
  points.reliability = Qos::Reliability::kBestEffort;
  points.history = Qos::History::kKeepAll;
  points.durability = Qos::Durability::kVolatile;
  EXPECT_EQ(o.qos_overrides.at("/lidar/points"), points);
  EXPECT_EQ(o.qos_overrides.at("/robot1/status"), Qos::sensor_data());
  EXPECT_EQ(o.on_exception, ExceptionPolicy::kStopComponent);
  EXPECT_TRUE(o.reentrant);

  const auto& sink = perception.components[1].options;
  EXPECT_EQ(sink.name, "sink");
  EXPECT_EQ(sink.ns, "/");
  EXPECT_TRUE(sink.parameters.empty());
  EXPECT_EQ(sink.on_exception, ExceptionPolicy::kContinue);
  EXPECT_FALSE(sink.reentrant);

  const auto& sinks = d.processes[1];
  EXPECT_EQ(sinks.name, "sinks");
  EXPECT_EQ(sinks.container.threads, 1u);
  EXPECT_FALSE(sinks.respawn);
  ASSERT_EQ(sinks.components.size(), 1u);
  EXPECT_EQ(sinks.components[0].file, kDir + "common/sinks.yaml");
  const auto& included = sinks.components[0].options;
  EXPECT_EQ(included.ns, "/robot1/sinks");  // args: {sink_ns: $(arg robot_ns)}
  Qos in = Qos::reliable();
  in.depth = 3;  // args: {depth: "3"}: a string argument, read as the int depth
  EXPECT_EQ(included.qos_overrides.at("/robot1/sinks/in"), in);
}

TEST(LaunchFile, ArgumentDefaultsApplyWithoutOverrides) {
  const LaunchDescription d = load("minimal.yaml");
  EXPECT_EQ(d.arguments.at("seed"), "1");
  const auto& o = d.processes.at(0).components.at(0).options;
  EXPECT_EQ(*param(o, "seed"), ParamValue(int64_t{1}));
  EXPECT_FALSE(d.strict_graph);
  EXPECT_EQ(d.processes[0].container.dds.domain_id, DdsOptions{}.domain_id);  // no dds: section
}

TEST(LaunchFile, OverrideReplacesArgumentDefault) {
  const LaunchDescription d = load("minimal.yaml", {"seed:=5", "rings:=[7]"});
  EXPECT_EQ(d.arguments.at("seed"), "5");
  const auto& o = d.processes.at(0).components.at(0).options;
  EXPECT_EQ(*param(o, "seed"), ParamValue(int64_t{5}));
  EXPECT_EQ(*param(o, "rings"), ParamValue(std::vector<int64_t>{7}));
}

TEST(LaunchFile, SubstitutedTextIsReadByTheDeclaredType) {
  const LaunchDescription d = load("minimal.yaml");
  const auto& o = d.processes.at(0).components.at(0).options;
  EXPECT_EQ(*param(o, "rings"), ParamValue(std::vector<int64_t>{4, 5}));  // "[4, 5]" -> int list
  EXPECT_EQ(*param(o, "label"), ParamValue(std::string("007")));         // a string stays as written
}

TEST(LaunchFile, RelativeNamespaceIsMadeAbsolute) {
  EXPECT_EQ(load("minimal.yaml").processes.at(0).components.at(0).options.ns, "/robot2");
}

TEST(LaunchFile, IncludedDdsAppliesWhenTheTopFileHasNone) {
  const LaunchDescription d = load("include_dds.yaml");
  ASSERT_EQ(d.processes.size(), 2u);
  EXPECT_EQ(d.processes[0].name, "main");
  EXPECT_EQ(d.processes[1].name, "sinks");
  for (const auto& p : d.processes) EXPECT_EQ(p.container.dds.domain_id, 7u) << p.name;
  EXPECT_EQ(d.processes[1].components.at(0).options.ns, "/sinks");  // "$(arg sink_ns)/sinks" with sink_ns "/"
}

TEST(LaunchFile, ClassNameIsStoredAsRegistered) {
  EXPECT_EQ(load("include_dds.yaml").processes.at(0).components.at(0).class_name, "cornfusion_test::ToySink");
}

TEST(LaunchErrorFormat, WhatNamesFileLineColumn) {
  EXPECT_STREQ(LaunchError("a.yaml", 3, 7, "bad").what(), "a.yaml:3:7: bad");
  EXPECT_STREQ(LaunchError("a.yaml", 0, 0, "cannot read").what(), "a.yaml: cannot read");
  const LaunchError e("a.yaml", 3, 7, "bad");
  EXPECT_EQ(e.message(), "bad");
  EXPECT_EQ(e.file(), "a.yaml");
  EXPECT_EQ(e.line(), 3);
  EXPECT_EQ(e.column(), 7);
}

TEST(LaunchErrorFormat, MissingFileIsALaunchError) {
  try {
    load("no_such_file.yaml");
    FAIL() << "no LaunchError";
  } catch (const LaunchError& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_file.yaml"), std::string::npos) << e.what();
  }
}

/// One kind of mistake: the file, the overrides, where the error must point and what it must say.
struct ErrorCase {
  std::string name;
  std::string file;
  std::vector<std::string> overrides;
  std::string error_file;  ///< the file the error names (relative to the fixtures)
  int line;
  int column;
  std::vector<std::string> says;
};

// gtest shows a case by its name (not its bytes).
void PrintTo(const ErrorCase& c, std::ostream* os) { *os << c.name; }

class LaunchErrorTest : public ::testing::TestWithParam<ErrorCase> {};

TEST_P(LaunchErrorTest, NamesFileLineColumnAndKey) {
  const ErrorCase& c = GetParam();
  try {
    load(c.file, c.overrides);
    FAIL() << c.file << " loaded without a LaunchError";
  } catch (const LaunchError& e) {
    const std::string what = e.what();
    EXPECT_EQ(e.file(), kDir + c.error_file) << what;
    EXPECT_EQ(e.line(), c.line) << what;
    EXPECT_EQ(e.column(), c.column) << what;
    const std::string place = c.error_file + ":" + std::to_string(c.line) + ":" + std::to_string(c.column) + ": ";
    EXPECT_NE(what.find(place), std::string::npos) << "no '" << place << "' in: " << what;
    for (const std::string& s : c.says) EXPECT_NE(what.find(s), std::string::npos) << "no '" << s << "' in: " << what;
  }
}

const std::vector<ErrorCase> kErrorCases = {
    {"UnknownTopLevelKey", "err_unknown_top_key.yaml", {}, "err_unknown_top_key.yaml", 2, 1,
     {"unknown key 'proceses'", "allowed: arguments, include, dds, strict_graph, processes", "did you mean 'processes'"}},
    {"UnknownComponentKey", "err_unknown_component_key.yaml", {}, "err_unknown_component_key.yaml", 7, 9,
     {"unknown key 'remaps' in component", "allowed: class, name,", "did you mean 'remap'"}},
    {"UnknownClassListsAvailableClasses", "err_unknown_class.yaml", {}, "err_unknown_class.yaml", 5, 16,
     {"unknown component class 'cornfusion_test::ToySorce'", "available: ", "cornfusion_test::ToySink",
      "cornfusion_test::ToySource"}},
    {"MissingClass", "err_missing_class.yaml", {}, "err_missing_class.yaml", 5, 9,
     {"needs a 'class'", "cornfusion_test::ToySink"}},
    {"UnknownParameterListsDeclaredOnes", "err_unknown_parameter.yaml", {}, "err_unknown_parameter.yaml", 9, 11,
     {"unknown parameter 'rate' for cornfusion_test::ToySource", "did you mean 'rate_hz'", "declared parameters:",
      "rate_hz (double", "seed (int", "count (int"}},
    {"FractionForIntParameter", "err_wrong_type_parameter.yaml", {}, "err_wrong_type_parameter.yaml", 7, 40,
     {"parameter 'seed'", "expected int, got '1.5'", "declared: seed (int"}},
    {"WordForDoubleParameter", "err_string_for_double.yaml", {}, "err_string_for_double.yaml", 8, 20,
     {"parameter 'rate_hz'", "expected double, got 'fast'"}},
    {"QuotedNumberForIntParameter", "err_quoted_number.yaml", {}, "err_quoted_number.yaml", 8, 18,
     {"parameter 'count'", "expected int", "quoted"}},
    {"WrongListElement", "err_wrong_list_element.yaml", {}, "err_wrong_list_element.yaml", 8, 26,
     {"parameter 'weights'", "element 1", "expected double, got 'half'"}},
    {"ParameterOutOfRange", "err_out_of_range.yaml", {}, "err_out_of_range.yaml", 8, 20,
     {"parameter 'rate_hz' of cornfusion_test::ToySource: ", "declared: rate_hz"}},
    {"ParameterNotAChoice", "err_bad_choice.yaml", {}, "err_bad_choice.yaml", 8, 17,
     {"parameter 'mode' of cornfusion_test::ToySource: ", "slow"}},
    {"MissingRequiredArgument", "err_missing_argument.yaml", {}, "err_missing_argument.yaml", 4, 3,
     {"argument 'robot' is required", "robot:=VALUE"}},
    {"OverrideOfUndeclaredArgument", "minimal.yaml", {"sed:=2"}, "minimal.yaml", 2, 1,
     {"override 'sed:=2'", "declared: seed, rings, label", "did you mean 'seed'"}},
    {"MalformedOverride", "minimal.yaml", {"seed=2"}, "minimal.yaml", 2, 1, {"'seed=2' is not name:=value"}},
    {"UndefinedArgument", "err_undefined_arg.yaml", {}, "err_undefined_arg.yaml", 10, 17,
     {"$(arg sed)", "unknown argument 'sed'", "declared: seed"}},
    {"UnsetEnvironmentVariable", "err_env_unset.yaml", {}, "err_env_unset.yaml", 7, 20,
     {"environment variable 'CORNFUSION_TEST_SURELY_UNSET_VAR' is not set"}},
    {"YamlSyntax", "err_syntax.yaml", {}, "err_syntax.yaml", 7, 36, {"YAML syntax error"}},
    {"EmptyFile", "err_empty.yaml", {}, "err_empty.yaml", 1, 1, {"empty launch file"}},
    {"EmptyValueAtItsKey", "err_empty_value.yaml", {}, "err_empty_value.yaml", 4, 5,
     {"threads: expected an int, got no value"}},
    {"DuplicateComponentName", "err_duplicate_component.yaml", {}, "err_duplicate_component.yaml", 10, 15,
     {"duplicate component name '/sink'", "first declared at " + kDir + "err_duplicate_component.yaml:6:15"}},
    {"DuplicateProcessName", "err_duplicate_process.yaml", {}, "err_duplicate_process.yaml", 6, 11,
     {"duplicate process name 'a'", "err_duplicate_process.yaml:3:11"}},
    {"DuplicateYamlKey", "err_duplicate_key.yaml", {}, "err_duplicate_key.yaml", 4, 5,
     {"duplicate key 'name' in process", "first at line 3, column 5"}},
    {"IncludeCycle", "err_cycle_a.yaml", {}, "err_cycle_b.yaml", 3, 11,
     {"include cycle: " + kDir + "err_cycle_a.yaml -> " + kDir + "err_cycle_b.yaml -> " + kDir + "err_cycle_a.yaml",
      "included from " + kDir + "err_cycle_a.yaml:3:11"}},
    {"ErrorInIncludedFile", "err_include_parent.yaml", {}, "common/err_child.yaml", 4, 5,
     {"unknown key 'thread' in process", "did you mean 'threads'", "included from " + kDir + "err_include_parent.yaml:7:11"}},
    {"IncludeArgumentNotDeclared", "err_include_undeclared_arg.yaml", {}, "err_include_undeclared_arg.yaml", 4, 12,
     {"argument 'depht' is not declared by " + kDir + "common/sinks.yaml", "declared: sink_ns, depth",
      "did you mean 'depth'"}},
    {"IncludeArgumentMissing", "err_include_missing_arg.yaml", {}, "err_include_missing_arg.yaml", 3, 11,
     {"requires argument 'robot'"}},
    {"IncludedDdsDisagrees", "err_include_dds_conflict.yaml", {}, "common/sinks.yaml", 6, 3,
     {"dds.domain_id differs", "err_include_dds_conflict.yaml:2:1", "included from"}},
    {"CrossFieldCheckAtTheValue", "err_cross_field.yaml", {}, "err_cross_field.yaml", 9, 18,
     {"parameter 'max_m' of cornfusion_test::ToySource: must be >= min_m"}},
    {"CrossFieldCheckOnADefault", "err_cross_field_default.yaml", {}, "err_cross_field_default.yaml", 5, 9,
     {"parameter 'max_m' of cornfusion_test::ToySource: must be >= min_m", "with its default value"}},
    {"CrossFieldCheckInParameterFile", "err_cross_field_file.yaml", {}, "config/cross_field.yaml", 3, 8,
     {"parameter 'max_m'", "must be >= min_m", "read for " + kDir + "err_cross_field_file.yaml:7:27"}},
    {"ExclusiveBound", "err_exclusive_bound.yaml", {}, "err_exclusive_bound.yaml", 8, 20,
     {"parameter 'fov_deg'", "value 180 is outside (0, 180)"}},
    {"ErrorInParameterFile", "err_param_file.yaml", {}, "config/bad_params.yaml", 2, 7,
     {"parameter 'seed'", "expected int, got 'many'", "read for " + kDir + "err_param_file.yaml:7:27"}},
    {"BadQosProfile", "err_qos_profile.yaml", {}, "err_qos_profile.yaml", 8, 36,
     {"unknown QoS profile 'sensor'", "allowed: sensor_data, reliable, latched, default"}},
    {"BadDdsDiscovery", "err_dds_discovery.yaml", {}, "err_dds_discovery.yaml", 4, 14,
     {"dds.discovery: 'broadcast' is not one of localhost | multicast | peers | server"}},
    {"BadRemapTarget", "err_bad_remap.yaml", {}, "err_bad_remap.yaml", 7, 21, {"remap target: '/camera//image'"}},
};

INSTANTIATE_TEST_SUITE_P(Errors, LaunchErrorTest, ::testing::ValuesIn(kErrorCases),
                         [](const ::testing::TestParamInfo<ErrorCase>& param_info) { return param_info.param.name; });

}  // namespace
