#include "cornfusion/common/pcl_conversions.hpp"

namespace cornfusion::common {
namespace {

namespace pfc = sensor_msgs::msg::PointField_Constants;

template <typename PointT, typename Fill>
PclConversionStats convert(const sensor_msgs::msg::PointCloud2& msg, pcl::PointCloud<PointT>& out,
                           NonFinitePolicy policy, Fill fill) {
  const PointCloud2View view(msg);
  out.clear();
  PclConversionStats stats;
  if (view.size() == 0) return stats;
  view.require_xyz();
  out.reserve(view.size());
  for (std::size_t i = 0; i < view.size(); ++i) {
    const Eigen::Vector3f p = view.xyz(i);
    if (!p.allFinite()) {
      if (policy == NonFinitePolicy::kThrow) {
        throw MessageError(MessageErrorCode::kNonFinite, "PointCloud2 point " + std::to_string(i) + " is not finite");
      }
      ++stats.dropped_non_finite;
      continue;
    }
    PointT q;
    q.x = p.x();
    q.y = p.y();
    q.z = p.z();
    fill(q, view, i);
    out.push_back(q);
  }
  out.width = static_cast<uint32_t>(out.size());
  out.height = 1;
  out.is_dense = true;
  return stats;
}

template <typename PointT>
sensor_msgs::msg::PointCloud2 make_from(const pcl::PointCloud<PointT>& cloud, const std_msgs::msg::Header& header,
                                        bool with_intensity) {
  std::vector<PointFieldSpec> fields = {{"x", pfc::FLOAT32}, {"y", pfc::FLOAT32}, {"z", pfc::FLOAT32}};
  if (with_intensity) fields.push_back({"intensity", pfc::FLOAT32});
  auto msg = make_point_cloud2(header, fields, cloud.size());
  if (cloud.height > 1 && std::size_t{cloud.width} * cloud.height == cloud.size()) {
    msg.height(cloud.height);
    msg.width(cloud.width);
    msg.row_step(msg.point_step() * cloud.width);
  }
  PointCloud2Writer w(msg);
  const FieldView* in = with_intensity ? &w.field("intensity") : nullptr;
  bool dense = true;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const auto& p = cloud[i];
    const Eigen::Vector3f v(p.x, p.y, p.z);
    dense = dense && v.allFinite();
    w.set_xyz(i, v);
    if constexpr (std::is_same_v<PointT, pcl::PointXYZI>) {
      if (in) w.set(*in, i, static_cast<double>(p.intensity));
    }
  }
  msg.is_dense(dense);
  return msg;
}

}  // namespace

PclConversionStats to_pcl(const sensor_msgs::msg::PointCloud2& msg, pcl::PointCloud<pcl::PointXYZ>& out,
                          NonFinitePolicy policy) {
  return convert(msg, out, policy, [](pcl::PointXYZ&, const PointCloud2View&, std::size_t) {});
}

PclConversionStats to_pcl(const sensor_msgs::msg::PointCloud2& msg, pcl::PointCloud<pcl::PointXYZI>& out,
                          NonFinitePolicy policy) {
  const FieldView* intensity = nullptr;
  return convert(msg, out, policy, [&](pcl::PointXYZI& q, const PointCloud2View& view, std::size_t i) {
    if (!intensity) intensity = &view.field("intensity");
    q.intensity = static_cast<float>(view.value(*intensity, i));
  });
}

sensor_msgs::msg::PointCloud2 from_pcl(const pcl::PointCloud<pcl::PointXYZ>& cloud, const std_msgs::msg::Header& header) {
  return make_from(cloud, header, false);
}

sensor_msgs::msg::PointCloud2 from_pcl(const pcl::PointCloud<pcl::PointXYZI>& cloud, const std_msgs::msg::Header& header) {
  return make_from(cloud, header, true);
}

}  // namespace cornfusion::common
