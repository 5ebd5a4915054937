// corn-stalks (run as `corn stalks ...`): FILL-DBSCAN (cornfusion/stalks/fill_dbscan.hpp) on a point
// cloud file, one line per stalk found. The same library code the pipeline runs; the file is one
// "mask" (every point a stalk candidate), so --label picks the stalk points of a labelled scan.
// Exit codes: 0 stalks listed (possibly none), 1 failure at run time, 2 usage or input error (missing
// file, unreadable or malformed format, no points, no points with the label).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "cornfusion/stalks/cloud_file.hpp"
#include "cornfusion/stalks/error.hpp"
#include "cornfusion/stalks/fill_dbscan.hpp"

namespace st = cornfusion::stalks;

namespace {

constexpr int kExitOk = 0, kExitFailure = 1, kExitUsage = 2;

/// The k-distance rule: this quantile of the min_points-th neighbour distances (suggest_eps_m()).
constexpr double kEpsQuantile = 0.9;

constexpr const char* kUsage =
    "usage: corn stalks FILE [--label N] [--up x|y|z|-x|-y|-z] [--format csv|json] [--eps M] [--min-points N]\n"
    "  FILL-DBSCAN (paper 2.4) on a point cloud: one stalk per plant, one output line per stalk:\n"
    "  id, x y z of its centre (the centroid of its points) [file units,\n"
    "  metres assumed], number of points, diameter estimate.\n"
    "  FILE: PCD (ascii, binary), PLY (ascii, binary_little_endian, binary_big_endian) or text\n"
    "        (x y z [label] per line).\n"
    "  --label N       keep only the points labelled N (e.g. the stem label of an organ-labelled scan)\n"
    "  --up AXIS       the file's up axis (default z): stalk points are projected along it\n"
    "  --format F      csv (default, with a header line) or json\n"
    "  --eps M         DBSCAN radius [m] of both steps (default: the paper's 0.01 m, or larger when the\n"
    "                  data is sparser: the k-distance rule, reported on stderr)\n"
    "  --min-points N  DBSCAN core size, the point itself included (default 20, the paper's)\n";

class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Options {
  std::string file;
  bool has_label = false;
  long long label = 0;
  Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  std::string format = "csv";
  double eps_m = 0.0;  ///< 0: from the data
  int min_points = 20;
};

double number(const std::string& flag, const std::string& v) {
  char* end = nullptr;
  const double x = std::strtod(v.c_str(), &end);
  if (end == v.c_str() || *end != '\0' || !std::isfinite(x)) throw UsageError(flag + ": '" + v + "' is not a number");
  return x;
}

long long integer(const std::string& flag, const std::string& v, long long lo, long long hi) {
  char* end = nullptr;
  const long long x = std::strtoll(v.c_str(), &end, 10);
  if (end == v.c_str() || *end != '\0' || x < lo || x > hi) {
    throw UsageError(flag + ": '" + v + "' is not an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  }
  return x;
}

Options parse(const std::vector<std::string>& words) {
  Options o;
  for (std::size_t i = 0; i < words.size(); ++i) {
    std::string w = words[i], value;
    bool has_value = false;
    if (w.rfind("--", 0) == 0 && w.find('=') != std::string::npos) {
      value = w.substr(w.find('=') + 1);
      w = w.substr(0, w.find('='));
      has_value = true;
    }
    auto take = [&]() -> std::string {
      if (has_value) return value;
      if (i + 1 >= words.size()) throw UsageError(w + " needs a value");
      return words[++i];
    };
    if (w == "--label") {
      o.has_label = true;
      o.label = integer(w, take(), -(1LL << 53), 1LL << 53);
    } else if (w == "--up") {
      const std::string a = take();
      const std::map<std::string, Eigen::Vector3d> axes = {
          {"x", Eigen::Vector3d::UnitX()},  {"y", Eigen::Vector3d::UnitY()},  {"z", Eigen::Vector3d::UnitZ()},
          {"-x", -Eigen::Vector3d::UnitX()}, {"-y", -Eigen::Vector3d::UnitY()}, {"-z", -Eigen::Vector3d::UnitZ()}};
      const auto it = axes.find(a);
      if (it == axes.end()) throw UsageError("--up: '" + a + "' is none of x, y, z, -x, -y, -z");
      o.up = it->second;
    } else if (w == "--format") {
      o.format = take();
      if (o.format != "csv" && o.format != "json") throw UsageError("--format: '" + o.format + "' is neither csv nor json");
    } else if (w == "--eps") {
      o.eps_m = number(w, take());
      if (!(o.eps_m > 0.0)) throw UsageError("--eps: must be > 0");
    } else if (w == "--min-points") {
      o.min_points = static_cast<int>(integer(w, take(), 1, 1000000));
    } else if (w == "-h" || w == "--help") {
      throw UsageError("");
    } else if (w.size() > 1 && w[0] == '-' && !std::isdigit(static_cast<unsigned char>(w[1]))) {
      throw UsageError("unknown option '" + w + "'");
    } else if (o.file.empty()) {
      o.file = w;
    } else {
      throw UsageError("one FILE only, got '" + o.file + "' and '" + w + "'");
    }
  }
  if (o.file.empty()) throw UsageError("no FILE");
  return o;
}

std::string labels_present(const std::vector<std::int64_t>& labels) {
  const std::set<std::int64_t> s(labels.begin(), labels.end());
  std::string out;
  std::size_t n = 0;
  for (std::int64_t l : s) {
    if (n++ == 12) {
      out += ", ...";
      break;
    }
    out += (out.empty() ? "" : ", ") + std::to_string(l);
  }
  return out;
}

/// `s` as a JSON string literal.
std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned>(static_cast<unsigned char>(c)));
      out += buf;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

std::string fmt(double v, int digits) {
  if (!std::isfinite(v)) return "nan";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

int run(const Options& o) {
  st::LabelledCloud cloud;
  try {
    cloud = st::read_cloud_file(o.file);
  } catch (const st::StalksError& e) {
    std::cerr << "corn stalks: " << e.what() << "\n";
    return kExitUsage;
  }
  std::vector<Eigen::Vector3d> points;
  if (o.has_label) {
    if (cloud.labels.empty()) {
      std::cerr << "corn stalks: " << o.file << ": --label " << o.label << " given, but the file has no labels ("
                << cloud.format << ")\n";
      return kExitUsage;
    }
    for (std::size_t i = 0; i < cloud.points.size(); ++i) {
      if (cloud.labels[i] == o.label) points.push_back(cloud.points[i]);
    }
    if (points.empty()) {
      std::cerr << "corn stalks: " << o.file << ": no points with label " << o.label << " (labels present: "
                << labels_present(cloud.labels) << ")\n";
      return kExitUsage;
    }
  } else {
    points = std::move(cloud.points);
  }
  const std::size_t finite = static_cast<std::size_t>(
      std::count_if(points.begin(), points.end(), [](const Eigen::Vector3d& p) { return p.allFinite(); }));
  if (finite == 0) {
    std::cerr << "corn stalks: " << o.file << ": no (finite) points\n";
    return kExitUsage;
  }

  st::FillDbscanParams params;
  double eps_m = o.eps_m;
  if (eps_m == 0.0) {
    const double suggested = st::suggest_eps_m(points, o.min_points, kEpsQuantile);
    eps_m = std::max(params.plane_eps_m, suggested);
    std::cerr << "corn stalks: eps " << fmt(eps_m, 4) << " m from the data (k-distance rule: "
              << static_cast<int>(kEpsQuantile * 100) << "% of the points have " << o.min_points
              << " points, themselves included, within " << fmt(suggested, 4) << " m; never below the paper's "
              << fmt(params.plane_eps_m, 2) << " m); --eps M sets it\n";
  }
  params.plane_eps_m = params.segment_eps_m = eps_m;
  params.plane_min_points = params.segment_min_points = o.min_points;
  const st::FillDbscanResult r = st::fill_dbscan(points, {}, o.up, params);
  std::cerr << "corn stalks: " << o.file << " (" << cloud.format << "): " << points.size() << " points"
            << (o.has_label ? " with label " + std::to_string(o.label) : std::string()) << ", eps " << fmt(eps_m, 4)
            << " m, min points " << o.min_points << ": " << r.stalks.size() << " stalk" << (r.stalks.size() == 1 ? "" : "s")
            << " from " << r.num_segments << " segment" << (r.num_segments == 1 ? "" : "s") << "; "
            << r.num_segment_noise + r.num_plane_noise << " noise points, " << r.num_non_finite << " non-finite\n";

  if (o.format == "csv") {
    std::cout << "id,x,y,z,points,diameter_m\n";
    for (std::size_t i = 0; i < r.stalks.size(); ++i) {
      const st::Stalk& s = r.stalks[i];
      std::cout << i << ',' << fmt(s.centre_m.x(), 6) << ',' << fmt(s.centre_m.y(), 6) << ',' << fmt(s.centre_m.z(), 6)
                << ',' << s.num_points() << ',' << fmt(s.diameter_m, 6) << '\n';
    }
  } else {
    std::cout << "{\"file\": " << json_string(o.file) << ", \"eps_m\": " << fmt(eps_m, 6) << ", \"min_points\": " << o.min_points
              << ", \"stalks\": [";
    for (std::size_t i = 0; i < r.stalks.size(); ++i) {
      const st::Stalk& s = r.stalks[i];
      const std::string d = std::isfinite(s.diameter_m) ? fmt(s.diameter_m, 6) : "null";
      std::cout << (i ? ",\n  " : "\n  ") << "{\"id\": " << i << ", \"x\": " << fmt(s.centre_m.x(), 6)
                << ", \"y\": " << fmt(s.centre_m.y(), 6) << ", \"z\": " << fmt(s.centre_m.z(), 6)
                << ", \"points\": " << s.num_points() << ", \"diameter_m\": " << d << "}";
    }
    std::cout << (r.stalks.empty() ? "]}\n" : "\n]}\n");
  }
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  const std::vector<std::string> words(argv + 1, argv + argc);
  Options o;
  try {
    o = parse(words);
  } catch (const UsageError& e) {
    const std::string why = e.what();
    if (why.empty()) {
      std::cout << kUsage;
      return kExitOk;
    }
    std::cerr << "corn stalks: " << why << "\n" << kUsage;
    return kExitUsage;
  }
  try {
    return run(o);
  } catch (const std::exception& e) {
    std::cerr << "corn stalks: " << e.what() << "\n";
    return kExitFailure;
  }
}
