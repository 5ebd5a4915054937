// CalibrationPublisher: calibration files as the topics a ROS graph expects (like tf2_ros's
// static_transform_publisher and a camera driver's camera_info_manager):
//   extrinsics_file  -> /tf_static (latched tf2_msgs/TFMessage, stamped with sim time 0 / the first clock)
//   camera_info_file -> camera_info_topic: one CameraInfo per image on image_topic, with the image's header
// Both files are read and validated when the component is constructed, so a bad file stops the launch with
// file:line:column before anything runs. Either may be empty (that output is off).
#include <memory>
#include <string>

#include <Eigen/Geometry>

#include "cornfusion/calibration/calibration_files.hpp"
#include "cornfusion/common/camera_info.hpp"
#include "cornfusion/runtime/registry.hpp"
#include "sensor_msgs/msg/CameraInfo.h"
#include "sensor_msgs/msg/Image.h"
#include "tf2_msgs/msg/TFMessage.h"

namespace cornfusion::calibration {

struct CalibrationPublisherParams {
  std::string extrinsics_file;   ///< frame pairs (calibration_files.hpp); "" = no /tf_static
  std::string camera_info_file;  ///< ROS camera_info YAML; "" = no camera info
  std::string image_topic = "/camera/color/image_raw";
  std::string camera_info_topic = "/camera/color/camera_info";

  static void describe(runtime::ParamBinder<CalibrationPublisherParams>& p) {
    using P = CalibrationPublisherParams;
    p.field("extrinsics_file", &P::extrinsics_file, "extrinsics YAML (frame pairs) published on /tf_static; empty = off");
    p.field("camera_info_file", &P::camera_info_file, "ROS camera_info YAML published with every image; empty = off");
    p.field("image_topic", &P::image_topic, "images whose headers the camera info is published with");
    p.field("camera_info_topic", &P::camera_info_topic, "where the camera info goes");
  }
};

class CalibrationPublisher : public runtime::Component {
 public:
  using Params = CalibrationPublisherParams;
  explicit CalibrationPublisher(const runtime::ComponentContext& ctx) : Component(ctx), p_(params<Params>()) {
    if (!p_.extrinsics_file.empty()) {
      const std::vector<FrameTransform> transforms = read_extrinsics_yaml(p_.extrinsics_file);
      tf2_msgs::msg::TFMessage m;
      for (const FrameTransform& f : transforms) {
        geometry_msgs::msg::TransformStamped t;
        t.header().frame_id(f.parent);
        t.child_frame_id(f.child);
        const Eigen::Vector3d x = f.T_parent_child.translation();
        const Eigen::Quaterniond q(f.T_parent_child.rotation());
        t.transform().translation().x(x.x());
        t.transform().translation().y(x.y());
        t.transform().translation().z(x.z());
        t.transform().rotation().x(q.x());
        t.transform().rotation().y(q.y());
        t.transform().rotation().z(q.z());
        t.transform().rotation().w(q.w());
        m.transforms().push_back(std::move(t));
      }
      tf_pub_ = publisher<tf2_msgs::msg::TFMessage>("/tf_static", runtime::Qos::latched());
      tf_pub_.publish(std::move(m));
      count("transforms_published", transforms.size());
    }
    if (!p_.camera_info_file.empty()) {
      const CameraCalibration c = read_camera_info_yaml(p_.camera_info_file);
      std_msgs::msg::Header none;
      info_ = common::to_camera_info(c.intrinsics, none);
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) info_.r()[static_cast<std::size_t>(3 * i + j)] = c.rectification(i, j);
        for (int j = 0; j < 4; ++j) info_.p()[static_cast<std::size_t>(4 * i + j)] = c.projection(i, j);
      }
      info_pub_ = publisher<sensor_msgs::msg::CameraInfo>(p_.camera_info_topic, runtime::Qos::sensor_data());
      subscribe<sensor_msgs::msg::Image>(p_.image_topic, runtime::Qos::sensor_data(),
                                         [this](std::shared_ptr<const sensor_msgs::msg::Image> img) {
                                           if (img->width() != info_.width() || img->height() != info_.height()) {
                                             count("size_mismatch");
                                             logger().warn("image " + std::to_string(img->width()) + "x" +
                                                           std::to_string(img->height()) + " on " + p_.image_topic +
                                                           " does not match the calibration's " +
                                                           std::to_string(info_.width()) + "x" +
                                                           std::to_string(info_.height()) + "; no camera info");
                                             return;
                                           }
                                           auto m = std::make_shared<sensor_msgs::msg::CameraInfo>(info_);
                                           m->header(img->header());
                                           info_pub_.publish(std::move(m));
                                           count("camera_info_published");
                                         });
    }
  }

 private:
  Params p_;
  sensor_msgs::msg::CameraInfo info_;
  runtime::Publisher<tf2_msgs::msg::TFMessage> tf_pub_;
  runtime::Publisher<sensor_msgs::msg::CameraInfo> info_pub_;
};

}  // namespace cornfusion::calibration

CORNFUSION_REGISTER_COMPONENT(cornfusion::calibration::CalibrationPublisher)
