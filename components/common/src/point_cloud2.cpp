#include "cornfusion/common/point_cloud2.hpp"

#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

namespace cornfusion::common {
namespace {

namespace pf = sensor_msgs::msg::PointField_Constants;

template <typename T>
T load(const uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}

template <typename T>
void store(uint8_t* p, T v) {
  std::memcpy(p, &v, sizeof(T));
}

double load_as_double(const uint8_t* p, uint8_t datatype) {
  switch (datatype) {
    case pf::INT8: return load<int8_t>(p);
    case pf::UINT8: return load<uint8_t>(p);
    case pf::INT16: return load<int16_t>(p);
    case pf::UINT16: return load<uint16_t>(p);
    case pf::INT32: return load<int32_t>(p);
    case pf::UINT32: return load<uint32_t>(p);
    case pf::FLOAT32: return static_cast<double>(load<float>(p));
    case pf::FLOAT64: return load<double>(p);
    default: throw std::logic_error("invalid datatype passed validation");
  }
}

template <typename T>
T saturate(double v) {
  if (std::isnan(v)) return T{0};
  if (v <= static_cast<double>(std::numeric_limits<T>::lowest())) return std::numeric_limits<T>::lowest();
  if (v >= static_cast<double>(std::numeric_limits<T>::max())) return std::numeric_limits<T>::max();
  return static_cast<T>(std::llround(v));
}

void store_from_double(uint8_t* p, uint8_t datatype, double v) {
  switch (datatype) {
    case pf::INT8: store(p, saturate<int8_t>(v)); break;
    case pf::UINT8: store(p, saturate<uint8_t>(v)); break;
    case pf::INT16: store(p, saturate<int16_t>(v)); break;
    case pf::UINT16: store(p, saturate<uint16_t>(v)); break;
    case pf::INT32: store(p, saturate<int32_t>(v)); break;
    case pf::UINT32: store(p, saturate<uint32_t>(v)); break;
    case pf::FLOAT32: store(p, static_cast<float>(v)); break;
    case pf::FLOAT64: store(p, v); break;
    default: throw std::logic_error("invalid datatype passed validation");
  }
}

bool is_float(uint8_t datatype) { return datatype == pf::FLOAT32 || datatype == pf::FLOAT64; }

}  // namespace

std::size_t point_field_size(uint8_t datatype) noexcept {
  switch (datatype) {
    case pf::INT8: case pf::UINT8: return 1;
    case pf::INT16: case pf::UINT16: return 2;
    case pf::INT32: case pf::UINT32: case pf::FLOAT32: return 4;
    case pf::FLOAT64: return 8;
    default: return 0;
  }
}

PointCloud2View::PointCloud2View(const sensor_msgs::msg::PointCloud2& msg) : msg_(msg) {
  using E = MessageErrorCode;
  if (msg.is_bigendian()) throw MessageError(E::kBigEndian, "PointCloud2 is big-endian");
  fields_.reserve(msg.fields().size());
  for (const auto& f : msg.fields()) {
    const std::size_t sz = point_field_size(f.datatype());
    if (sz == 0) {
      throw MessageError(E::kBadField, "PointCloud2 field '" + f.name() + "' has invalid datatype " +
                                           std::to_string(f.datatype()));
    }
    if (f.count() == 0) throw MessageError(E::kBadField, "PointCloud2 field '" + f.name() + "' has count 0");
    const uint64_t end = uint64_t{f.offset()} + uint64_t{sz} * f.count();
    if (end > msg.point_step()) {
      throw MessageError(E::kInconsistentStep, "PointCloud2 field '" + f.name() + "' ends at byte " +
                                                   std::to_string(end) + " beyond point_step " +
                                                   std::to_string(msg.point_step()));
    }
    for (const auto& g : fields_) {
      if (g.name == f.name()) throw MessageError(E::kBadField, "PointCloud2 field '" + f.name() + "' appears twice");
    }
    fields_.push_back(FieldView{f.name(), f.offset(), f.datatype(), f.count()});
  }
  const uint64_t n = uint64_t{msg.width()} * msg.height();
  if (n == 0) {
    if (!msg.data().empty()) {
      throw MessageError(E::kZeroSize, "PointCloud2 has " + std::to_string(msg.data().size()) +
                                           " data bytes but width*height is 0");
    }
    return;
  }
  if (msg.point_step() == 0) throw MessageError(E::kZeroSize, "PointCloud2 has points but point_step 0");
  if (uint64_t{msg.row_step()} < uint64_t{msg.width()} * msg.point_step()) {
    throw MessageError(E::kInconsistentStep, "PointCloud2 row_step " + std::to_string(msg.row_step()) +
                                                 " < width*point_step " +
                                                 std::to_string(uint64_t{msg.width()} * msg.point_step()));
  }
  const uint64_t expected = uint64_t{msg.row_step()} * msg.height();
  if (msg.data().size() < expected) {
    throw MessageError(E::kTruncatedData, "PointCloud2 data has " + std::to_string(msg.data().size()) +
                                              " bytes, row_step*height needs " + std::to_string(expected));
  }
  if (msg.data().size() > expected) {
    throw MessageError(E::kInconsistentStep, "PointCloud2 data has " + std::to_string(msg.data().size()) +
                                                 " bytes, more than row_step*height " + std::to_string(expected));
  }
  size_ = static_cast<std::size_t>(n);
  const FieldView* x = find("x");
  const FieldView* y = find("y");
  const FieldView* z = find("z");
  if (x && y && z && is_float(x->datatype) && is_float(y->datatype) && is_float(z->datatype)) {
    x_ = x;
    y_ = y;
    z_ = z;
  }
}

const FieldView* PointCloud2View::find(std::string_view name) const noexcept {
  for (const auto& f : fields_) {
    if (f.name == name) return &f;
  }
  return nullptr;
}

const FieldView& PointCloud2View::field(std::string_view name) const {
  if (const FieldView* f = find(name)) return *f;
  std::string have;
  for (const auto& f : fields_) have += (have.empty() ? "" : ", ") + f.name;
  throw MessageError(MessageErrorCode::kMissingField,
                     "PointCloud2 has no field '" + std::string(name) + "' (fields: " + have + ")");
}

const uint8_t* PointCloud2View::point_ptr(std::size_t index) const {
  if (index >= size_) throw std::out_of_range("PointCloud2View: point index out of range");
  const std::size_t row = index / msg_.width();
  const std::size_t col = index % msg_.width();
  return msg_.data().data() + row * msg_.row_step() + col * msg_.point_step();
}

double PointCloud2View::value(const FieldView& f, std::size_t index, uint32_t element) const {
  if (element >= f.count) throw std::out_of_range("PointCloud2View: field element out of range");
  return load_as_double(point_ptr(index) + f.offset + element * point_field_size(f.datatype), f.datatype);
}

void PointCloud2View::require_xyz() const {
  if (has_xyz()) return;
  for (const char* axis : {"x", "y", "z"}) {
    if (!is_float(field(axis).datatype)) {
      throw MessageError(MessageErrorCode::kBadField, std::string("PointCloud2 field '") + axis + "' is not float");
    }
  }
}

Eigen::Vector3f PointCloud2View::xyz(std::size_t index) const {
  if (!has_xyz()) {
    throw MessageError(MessageErrorCode::kMissingField, "PointCloud2 has no float x, y, z fields");
  }
  const uint8_t* p = point_ptr(index);
  return {static_cast<float>(load_as_double(p + x_->offset, x_->datatype)),
          static_cast<float>(load_as_double(p + y_->offset, y_->datatype)),
          static_cast<float>(load_as_double(p + z_->offset, z_->datatype))};
}

XyzPoints read_xyz(const sensor_msgs::msg::PointCloud2& msg, NonFinitePolicy policy) {
  const PointCloud2View view(msg);
  XyzPoints out;
  if (view.size() == 0) return out;
  view.require_xyz();
  out.points.reserve(view.size());
  for (std::size_t i = 0; i < view.size(); ++i) {
    const Eigen::Vector3f p = view.xyz(i);
    if (!p.allFinite()) {
      if (policy == NonFinitePolicy::kThrow) {
        throw MessageError(MessageErrorCode::kNonFinite, "PointCloud2 point " + std::to_string(i) + " is not finite");
      }
      ++out.dropped_non_finite;
      continue;
    }
    out.points.push_back(p);
  }
  return out;
}

sensor_msgs::msg::PointCloud2 make_point_cloud2(const std_msgs::msg::Header& header,
                                                const std::vector<PointFieldSpec>& fields,
                                                std::size_t num_points) {
  sensor_msgs::msg::PointCloud2 msg;
  msg.header(header);
  uint32_t offset = 0;
  for (const auto& spec : fields) {
    const std::size_t sz = point_field_size(spec.datatype);
    if (sz == 0 || spec.count == 0) throw std::invalid_argument("make_point_cloud2: bad field '" + spec.name + "'");
    for (const auto& f : msg.fields()) {
      if (f.name() == spec.name) throw std::invalid_argument("make_point_cloud2: duplicate field '" + spec.name + "'");
    }
    sensor_msgs::msg::PointField f;
    f.name(spec.name);
    f.offset(offset);
    f.datatype(spec.datatype);
    f.count(spec.count);
    msg.fields().push_back(f);
    offset += static_cast<uint32_t>(sz * spec.count);
  }
  msg.height(num_points == 0 ? 0 : 1);
  msg.width(static_cast<uint32_t>(num_points));
  msg.point_step(offset);
  msg.row_step(static_cast<uint32_t>(offset * num_points));
  msg.is_bigendian(false);
  msg.is_dense(true);
  msg.data().assign(std::size_t{offset} * num_points, 0);
  return msg;
}

PointCloud2Writer::PointCloud2Writer(sensor_msgs::msg::PointCloud2& msg) : msg_(msg), view_(msg) {}

void PointCloud2Writer::set(const FieldView& f, std::size_t index, double v, uint32_t element) {
  if (index >= view_.size()) throw std::out_of_range("PointCloud2Writer: point index out of range");
  if (element >= f.count) throw std::out_of_range("PointCloud2Writer: field element out of range");
  const std::size_t row = index / msg_.width();
  const std::size_t col = index % msg_.width();
  uint8_t* p = msg_.data().data() + row * msg_.row_step() + col * msg_.point_step() + f.offset +
               element * point_field_size(f.datatype);
  store_from_double(p, f.datatype, v);
}

void PointCloud2Writer::set_xyz(std::size_t index, const Eigen::Vector3f& p) {
  static const char* const kAxes[3] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a) set(view_.field(kAxes[a]), index, static_cast<double>(p[a]));
}

sensor_msgs::msg::PointCloud2 make_xyz_cloud(const std_msgs::msg::Header& header,
                                             const std::vector<Eigen::Vector3f>& points) {
  namespace pfc = sensor_msgs::msg::PointField_Constants;
  auto msg = make_point_cloud2(header, {{"x", pfc::FLOAT32}, {"y", pfc::FLOAT32}, {"z", pfc::FLOAT32}},
                               points.size());
  // Packed float32 x, y, z: copy directly.
  for (std::size_t i = 0; i < points.size(); ++i) {
    std::memcpy(msg.data().data() + i * 12, points[i].data(), 12);
  }
  bool dense = true;
  for (const auto& p : points) dense = dense && p.allFinite();
  msg.is_dense(dense);
  return msg;
}

}  // namespace cornfusion::common
