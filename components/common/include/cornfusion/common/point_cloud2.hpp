// sensor_msgs/PointCloud2 as validated, typed data: field lookup by name, point access, building.
//
//   PointCloud2View view(msg);                 // throws MessageError if the layout is inconsistent
//   const auto& ring = view.field("ring");     // throws kMissingField if absent
//   for (size_t i = 0; i < view.size(); ++i) use(view.xyz(i), view.value(ring, i));
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "cornfusion/common/message_error.hpp"
#include "sensor_msgs/msg/PointCloud2.h"

namespace cornfusion::common {

/// Size in bytes of a PointField datatype (sensor_msgs::msg::PointField_Constants), 0 if invalid.
std::size_t point_field_size(uint8_t datatype) noexcept;

/// One field of a cloud, as found in the message.
struct FieldView {
  std::string name;
  uint32_t offset = 0;   ///< bytes from the start of a point
  uint8_t datatype = 0;  ///< PointField_Constants
  uint32_t count = 1;    ///< elements
};

/// A validated read-only view of a PointCloud2. Keeps a reference: `msg` must outlive the view.
/// Accepts: little-endian data, fields of valid datatype/count inside point_step, row_step >=
/// width * point_step, data.size() == row_step * height. An empty cloud (width or height 0, no
/// data) is valid and has size() == 0.
class PointCloud2View {
 public:
  /// @throws MessageError kBigEndian, kBadField, kZeroSize, kInconsistentStep, kTruncatedData.
  explicit PointCloud2View(const sensor_msgs::msg::PointCloud2& msg);

  std::size_t size() const noexcept { return size_; }
  uint32_t width() const noexcept { return msg_.width(); }
  uint32_t height() const noexcept { return msg_.height(); }
  const std::vector<FieldView>& fields() const noexcept { return fields_; }

  /// The field named `name`, or nullptr.
  const FieldView* find(std::string_view name) const noexcept;
  /// The field named `name`. @throws MessageError kMissingField.
  const FieldView& field(std::string_view name) const;

  /// Element `element` of field `f` of point `index`, converted to double.
  /// @pre index < size(), element < f.count (checked: throws std::out_of_range).
  double value(const FieldView& f, std::size_t index, uint32_t element = 0) const;

  /// Whether x, y and z exist as FLOAT32 or FLOAT64 fields.
  bool has_xyz() const noexcept { return x_ != nullptr; }
  /// @throws MessageError kMissingField naming the absent axis, or kBadField if one is not float.
  void require_xyz() const;
  /// The point's x, y, z. @throws MessageError kMissingField if !has_xyz().
  Eigen::Vector3f xyz(std::size_t index) const;

 private:
  const uint8_t* point_ptr(std::size_t index) const;

  const sensor_msgs::msg::PointCloud2& msg_;
  std::vector<FieldView> fields_;
  std::size_t size_ = 0;
  const FieldView* x_ = nullptr;
  const FieldView* y_ = nullptr;
  const FieldView* z_ = nullptr;
};

/// What to do with a point whose x, y or z is NaN or Inf.
enum class NonFinitePolicy { kDrop, kThrow };

/// The xyz points of a cloud and how many non-finite ones were dropped.
struct XyzPoints {
  std::vector<Eigen::Vector3f> points;
  std::size_t dropped_non_finite = 0;
};

/// All finite xyz points of `msg`. @throws MessageError as PointCloud2View, kMissingField without
/// x/y/z, kNonFinite under NonFinitePolicy::kThrow when a point is not finite.
XyzPoints read_xyz(const sensor_msgs::msg::PointCloud2& msg, NonFinitePolicy policy = NonFinitePolicy::kDrop);

/// A field to create, packed in the order given.
struct PointFieldSpec {
  std::string name;
  uint8_t datatype = 7;  ///< FLOAT32
  uint32_t count = 1;
};

/// An unorganised cloud (height 1) of `num_points` zeroed points with the given fields, packed
/// without padding. @throws std::invalid_argument for an invalid datatype, count 0 or a duplicate name.
sensor_msgs::msg::PointCloud2 make_point_cloud2(const std_msgs::msg::Header& header,
                                                const std::vector<PointFieldSpec>& fields,
                                                std::size_t num_points);

/// Writes field values into a cloud made by make_point_cloud2 (or any valid cloud).
class PointCloud2Writer {
 public:
  /// @throws MessageError as PointCloud2View.
  explicit PointCloud2Writer(sensor_msgs::msg::PointCloud2& msg);
  const FieldView& field(std::string_view name) const { return view_.field(name); }
  /// Stores `v` converted to the field's datatype. @pre index < size() (throws std::out_of_range).
  void set(const FieldView& f, std::size_t index, double v, uint32_t element = 0);
  void set_xyz(std::size_t index, const Eigen::Vector3f& p);
  std::size_t size() const noexcept { return view_.size(); }

 private:
  sensor_msgs::msg::PointCloud2& msg_;
  PointCloud2View view_;
};

/// A cloud with float32 x, y, z of the given points.
sensor_msgs::msg::PointCloud2 make_xyz_cloud(const std_msgs::msg::Header& header,
                                             const std::vector<Eigen::Vector3f>& points);

}  // namespace cornfusion::common
