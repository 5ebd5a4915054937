#include "cornfusion/sim/simulation.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "cornfusion/sim/mesh.hpp"
#include "cornfusion/sim/scene.hpp"
#include "sensor_detail.hpp"

namespace cornfusion::sim {
namespace {

using detail::kPi;
constexpr double kDegToRad = kPi / 180.0;

/// Independent, well-mixed seeds for the run's random streams from one seed.
uint64_t derive_seed(uint64_t seed, uint64_t stream) { return detail::splitmix64(seed + 0x9E3779B97F4A7C15ull * stream); }

// Streams of derive_seed(seed, .): 0 field, 1 wobble, 2 camera (then per frame), 3 LiDAR (then per sweep),
// 4 IMU, 5 light, 6 the LiDAR's laser biases.

/// Runs SimulationParams::describe() as a validator: the same declarations the runtime checks launch files
/// with, so a Simulation built in code is held to the same rules. Throws std::invalid_argument naming the key.
class Validator {
 public:
  explicit Validator(const SimulationParams& p) : p_(p) {}

  template <typename F>
  class Field {
   public:
    Field(const char* name, const F& v) : name_(name), v_(v) {}
    Field& range(double lo, double hi) { return bound(lo, false, true).bound(hi, false, false); }
    Field& min(double lo) { return bound(lo, false, true); }
    Field& max(double hi) { return bound(hi, false, false); }
    Field& greater_than(double lo) { return bound(lo, true, true); }
    Field& less_than(double hi) { return bound(hi, true, false); }
    Field& choices(const std::vector<std::string>& c) {
      if constexpr (std::is_same_v<F, std::string>) {
        if (std::find(c.begin(), c.end(), v_) == c.end()) fail("\"" + v_ + "\" is not one of the allowed values");
      }
      return *this;
    }

   private:
    Field& bound(double b, bool exclusive, bool lower) {
      auto one = [&](double x) {
        const bool ok = !std::isfinite(x) ? false
                        : lower           ? (exclusive ? x > b : x >= b)
                                          : (exclusive ? x < b : x <= b);
        if (!ok) {
          fail("value " + std::to_string(x) + " must be " + (lower ? (exclusive ? "> " : ">= ") : (exclusive ? "< " : "<= ")) +
               std::to_string(b));
        }
      };
      if constexpr (std::is_arithmetic_v<F> && !std::is_same_v<F, bool>) {
        one(static_cast<double>(v_));
      } else if constexpr (std::is_same_v<F, std::vector<double>> || std::is_same_v<F, std::vector<int64_t>>) {
        for (const auto& x : v_) one(static_cast<double>(x));
      }
      return *this;
    }
    [[noreturn]] void fail(const std::string& why) const {
      throw std::invalid_argument(std::string("SimulationParams.") + name_ + ": " + why);
    }
    const char* name_;
    const F& v_;
  };

  template <typename F>
  Field<F> field(const char* name, F SimulationParams::*member, const char* /*description*/) {
    return Field<F>(name, p_.*member);
  }
  template <typename Fn>
  void check(const char* key, Fn fn) {
    if (const std::string why = fn(p_); !why.empty()) {
      throw std::invalid_argument(std::string("SimulationParams.") + key + ": " + why);
    }
  }

 private:
  const SimulationParams& p_;
};

UniformRange range_of(const std::vector<double>& v) { return UniformRange{v.at(0), v.at(1)}; }

bool is_lab(const std::string& scenario) {
  return scenario == "lab_ranging_points" || scenario == "lab_leaf_curl" || scenario == "turntable";
}

FieldParams field_params(const SimulationParams& p) {
  FieldParams f;
  f.seed = derive_seed(static_cast<uint64_t>(p.seed), 0);
  f.layout = is_lab(p.scenario) ? FieldLayout::kSinglePlant : FieldLayout::kRows;
  f.numbering = p.scenario == "field_row" ? PlantNumbering::kAlongInterRow : PlantNumbering::kRowByRow;
  f.single_plant_y_m = p.single_plant_y_m;
  f.rows_per_side = p.rows_per_side;
  f.plants_per_row = p.plants_per_row;
  f.row_spacing_m = p.row_spacing_m;
  f.plant_spacing_m = p.plant_spacing_m;
  f.plant_jitter_along_m = p.plant_jitter_along_m;
  f.plant_jitter_across_m = p.plant_jitter_across_m;
  f.first_plant_x_m = p.first_plant_x_m;
  f.stalk_height_m = range_of(p.stalk_height_m);
  f.stalk_base_diameter_m = range_of(p.stalk_base_diameter_m);
  f.stalk_tilt_max_deg = p.stalk_tilt_max_deg;
  f.internode_length_m = range_of(p.internode_length_m);
  f.leaf_length_m = range_of(p.leaf_length_m);
  f.leaf_max_width_m = range_of(p.leaf_max_width_m);
  f.leaf_plane_azimuth_deg = range_of(p.leaf_plane_azimuth_deg);
  f.leaf_curl_deg = range_of(p.leaf_curl_deg);
  f.leaf_droop_deg = range_of(p.leaf_droop_deg);
  f.sheath_fraction = range_of(p.sheath_fraction);
  f.soil_unevenness_m = p.soil_unevenness_m;
  f.soil_ridge_height_m = p.soil_ridge_height_m;
  f.soil_clod_density_per_m2 = p.soil_clod_density_per_m2;
  f.soil_margin_m = p.soil_margin_m;
  return f;
}

RigParams rig_params(const SimulationParams& p, bool with_error) {
  auto v3 = [](const std::vector<double>& v) { return Eigen::Vector3d(v.at(0), v.at(1), v.at(2)); };
  RigParams r;
  r.lidar_xyz_base_m = v3(p.lidar_xyz_m);
  r.lidar_roll_deg = p.lidar_rpy_deg.at(0);
  r.lidar_pitch_deg = p.lidar_rpy_deg.at(1);
  r.lidar_yaw_deg = p.lidar_rpy_deg.at(2);
  r.camera_xyz_base_m = v3(p.camera_xyz_m);
  r.camera_roll_deg = p.camera_rpy_deg.at(0);
  r.camera_pitch_down_deg = p.camera_rpy_deg.at(1);
  r.camera_yaw_deg = p.camera_rpy_deg.at(2);
  r.imu_xyz_base_m = v3(p.imu_xyz_m);
  r.imu_roll_deg = p.imu_rpy_deg.at(0);
  r.imu_pitch_deg = p.imu_rpy_deg.at(1);
  r.imu_yaw_deg = p.imu_rpy_deg.at(2);
  if (with_error) {
    r.camera_xyz_base_m += v3(p.calib_error_xyz_m);
    r.camera_roll_deg += p.calib_error_rpy_deg.at(0);
    r.camera_pitch_down_deg += p.calib_error_rpy_deg.at(1);
    r.camera_yaw_deg += p.calib_error_rpy_deg.at(2);
  }
  return r;
}

/// The stops of the run (world x of base_link, in visit order).
std::vector<double> stops_of(const SimulationParams& p) {
  if (p.scenario == "field_row" && p.sites > 0) {
    std::vector<double> x;
    for (int k = 0; k < p.sites; ++k) x.push_back(p.first_site_x_m + k * p.site_spacing_m);
    return x;
  }
  if (p.scenario == "field_row" || p.scenario == "lab_ranging_points") return p.sites_x_m;
  return {};
}

bool standing(const std::string& scenario) { return scenario == "lab_leaf_curl" || scenario == "turntable"; }

int64_t to_ns(double s) { return static_cast<int64_t>(std::llround(s * 1e9)); }

int64_t event_ns(int64_t k, double rate_hz) {
  if (rate_hz <= 0.0) return Simulation::kNever;
  return static_cast<int64_t>(std::llround(static_cast<double>(k) * 1e9 / rate_hz));
}

/// The gripped leaf: its last `grip` fraction turned about the midrib by `rotation_rad` and moved by
/// `translation_m` along +z (the stalk), blended in with a smoothstep so the blade stays continuous.
Leaf grip_leaf(const Leaf& leaf, double grip, double rotation_rad, double translation_m) {
  Leaf out = leaf;
  const std::size_t n = leaf.centreline_world.size();
  std::vector<double> w(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const double u = static_cast<double>(i) / static_cast<double>(n - 1);
    const double x = std::clamp((u - (1.0 - grip)) / grip, 0.0, 1.0);
    w[i] = x * x * (3.0 - 2.0 * x);
    out.centreline_world[i] = leaf.centreline_world[i] + Eigen::Vector3d(0.0, 0.0, w[i] * translation_m);
  }
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t a = i == 0 ? 0 : i - 1;
    const std::size_t b = i + 1 == n ? i : i + 1;
    Eigen::Vector3d t = out.centreline_world[b] - out.centreline_world[a];
    t = t.norm() > 1e-12 ? Eigen::Vector3d(t.normalized()) : leaf.tangent_world[i];
    const Eigen::AngleAxisd twist(w[i] * rotation_rad, t);
    Eigen::Vector3d side = twist * leaf.side_world[i];
    side = (side - side.dot(t) * t).normalized();
    out.tangent_world[i] = t;
    out.side_world[i] = side;
    out.normal_world[i] = t.cross(side);
  }
  return out;
}

}  // namespace

void validate(const SimulationParams& p) {
  Validator v(p);
  SimulationParams::describe(v);
  if (p.scenario == "lab_leaf_curl" && p.curl_rotation_deg.empty()) {
    throw std::invalid_argument("SimulationParams.curl_rotation_deg: lab_leaf_curl needs at least one pose");
  }
  if (p.scenario == "lab_leaf_curl" && p.curl_leaf_nodes.empty()) {
    throw std::invalid_argument("SimulationParams.curl_leaf_nodes: lab_leaf_curl needs at least one leaf");
  }
}

Simulation::Simulation(const SimulationParams& params) : p_(params) {
  validate(p_);
  const auto seed = static_cast<uint64_t>(p_.seed);
  field_ = generate_field(field_params(p_));
  if (p_.scenario == "lab_leaf_curl") {
    const Plant& plant = field_.plants.at(0);
    for (int64_t node : p_.curl_leaf_nodes) {
      if (node < 0 || static_cast<std::size_t>(node) >= plant.leaves.size()) {
        throw std::invalid_argument("SimulationParams.curl_leaf_nodes: the plant has " + std::to_string(plant.leaves.size()) +
                                    " leaves, no node " + std::to_string(node));
      }
    }
  }
  instance_class_.assign(field_.max_instance_id + 1, kClassSoil);
  instance_plant_.assign(field_.max_instance_id + 1, 0);
  for (const Plant& plant : field_.plants) {
    instance_class_[plant.stalk.instance_id] = kClassStalk;
    instance_plant_[plant.stalk.instance_id] = plant.plant_id;
    for (const Leaf& leaf : plant.leaves) {
      instance_class_[leaf.instance_id] = kClassLeaf;
      instance_plant_[leaf.instance_id] = plant.plant_id;
    }
  }
  meshes_ = mesh_field(field_);
  EmbreeSceneOptions so;
  so.build_threads = 1;
  so.dynamic = standing(p_.scenario);  // objects move: rebuild only what changed
  // The camera's stand-ins (a level of detail): only its raster draws them, where they differ by < 0.5 px.
  scene_ = std::make_unique<EmbreeScene>(meshes_, so,
                                         p_.camera_stand_ins ? mesh_field_stand_ins(field_) : std::vector<std::vector<StandIn>>{});

  extrinsics_ = make_extrinsics(rig_params(p_, false));
  published_ = make_extrinsics(rig_params(p_, true));

  TrajectoryParams tp;
  tp.speed_mps = standing(p_.scenario) ? 0.0 : p_.speed_mps;
  tp.start_x_m = p_.start_x_m;
  tp.lateral_y_m = p_.lateral_y_m;
  tp.stop_x_m = stops_of(p_);
  tp.stop_dwell_s.assign(tp.stop_x_m.size(), p_.site_dwell_s);
  tp.roll_amplitude_deg = p_.wobble_roll_deg;
  tp.pitch_amplitude_deg = p_.wobble_pitch_deg;
  tp.yaw_amplitude_deg = p_.wobble_yaw_deg;
  tp.heave_amplitude_m = p_.wobble_heave_m;
  tp.seed = derive_seed(seed, 1);
  trajectory_ = std::make_unique<Trajectory>(tp);
  if (!p_.site_ids.empty()) {
    for (int64_t id : p_.site_ids) site_ids_.push_back(static_cast<uint32_t>(id));
  } else {
    for (std::size_t i = 0; i < tp.stop_x_m.size(); ++i) site_ids_.push_back(static_cast<uint32_t>(i + 1));
  }

  if (p_.camera_rate_hz > 0.0) {
    CameraParams cp;
    cp.width = p_.camera_width;
    cp.height = p_.camera_height;
    cp.hfov_deg = p_.camera_hfov_deg;
    cp.vfov_deg = p_.camera_vfov_deg;
    cp.depth.rms_k_per_m = p_.depth_rms_k_per_m;
    cp.depth.min_z_m = p_.depth_min_m;
    cp.depth.correlated_fraction = p_.depth_correlated_fraction;
    cp.depth.correlation_px = p_.depth_correlation_px;
    camera_ = std::make_unique<RgbdCamera>(cp);
  }
  if (p_.lidar_rate_hz > 0.0) {
    LidarParams lp;
    lp.rotation_rate_hz = p_.lidar_rate_hz;
    lp.horizontal_resolution_deg = p_.lidar_horizontal_resolution_deg;
    lp.vertical_fov_deg = p_.lidar_vertical_fov_deg;
    lp.near_accuracy_m = p_.lidar_near_accuracy_m;
    lp.far_accuracy_m = p_.lidar_far_accuracy_m;
    lp.ring_bias_fraction = p_.lidar_ring_bias_fraction;
    lp.ring_bias_seed = derive_seed(seed, 6);
    lidar_ = std::make_unique<SpinningLidar>(lp);
  }
  if (p_.imu_rate_hz > 0.0) {
    ImuParams ip;
    ip.rate_hz = p_.imu_rate_hz;
    ip.gyro_noise_density_radps_rthz = p_.gyro_noise_density_radps_rthz;
    imu_ = std::make_unique<ImuModel>(ip, extrinsics_.T_base_imu, derive_seed(seed, 4));
  }
  std::mt19937_64 light_rng(derive_seed(seed, 5));
  light_phase_rad_ = std::uniform_real_distribution<double>(0.0, 2.0 * kPi)(light_rng);
  cloud_phase_rad_ = std::uniform_real_distribution<double>(0.0, 2.0 * kPi)(light_rng);
}

Simulation::~Simulation() = default;

int64_t Simulation::camera_time_ns(int64_t k) const { return camera_ ? event_ns(k, p_.camera_rate_hz) : kNever; }
int64_t Simulation::imu_time_ns(int64_t k) const { return imu_ ? event_ns(k, p_.imu_rate_hz) : kNever; }
int64_t Simulation::lidar_start_ns(int64_t k) const { return lidar_ ? event_ns(k, p_.lidar_rate_hz) : kNever; }

int64_t Simulation::end_ns() const {
  int64_t end = kNever;
  const std::size_t stops = trajectory_->params().stop_x_m.size();
  if (stops > 0) {
    end = to_ns(trajectory_->stop_arrival_s(stops - 1) + p_.site_dwell_s);
  } else if (p_.scenario == "lab_leaf_curl") {
    end = to_ns(static_cast<double>(p_.curl_leaf_nodes.size() * p_.curl_rotation_deg.size()) * p_.pose_dwell_s);
  } else if (p_.scenario == "turntable") {
    end = to_ns(p_.turntable_steps * p_.pose_dwell_s);
  }
  if (p_.duration_s > 0.0) end = std::min(end, to_ns(p_.duration_s));
  return end;
}

ScenarioState Simulation::state_at(double t_s) const {
  ScenarioState s;
  const TrajectoryParams& tp = trajectory_->params();
  for (std::size_t i = 0; i < tp.stop_x_m.size(); ++i) {
    const double arrive = trajectory_->stop_arrival_s(i);
    if (t_s >= arrive && t_s < arrive + tp.stop_dwell_s[i]) s.site = site_ids_[i];
  }
  if (p_.scenario == "lab_leaf_curl") {
    const auto poses = static_cast<int64_t>(p_.curl_rotation_deg.size());
    const auto total = poses * static_cast<int64_t>(p_.curl_leaf_nodes.size());
    const int64_t idx = std::clamp<int64_t>(static_cast<int64_t>(std::floor(t_s / p_.pose_dwell_s)), 0, total - 1);
    s.group = static_cast<uint32_t>(idx / poses + 1);
    s.step = static_cast<uint32_t>(idx % poses + 1);
    s.site = s.group;
    s.curl_rotation_rad = p_.curl_rotation_deg[static_cast<std::size_t>(idx % poses)] * kDegToRad;
    s.curl_translation_m = p_.curl_translation_m[static_cast<std::size_t>(idx % poses)];
  } else if (p_.scenario == "turntable") {
    const int64_t idx =
        std::clamp<int64_t>(static_cast<int64_t>(std::floor(t_s / p_.pose_dwell_s)), 0, p_.turntable_steps - 1);
    s.step = static_cast<uint32_t>(idx + 1);
    s.turntable_rad = static_cast<double>(idx) * p_.turntable_step_deg * kDegToRad;
  }
  return s;
}

Illumination Simulation::illumination(double t_s) const {
  Illumination light;
  light.cast_shadows = p_.camera_shadows;
  light.ambient = p_.ambient;
  light.sun_irradiance = p_.sun_irradiance;
  if (p_.lighting_changes) {
    light.exposure = 1.0 + 0.08 * std::sin(2.0 * kPi * t_s / 23.0 + light_phase_rad_);
    const double cloud = std::max(0.0, std::sin(2.0 * kPi * t_s / 41.0 + cloud_phase_rad_));
    light.sun_irradiance *= 1.0 - 0.6 * cloud * cloud;
  }
  return light;
}

void Simulation::apply_state(const ScenarioState& s) {
  if (s == applied_) return;
  const Plant& plant = field_.plants.at(0);
  // meshes_ order (mesh_field): soil, then per plant its stalk and leaves; the first plant's follow the soil.
  auto mesh_of = [this](uint32_t instance_id) -> const TriangleMesh& {
    for (const TriangleMesh& m : meshes_) {
      if (!m.instance_ids.empty() && m.instance_ids.front() == instance_id) return m;
    }
    throw std::logic_error("Simulation: no mesh of instance " + std::to_string(instance_id));
  };
  if (p_.scenario == "turntable" && s.turntable_rad != applied_.turntable_rad) {
    const Eigen::Isometry3d T = Eigen::Translation3d(plant.base_world) *
                                Eigen::AngleAxisd(s.turntable_rad, Eigen::Vector3d::UnitZ()) *
                                Eigen::Translation3d(-plant.base_world);
    scene_->update_object(plant.stalk.instance_id, transformed(mesh_of(plant.stalk.instance_id), T));
    for (const Leaf& leaf : plant.leaves) scene_->update_object(leaf.instance_id, transformed(mesh_of(leaf.instance_id), T));
  }
  if (p_.scenario == "lab_leaf_curl") {
    if (applied_.group != 0 && applied_.group != s.group) {  // the previous group's leaf goes back
      const Leaf& prev = plant.leaves.at(static_cast<std::size_t>(p_.curl_leaf_nodes.at(applied_.group - 1)));
      scene_->update_object(prev.instance_id, mesh_of(prev.instance_id));
    }
    const Leaf& leaf = plant.leaves.at(static_cast<std::size_t>(p_.curl_leaf_nodes.at(s.group - 1)));
    const Leaf moved = grip_leaf(leaf, p_.curl_grip_fraction, s.curl_rotation_rad, s.curl_translation_m);
    scene_->update_object(leaf.instance_id, mesh_leaf(moved, plant.plant_id));
  }
  applied_ = s;
}

uint32_t Simulation::subject_instance_id(const ScenarioState& s) const {
  if (p_.scenario != "lab_leaf_curl" || s.group == 0 || s.group > p_.curl_leaf_nodes.size()) return 0;
  return field_.plants.at(0).leaves.at(static_cast<std::size_t>(p_.curl_leaf_nodes.at(s.group - 1))).instance_id;
}

CameraShot Simulation::camera_frame(int64_t k) {
  if (!camera_) throw std::logic_error("Simulation::camera_frame: the camera is off (camera_rate_hz = 0)");
  CameraShot shot;
  shot.t_ns = camera_time_ns(k);
  const double t_s = static_cast<double>(shot.t_ns) * 1e-9;
  shot.state = state_at(t_s);
  apply_state(shot.state);
  shot.T_world_base = trajectory_->T_world_base(t_s);
  std::mt19937_64 rng(derive_seed(derive_seed(static_cast<uint64_t>(p_.seed), 2), static_cast<uint64_t>(k)));
  shot.frame = camera_->render(*scene_, shot.T_world_base * extrinsics_.T_base_camera_optical, illumination(t_s), rng);
  return shot;
}

LidarSweep Simulation::lidar_sweep(int64_t k) {
  if (!lidar_) throw std::logic_error("Simulation::lidar_sweep: the LiDAR is off (lidar_rate_hz = 0)");
  LidarSweep sweep;
  sweep.t_start_ns = lidar_start_ns(k);
  sweep.t_end_ns = lidar_start_ns(k + 1);
  const double t0 = static_cast<double>(sweep.t_start_ns) * 1e-9;
  const double t1 = static_cast<double>(sweep.t_end_ns) * 1e-9;
  apply_state(state_at(t0));
  sweep.T_world_base_start = trajectory_->T_world_base(t0);
  std::mt19937_64 rng(derive_seed(derive_seed(static_cast<uint64_t>(p_.seed), 3), static_cast<uint64_t>(k)));
  sweep.scan = lidar_->scan(*scene_, sweep.T_world_base_start * extrinsics_.T_base_lidar,
                            trajectory_->T_world_base(t1) * extrinsics_.T_base_lidar, rng);
  return sweep;
}

std::vector<ObjectTruth> Simulation::object_truth(const CameraShot& shot) const {
  if (!camera_) return {};
  const RgbdFrame& f = shot.frame;
  const PinholeIntrinsics& k = camera_->intrinsics();
  const Eigen::Isometry3d& T = extrinsics_.T_base_camera_optical;
  const int stride = p_.truth_stride_px;
  struct Acc {
    uint32_t pixels = 0;
    std::vector<Eigen::Vector3d> points;
  };
  std::vector<Acc> acc(instance_class_.size());
  for (int v = 0; v < f.instance_id.rows; ++v) {
    const auto* ids = f.instance_id.ptr<int32_t>(v);
    const auto* z = f.true_depth_m.ptr<float>(v);
    for (int u = 0; u < f.instance_id.cols; ++u) {
      const auto id = static_cast<std::size_t>(ids[u]);
      if (id == 0 || id >= acc.size() || instance_class_[id] == kClassSoil || !(z[u] > 0.0f)) continue;
      Acc& a = acc[id];
      ++a.pixels;
      if (u % stride != 0 || v % stride != 0) continue;
      const double zm = double{z[u]};
      a.points.push_back(T * Eigen::Vector3d((u - k.cx_px) / k.fx_px * zm, (v - k.cy_px) / k.fy_px * zm, zm));
    }
  }
  ranging::RangingOptions ro;
  ro.alpha_radius_m = p_.truth_alpha_m;
  std::vector<ObjectTruth> out;
  for (std::size_t id = 0; id < acc.size(); ++id) {
    if (acc[id].pixels < 3 || acc[id].points.empty()) continue;
    ObjectTruth t;
    t.instance_id = static_cast<uint32_t>(id);
    t.object_class = instance_class_[id];
    t.plant_id = instance_plant_[id];
    t.visible_pixels = acc[id].pixels;
    t.range = ranging::range_object(acc[id].points, ro);
    out.push_back(std::move(t));
  }
  return out;
}

ImuSample Simulation::imu_sample(int64_t k) {
  if (!imu_) throw std::logic_error("Simulation::imu_sample: the IMU is off (imu_rate_hz = 0)");
  if (k != imu_next_) {
    throw std::logic_error("Simulation::imu_sample: sample " + std::to_string(k) + " asked, " +
                           std::to_string(imu_next_) + " is next (the biases walk: call in order)");
  }
  ++imu_next_;
  return imu_->measure(*trajectory_, static_cast<double>(imu_time_ns(k)) * 1e-9);
}

}  // namespace cornfusion::sim
