// `corn stalks` (corn-stalks, components/stalks/tools/corn_stalks.cpp), run as a program: the labelled
// maize plant scan (../shared/data/maize_plant_polycam, label 1 = stem; skipped when absent), a
// synthetic multi-plant field written here (sparse tilted stalks split by leaves, at known positions),
// the output formats, the flags, and every bad-input exit (2, message on stderr).
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "cornfusion/stalks/cloud_file.hpp"
#include "synthetic_stalks.hpp"

namespace st = cornfusion::stalks;
namespace sy = cornfusion::stalks::testing;
namespace fs = std::filesystem;
using Eigen::Vector2d;
using Eigen::Vector3d;

namespace {

const fs::path kMaize = fs::path(MAIZE_PLANT_DIR) / "28.2.23_10_edited_no_rgb_labeled.txt";

class TempDir {
 public:
  TempDir() {
    std::string pattern = (fs::temp_directory_path() / "cornfusion_stalks_tool_XXXXXX").string();
    if (mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    path_ = pattern;
  }
  ~TempDir() {
    if (!::testing::Test::HasFailure()) {
      std::error_code ec;
      fs::remove_all(path_, ec);
    }
  }
  fs::path operator/(const std::string& name) const { return path_ / name; }

 private:
  fs::path path_;
};

struct ToolRun {
  int rc = -1;
  std::string out, err;
};

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string quote(const std::string& s) { return "'" + s + "'"; }

ToolRun corn_stalks(const std::vector<std::string>& args, const TempDir& dir) {
  std::string cmd = quote(CORN_STALKS_EXE);
  for (const auto& a : args) cmd += " " + quote(a);
  const fs::path out = dir / "stdout.txt", err = dir / "stderr.txt";
  cmd += " > " + quote(out.string()) + " 2> " + quote(err.string());
  const int status = std::system(cmd.c_str());
  ToolRun r;
  r.rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = read_text(out);
  r.err = read_text(err);
  return r;
}

struct Row {
  int id = 0;
  Vector3d centre = Vector3d::Zero();
  std::size_t points = 0;
  double diameter = 0.0;
};

/// Parses the CSV output; fails on a missing or wrong header.
std::vector<Row> parse_csv(const std::string& out) {
  std::istringstream s(out);
  std::string line;
  std::vector<Row> rows;
  if (!std::getline(s, line) || line != "id,x,y,z,points,diameter_m") {
    ADD_FAILURE() << "no CSV header: " << out;
    return rows;
  }
  while (std::getline(s, line)) {
    Row r;
    char c = 0;
    std::istringstream l(line);
    l >> r.id >> c >> r.centre.x() >> c >> r.centre.y() >> c >> r.centre.z() >> c >> r.points >> c >> r.diameter;
    if (!l && !l.eof()) ADD_FAILURE() << "bad line: " << line;
    rows.push_back(r);
  }
  return rows;
}

/// The synthetic field: two rows 0.6 m apart (y = +-0.3), 5 plants a row 0.3 m apart with 4 cm
/// jitter, stalks leaning up to 8 deg, one or two leaf bands hiding 5-8 cm of each; sparse: 300
/// points on 0.6 m of stalk (~1 cm apart, a phone / terrestrial scan rather than a depth camera),
/// 3 mm noise; 150 clutter points (label 2) scattered through the volume.
struct Field {
  std::vector<sy::StalkSpec> plants;
  st::LabelledCloud cloud;
};

Field make_field(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> jitter(-0.04, 0.04), lean(0.0, 8.0 * M_PI / 180.0), azimuth(0.0, 2.0 * M_PI),
      band(0.1, 0.45), width(0.05, 0.08), diameter(0.02, 0.03);
  Field f;
  for (double row_y : {0.3, -0.3}) {
    for (int k = 0; k < 5; ++k) {
      sy::StalkSpec s;
      s.base_m = Vector2d(0.6 + 0.3 * k + jitter(rng), row_y + 0.5 * jitter(rng));
      s.tilt_rad = lean(rng);
      s.tilt_azimuth_rad = azimuth(rng);
      s.diameter_m = diameter(rng);
      s.z_max_m = 0.6;
      for (int b = 0; b <= k % 2; ++b) {
        const double lo = band(rng);
        s.hidden_z_m.emplace_back(lo, lo + width(rng));
      }
      const Vector3d viewer(s.base_m.x() - 0.6, 0.0, 0.4);  // the robot in the inter-row
      for (const Vector3d& p : sy::sample_stalk(s, viewer, 300, 0.003, rng)) {
        f.cloud.points.push_back(p);
        f.cloud.labels.push_back(1);
      }
      f.plants.push_back(s);
    }
  }
  std::uniform_real_distribution<double> ux(0.4, 2.0), uy(-0.6, 0.6), uz(0.0, 0.8);
  for (int k = 0; k < 150; ++k) {
    f.cloud.points.emplace_back(ux(rng), uy(rng), uz(rng));
    f.cloud.labels.push_back(2);
  }
  return f;
}

/// Tolerance of a centre against the true axis at the centre's height: the one-sided view puts the
/// centroid 2 r / pi (<= 1 cm) towards the viewer; noise and sparse sampling add < 1 cm.
constexpr double kFieldToleranceM = 0.03;

void expect_every_plant_once(const Field& f, const std::vector<Row>& rows) {
  ASSERT_EQ(rows.size(), f.plants.size());
  std::vector<int> hits(f.plants.size(), 0);
  double worst = 0.0;
  for (const Row& r : rows) {
    std::size_t best = 0;
    double best_d = 1e9;
    for (std::size_t k = 0; k < f.plants.size(); ++k) {
      const double d = (sy::axis_at(f.plants[k], r.centre.z()).head<2>() - r.centre.head<2>()).norm();
      if (d < best_d) {
        best_d = d;
        best = k;
      }
    }
    EXPECT_LT(best_d, kFieldToleranceM) << "stalk " << r.id << " at " << r.centre.transpose();
    ++hits[best];
    worst = std::max(worst, best_d);
  }
  std::cout << "  " << rows.size() << " stalks for " << f.plants.size() << " plants, largest centre error "
            << worst * 100.0 << " cm\n";
  for (std::size_t k = 0; k < hits.size(); ++k) EXPECT_EQ(hits[k], 1) << "plant " << k;
}

void write_ply_binary(const fs::path& path, const st::LabelledCloud& c) {
  std::ofstream out(path, std::ios::binary);
  out << "ply\nformat binary_little_endian 1.0\nelement vertex " << c.points.size()
      << "\nproperty float x\nproperty float y\nproperty float z\nproperty uchar label\nend_header\n";
  for (std::size_t i = 0; i < c.points.size(); ++i) {
    for (int d = 0; d < 3; ++d) {
      const auto v = static_cast<float>(c.points[i][d]);
      out.write(reinterpret_cast<const char*>(&v), sizeof v);
    }
    const auto l = static_cast<unsigned char>(c.labels[i]);
    out.write(reinterpret_cast<const char*>(&l), 1);
  }
}

}  // namespace

TEST(CornStalks, MaizePlantStemIsOneStalk) {
  if (!fs::exists(kMaize)) GTEST_SKIP() << kMaize << " is absent (../shared/data/maize_plant_polycam)";
  TempDir dir;
  const ToolRun r = corn_stalks({kMaize.string(), "--label", "1"}, dir);
  ASSERT_EQ(r.rc, 0) << r.err;
  const std::vector<Row> rows = parse_csv(r.out);
  ASSERT_EQ(rows.size(), 1u) << r.out;
  EXPECT_EQ(rows[0].points, 2875u);  // all stem points: none is noise
  // Inside the stem's extent (README: narrow in x / y): x 0.042-0.082, y 0.095-0.173, z -0.11-0.13.
  EXPECT_GT(rows[0].centre.x(), 0.042);
  EXPECT_LT(rows[0].centre.x(), 0.082);
  EXPECT_GT(rows[0].centre.y(), 0.095);
  EXPECT_LT(rows[0].centre.y(), 0.173);
  EXPECT_GT(rows[0].diameter, 0.01);
  EXPECT_LT(rows[0].diameter, 0.05);
  std::cout << r.err << r.out;
}

TEST(CornStalks, MaizePlantWithoutLabelIsOnePlant) {
  // Every organ: the plant is one connected cloud, so one "stalk" whose centre is the whole plant's
  // ground-plane centroid; its diameter is the leaves' spread, not a stalk's.
  if (!fs::exists(kMaize)) GTEST_SKIP() << kMaize << " is absent (../shared/data/maize_plant_polycam)";
  TempDir dir;
  const ToolRun r = corn_stalks({kMaize.string()}, dir);
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_EQ(parse_csv(r.out).size(), 1u) << r.out;
}

TEST(CornStalks, UpAxisFlagProjectsAlongIt) {
  // The stem with its axes permuted (file x y z = plant y z x, up = file y) gives the same centre.
  if (!fs::exists(kMaize)) GTEST_SKIP() << kMaize << " is absent (../shared/data/maize_plant_polycam)";
  TempDir dir;
  st::LabelledCloud c = st::read_cloud_file(kMaize.string());
  for (Vector3d& p : c.points) p = Vector3d(p.y(), p.z(), p.x());
  const fs::path permuted = dir / "permuted.txt";
  st::write_text_cloud(permuted.string(), c);
  const ToolRun a = corn_stalks({kMaize.string(), "--label", "1"}, dir);
  const ToolRun b = corn_stalks({permuted.string(), "--label", "1", "--up", "y"}, dir);
  ASSERT_EQ(b.rc, 0) << b.err;
  const auto ra = parse_csv(a.out), rb = parse_csv(b.out);
  ASSERT_EQ(ra.size(), 1u);
  ASSERT_EQ(rb.size(), 1u);
  EXPECT_NEAR(rb[0].centre.x(), ra[0].centre.y(), 2e-6);
  EXPECT_NEAR(rb[0].centre.y(), ra[0].centre.z(), 2e-6);
  EXPECT_NEAR(rb[0].centre.z(), ra[0].centre.x(), 2e-6);
  EXPECT_EQ(rb[0].points, ra[0].points);
}

TEST(CornStalks, SparseSyntheticFieldGivesOneStalkPerPlant) {
  for (unsigned seed : {31u, 32u, 33u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    TempDir dir;
    const Field f = make_field(seed);
    st::LabelledCloud no_labels{f.cloud.points, {}, ""};
    const fs::path file = dir / "field.txt";
    st::write_text_cloud(file.string(), no_labels);
    const ToolRun r = corn_stalks({file.string()}, dir);
    ASSERT_EQ(r.rc, 0) << r.err;
    EXPECT_NE(r.err.find("k-distance"), std::string::npos) << "the chosen eps is not reported: " << r.err;
    std::cout << r.err;
    expect_every_plant_once(f, parse_csv(r.out));
    if (::testing::Test::HasFailure()) std::cout << r.out;
  }
}

TEST(CornStalks, SyntheticFieldAsBinaryPlyWithLabelAndJson) {
  TempDir dir;
  const Field f = make_field(34);
  const fs::path file = dir / "field.ply";
  write_ply_binary(file, f.cloud);
  const ToolRun csv = corn_stalks({file.string(), "--label", "1"}, dir);
  ASSERT_EQ(csv.rc, 0) << csv.err;
  expect_every_plant_once(f, parse_csv(csv.out));
  const ToolRun json = corn_stalks({file.string(), "--label=1", "--format", "json"}, dir);
  ASSERT_EQ(json.rc, 0) << json.err;
  EXPECT_EQ(json.out.rfind("{\"file\": ", 0), 0u) << json.out;
  std::size_t n = 0;
  for (std::size_t pos = json.out.find("\"id\": "); pos != std::string::npos; pos = json.out.find("\"id\": ", pos + 1)) ++n;
  EXPECT_EQ(n, f.plants.size()) << json.out;
  // Valid JSON for an independent parser (python's json module).
  const fs::path saved = dir / "out.json";
  std::ofstream(saved) << json.out;
  const std::string check = "/usr/bin/python3 -c \"import json, sys; d = json.load(open(sys.argv[1])); "
                            "sys.exit(0 if len(d['stalks']) == int(sys.argv[2]) else 1)\" '" +
                            saved.string() + "' " + std::to_string(f.plants.size());
  EXPECT_EQ(std::system(check.c_str()), 0) << check;
}

TEST(CornStalks, EpsAndMinPointsOverrideTheDefaults) {
  TempDir dir;
  const Field f = make_field(35);
  const fs::path file = dir / "field.txt";
  st::write_text_cloud(file.string(), f.cloud);
  const ToolRun r = corn_stalks({file.string(), "--label", "1", "--eps", "0.03", "--min-points", "10", "--format", "json"}, dir);
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_EQ(r.err.find("k-distance"), std::string::npos) << r.err;
  EXPECT_NE(r.out.find("\"eps_m\": 0.030000, \"min_points\": 10"), std::string::npos) << r.out;
  // The paper's depth-camera eps on these sparse points: most stalk points are noise, plants are lost.
  const ToolRun paper = corn_stalks({file.string(), "--label", "1", "--eps", "0.01"}, dir);
  ASSERT_EQ(paper.rc, 0) << paper.err;
  EXPECT_LT(parse_csv(paper.out).size(), f.plants.size());
}

TEST(CornStalks, BadInputExitsTwoWithAMessage) {
  TempDir dir;
  const fs::path garbage = dir / "garbage.pcd", nolabels = dir / "nolabels.txt", labelled = dir / "labelled.txt",
                 nan_only = dir / "nan.txt";
  std::ofstream(garbage) << "VERSION 0.7\nFIELDS x y\nDATA ascii\n";
  std::ofstream(nolabels) << "0 0 0\n1 1 1\n";
  std::ofstream(labelled) << "0 0 0 1\n1 1 1 3\n";
  std::ofstream(nan_only) << "nan 0 0\n";
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{(dir / "missing.ply").string()}, "no such file"},
      {{garbage.string()}, "PCD header"},
      {{nolabels.string(), "--label", "1"}, "has no labels"},
      {{labelled.string(), "--label", "2"}, "no points with label 2 (labels present: 1, 3)"},
      {{nan_only.string()}, "no (finite) points"},
      {{}, "no FILE"},
      {{labelled.string(), "--up", "w"}, "--up"},
      {{labelled.string(), "--format", "xml"}, "--format"},
      {{labelled.string(), "--eps", "-1"}, "--eps"},
      {{labelled.string(), "--min-points", "0"}, "--min-points"},
      {{labelled.string(), "--bogus"}, "unknown option"},
      {{labelled.string(), labelled.string()}, "one FILE only"},
  };
  for (const auto& [args, message] : cases) {
    const ToolRun r = corn_stalks(args, dir);
    EXPECT_EQ(r.rc, 2) << (args.empty() ? "(no args)" : args.back()) << ": " << r.err;
    EXPECT_NE(r.err.find(message), std::string::npos) << "stderr lacks '" << message << "': " << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
  }
}
