#include "cornfusion/calibration/calibration_files.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>

#include <yaml-cpp/yaml.h>

namespace cornfusion::calibration {

CalibrationError::CalibrationError(const std::string& file, int line, int column, const std::string& message)
    : std::runtime_error(file + (line > 0 ? ":" + std::to_string(line) + ":" + std::to_string(column) : "") + ": " +
                         message),
      file_(file),
      line_(line),
      column_(column) {}

namespace {

/// Reading one file: errors at a node's place.
class Reader {
 public:
  explicit Reader(std::string path) : path_(std::move(path)) {
    std::ifstream f(path_);
    if (!f) throw CalibrationError(path_, 0, 0, "cannot open the file");
    try {
      root_ = YAML::Load(f);
    } catch (const YAML::Exception& e) {
      throw CalibrationError(path_, e.mark.line + 1, e.mark.column + 1, "YAML: " + e.msg);
    }
    if (!root_.IsMap()) fail(root_, "expected a mapping of keys at the top level");
  }
  const YAML::Node& root() const { return root_; }

  [[noreturn]] void fail(const YAML::Node& at, const std::string& message) const {
    const YAML::Mark m = at.Mark();
    if (m.is_null()) throw CalibrationError(path_, 0, 0, message);
    throw CalibrationError(path_, m.line + 1, m.column + 1, message);
  }

  /// Unknown keys of a mapping are errors naming the allowed ones.
  void only_keys(const YAML::Node& map, const std::set<std::string>& allowed, const std::string& where) const {
    for (const auto& kv : map) {
      const std::string k = kv.first.as<std::string>();
      if (allowed.count(k) == 0) {
        std::string list;
        for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
        fail(kv.first, "unknown key '" + k + "' in " + where + " (known: " + list + ")");
      }
    }
  }
  YAML::Node need(const YAML::Node& map, const std::string& key, const std::string& where) const {
    const YAML::Node n = map[key];
    if (!n) fail(map, "missing key '" + key + "' in " + where);
    return n;
  }
  double number(const YAML::Node& n, const std::string& what) const {
    if (!n.IsScalar()) fail(n, what + " must be a number");
    double v = 0.0;
    try {
      v = n.as<double>();
    } catch (const YAML::Exception&) {
      fail(n, what + " must be a number, not '" + n.Scalar() + "'");
    }
    if (!std::isfinite(v)) fail(n, what + " must be finite");
    return v;
  }
  long integer(const YAML::Node& n, const std::string& what) const {
    const double v = number(n, what);
    if (v != std::floor(v)) fail(n, what + " must be an integer");
    return static_cast<long>(v);
  }
  std::string text(const YAML::Node& n, const std::string& what) const {
    if (!n.IsScalar()) fail(n, what + " must be a string");
    return n.Scalar();
  }
  std::vector<double> numbers(const YAML::Node& n, const std::string& what) const {
    if (!n.IsSequence()) fail(n, what + " must be a list of numbers");
    std::vector<double> v;
    for (std::size_t i = 0; i < n.size(); ++i) v.push_back(number(n[i], what + "[" + std::to_string(i) + "]"));
    return v;
  }
  /// A {rows, cols, data} matrix of the expected shape (cols_any: any number of columns, e.g. distortion).
  std::vector<double> matrix(const YAML::Node& map, const std::string& key, long rows, long cols, bool cols_any) const {
    const YAML::Node m = need(map, key, "the camera_info file");
    if (!m.IsMap()) fail(m, key + " must be a mapping with rows, cols and data");
    only_keys(m, {"rows", "cols", "data"}, key);
    const long r = integer(need(m, "rows", key), key + ".rows");
    const long c = integer(need(m, "cols", key), key + ".cols");
    const YAML::Node d = need(m, "data", key);
    const std::vector<double> data = numbers(d, key + ".data");
    if (r != rows || (!cols_any && c != cols)) {
      fail(m, key + " must be " + std::to_string(rows) + "x" + (cols_any ? std::string("n") : std::to_string(cols)) +
                  ", not " + std::to_string(r) + "x" + std::to_string(c));
    }
    if (static_cast<long>(data.size()) != r * c) {
      fail(d, key + ".data has " + std::to_string(data.size()) + " numbers, rows x cols = " + std::to_string(r * c));
    }
    return data;
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  YAML::Node root_;
};

bool is_rotation(const Eigen::Matrix3d& R) {
  return ((R * R.transpose()) - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() <= 1e-6 &&
         std::abs(R.determinant() - 1.0) <= 1e-6;
}

std::string num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string list(const double* v, std::size_t n) {
  std::string s = "[";
  for (std::size_t i = 0; i < n; ++i) s += (i ? ", " : "") + num(v[i]);
  return s + "]";
}

}  // namespace

CameraCalibration read_camera_info_yaml(const std::string& path) {
  const Reader r(path);
  const YAML::Node& y = r.root();
  r.only_keys(y, {"image_width", "image_height", "camera_name", "camera_matrix", "distortion_model",
                  "distortion_coefficients", "rectification_matrix", "projection_matrix"},
              "the camera_info file");
  CameraCalibration c;
  auto& in = c.intrinsics;
  const YAML::Node w = r.need(y, "image_width", "the camera_info file");
  const YAML::Node h = r.need(y, "image_height", "the camera_info file");
  const long width = r.integer(w, "image_width"), height = r.integer(h, "image_height");
  if (width < 1 || width > 100000) r.fail(w, "image_width must be in [1, 100000]");
  if (height < 1 || height > 100000) r.fail(h, "image_height must be in [1, 100000]");
  in.width = static_cast<uint32_t>(width);
  in.height = static_cast<uint32_t>(height);
  if (y["camera_name"]) c.camera_name = r.text(y["camera_name"], "camera_name");

  const std::vector<double> K = r.matrix(y, "camera_matrix", 3, 3, false);
  const YAML::Node kd = y["camera_matrix"]["data"];
  if (!(K[0] > 0.0)) r.fail(kd, "camera_matrix fx (data[0]) must be > 0, got " + num(K[0]));
  if (!(K[4] > 0.0)) r.fail(kd, "camera_matrix fy (data[4]) must be > 0, got " + num(K[4]));
  if (K[3] != 0.0 || K[6] != 0.0 || K[7] != 0.0 || K[8] != 1.0)
    r.fail(kd, "camera_matrix must be [fx, s, cx, 0, fy, cy, 0, 0, 1]");
  in.fx_px = K[0];
  in.skew = K[1];
  in.cx_px = K[2];
  in.fy_px = K[4];
  in.cy_px = K[5];
  if (in.cx_px < 0.0 || in.cx_px > width || in.cy_px < 0.0 || in.cy_px > height)
    r.fail(kd, "the principal point (" + num(in.cx_px) + ", " + num(in.cy_px) + ") is outside the " +
                   std::to_string(width) + "x" + std::to_string(height) + " image");

  const YAML::Node dm = r.need(y, "distortion_model", "the camera_info file");
  in.distortion_model = r.text(dm, "distortion_model");
  std::size_t expected = 0;
  if (in.distortion_model == "plumb_bob") {
    expected = 5;
  } else if (in.distortion_model == "rational_polynomial") {
    expected = 8;
  } else if (in.distortion_model == "equidistant") {
    expected = 4;
  } else if (in.distortion_model != "none" && !in.distortion_model.empty()) {
    r.fail(dm, "distortion_model '" + in.distortion_model + "' (plumb_bob, rational_polynomial, equidistant, none)");
  }
  in.distortion = r.matrix(y, "distortion_coefficients", 1, 0, true);
  if (in.distortion.size() != expected) {
    r.fail(y["distortion_coefficients"], in.distortion_model + " takes " + std::to_string(expected) +
                                             " distortion coefficients, not " + std::to_string(in.distortion.size()));
  }

  const std::vector<double> R = r.matrix(y, "rectification_matrix", 3, 3, false);
  c.rectification = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(R.data());
  if (!is_rotation(c.rectification))
    r.fail(y["rectification_matrix"]["data"], "rectification_matrix is not a rotation (orthonormal, det +1)");
  const std::vector<double> P = r.matrix(y, "projection_matrix", 3, 4, false);
  c.projection = Eigen::Map<const Eigen::Matrix<double, 3, 4, Eigen::RowMajor>>(P.data());
  if (!(P[0] > 0.0) || !(P[5] > 0.0))
    r.fail(y["projection_matrix"]["data"], "projection_matrix fx' (data[0]) and fy' (data[5]) must be > 0");
  return c;
}

std::string camera_info_yaml(const CameraCalibration& c) {
  const auto& in = c.intrinsics;
  const double K[9] = {in.fx_px, in.skew, in.cx_px, 0.0, in.fy_px, in.cy_px, 0.0, 0.0, 1.0};
  double R[9], P[12];
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) R[3 * i + j] = c.rectification(i, j);
    for (int j = 0; j < 4; ++j) P[4 * i + j] = c.projection(i, j);
  }
  std::ostringstream o;
  o << "image_width: " << in.width << "\nimage_height: " << in.height << "\ncamera_name: " << c.camera_name
    << "\ncamera_matrix:\n  rows: 3\n  cols: 3\n  data: " << list(K, 9)
    << "\ndistortion_model: " << (in.distortion_model.empty() ? "none" : in.distortion_model)
    << "\ndistortion_coefficients:\n  rows: 1\n  cols: " << in.distortion.size()
    << "\n  data: " << list(in.distortion.data(), in.distortion.size())
    << "\nrectification_matrix:\n  rows: 3\n  cols: 3\n  data: " << list(R, 9)
    << "\nprojection_matrix:\n  rows: 3\n  cols: 4\n  data: " << list(P, 12) << "\n";
  return o.str();
}

std::vector<FrameTransform> read_extrinsics_yaml(const std::string& path) {
  const Reader r(path);
  r.only_keys(r.root(), {"transforms"}, "the extrinsics file");
  const YAML::Node list_node = r.need(r.root(), "transforms", "the extrinsics file");
  if (!list_node.IsSequence() || list_node.size() == 0) r.fail(list_node, "transforms must be a non-empty list");
  std::vector<FrameTransform> out;
  std::set<std::pair<std::string, std::string>> seen;
  for (std::size_t i = 0; i < list_node.size(); ++i) {
    const YAML::Node t = list_node[i];
    const std::string where = "transforms[" + std::to_string(i) + "]";
    if (!t.IsMap()) r.fail(t, where + " must be a mapping");
    r.only_keys(t, {"parent", "child", "translation", "rotation", "rotation_matrix"}, where);
    FrameTransform f;
    f.parent = r.text(r.need(t, "parent", where), where + ".parent");
    f.child = r.text(r.need(t, "child", where), where + ".child");
    if (f.parent.empty() || f.child.empty()) r.fail(t, where + ": empty frame name");
    if (f.parent == f.child) r.fail(t["child"], where + ": parent and child are both '" + f.parent + "'");
    if (!seen.insert({f.parent, f.child}).second)
      r.fail(t, where + ": " + f.parent + " -> " + f.child + " is given twice");
    const YAML::Node tn = r.need(t, "translation", where);
    const std::vector<double> xyz = r.numbers(tn, where + ".translation");
    if (xyz.size() != 3) r.fail(tn, where + ".translation must be 3 numbers [x, y, z] in metres");
    const bool has_q = static_cast<bool>(t["rotation"]), has_m = static_cast<bool>(t["rotation_matrix"]);
    if (has_q == has_m) r.fail(t, where + ": give exactly one of rotation (quaternion) and rotation_matrix");
    Eigen::Matrix3d R;
    if (has_q) {
      const YAML::Node qn = t["rotation"];
      const std::vector<double> q = r.numbers(qn, where + ".rotation");
      if (q.size() != 4) r.fail(qn, where + ".rotation must be a quaternion [x, y, z, w]");
      const double norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
      if (std::abs(norm - 1.0) > 1e-6)
        r.fail(qn, where + ".rotation is not a unit quaternion (norm " + num(norm) + "): not a rotation");
      R = Eigen::Quaterniond(q[3], q[0], q[1], q[2]).toRotationMatrix();
    } else {
      const YAML::Node mn = t["rotation_matrix"];
      const std::vector<double> m = r.numbers(mn, where + ".rotation_matrix");
      if (m.size() != 9) r.fail(mn, where + ".rotation_matrix must be 9 numbers (row-major)");
      R = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(m.data());
      if (!is_rotation(R)) r.fail(mn, where + ".rotation_matrix is not orthonormal with det +1: not a rotation");
    }
    f.T_parent_child.linear() = R;
    f.T_parent_child.translation() = Eigen::Vector3d(xyz[0], xyz[1], xyz[2]);
    out.push_back(std::move(f));
  }
  return out;
}

std::string extrinsics_yaml(const std::vector<FrameTransform>& transforms) {
  std::ostringstream o;
  o << "transforms:\n";
  for (const FrameTransform& f : transforms) {
    const Eigen::Quaterniond q(f.T_parent_child.rotation());
    const Eigen::Vector3d t = f.T_parent_child.translation();
    const double xyz[3] = {t.x(), t.y(), t.z()}, xyzw[4] = {q.x(), q.y(), q.z(), q.w()};
    o << "  - parent: " << f.parent << "\n    child: " << f.child << "\n    translation: " << list(xyz, 3)
      << "\n    rotation: " << list(xyzw, 4) << "\n";
  }
  return o.str();
}

}  // namespace cornfusion::calibration
