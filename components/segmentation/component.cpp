// The segmentation component (DESIGN §5 step 3): leaf / stalk instances of every camera frame, from one of
// two backends chosen by the parameter `backend`, both publishing corn_msgs/InstanceArray:
//   yolov8_onnx  /camera/color/image_raw (rgb8 or bgr8) -> YoloSegmenter (OpenCV DNN) -> class map
//   oracle       /camera/color/image_raw + /ground_truth/instance_image (32SC1) + /ground_truth/class_image
//                (mono8), paired by exact header stamp -> oracle_segment() (the truth id of instance k is
//                its id / 256, see oracle.hpp)
// Output: /segmentation/instances (header = the colour image's). Topics are remappable in the launch file.
// Start-up errors (model, class map) throw from the constructor naming the parameter; a bad frame is
// counted (bad_input_<code>) and skipped.
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include <opencv2/core.hpp>

#include "corn_msgs/msg/InstanceArray.h"
#include "cornfusion/common/image.hpp"
#include "cornfusion/common/instances.hpp"
#include "cornfusion/common/time.hpp"
#include "cornfusion/runtime/registry.hpp"
#include "cornfusion/segmentation/class_map.hpp"
#include "cornfusion/segmentation/errors.hpp"
#include "cornfusion/segmentation/oracle.hpp"
#include "cornfusion/segmentation/segmenter_params.hpp"
#include "cornfusion/segmentation/yolo_segmenter.hpp"
#include "sensor_msgs/msg/Image.h"

namespace cornfusion::segmentation {

class Segmenter : public runtime::Component {
 public:
  using Params = SegmenterParams;
  using Image = sensor_msgs::msg::Image;

  explicit Segmenter(const runtime::ComponentContext& ctx) : Component(ctx), p_(params<Params>()) {
    if (p_.backend == "yolov8_onnx") start_yolo();
    out_ = publisher<corn_msgs::msg::InstanceArray>("/segmentation/instances", runtime::Qos::sensor_data());
    const auto qos = runtime::Qos::sensor_data();
    if (p_.backend == "yolov8_onnx") {
      subscribe<Image>("/camera/color/image_raw", qos, [this](std::shared_ptr<const Image> m) { on_yolo(*m); });
    } else {
      subscribe<Image>("/camera/color/image_raw", qos, [this](std::shared_ptr<const Image> m) { on_pair(std::move(m), 0); });
      subscribe<Image>("/ground_truth/instance_image", qos, [this](std::shared_ptr<const Image> m) { on_pair(std::move(m), 1); });
      subscribe<Image>("/ground_truth/class_image", qos, [this](std::shared_ptr<const Image> m) { on_pair(std::move(m), 2); });
    }
  }

 private:
  void start_yolo() {
    ClassMap map;
    try {
      map = ClassMap::load(p_.class_map_file);
    } catch (const SegmentationError& e) {
      throw std::invalid_argument(std::string("parameter 'class_map_file': ") + e.what());
    }
    YoloOptions o;
    o.model_path = p_.model_path;
    o.imgsz = p_.imgsz;
    o.confidence_threshold = static_cast<float>(p_.confidence_threshold);
    o.nms_iou_threshold = static_cast<float>(p_.nms_iou_threshold);
    o.mask_threshold = static_cast<float>(p_.mask_threshold);
    o.max_detections = p_.max_detections;
    o.head = p_.head;
    o.class_names = map.names;
    try {
      yolo_.emplace(o);
    } catch (const SegmentationError& e) {
      throw std::invalid_argument(std::string("parameter 'model_path': ") + e.what());
    }
    try {
      object_class_of_ = map.resolve(yolo_->class_names());
    } catch (const SegmentationError& e) {
      throw std::invalid_argument(std::string("parameter 'class_map_file': ") + e.what());
    }
    logger().info("yolov8_onnx: " + p_.model_path + ", " + std::to_string(yolo_->class_names().size()) + " classes, input " +
                  std::to_string(yolo_->input_size()) + " px, " + (yolo_->raw_head() ? "raw head" : "decoded head"));
  }

  template <typename F>
  void guarded(F&& fn) {
    try {
      fn();
    } catch (const common::MessageError& e) {
      count(std::string("bad_input_") + common::to_string(e.code()));
      logger().warn(e.what());
    } catch (const SegmentationError& e) {
      count(std::string("bad_input_") + to_string(e.code()));
      logger().warn(e.what());
    } catch (const cv::Exception& e) {  // OpenCV failing on a frame (e.g. DNN forward): counted, next frame
      count("opencv_errors");
      logger().warn(std::string("OpenCV: ") + e.what());
    }
  }

  void on_yolo(const Image& msg) {
    count("frames_in");
    guarded([&] {
      if (msg.encoding() != "rgb8" && msg.encoding() != "bgr8") {
        throw SegmentationError(SegmentationErrorCode::kWrongImageType,
                                "colour image encoding '" + msg.encoding() + "' (rgb8 or bgr8 expected)");
      }
      const cv::Mat img = common::to_mat(msg);
      const YoloOutput r = yolo_->detect(img, msg.encoding() == "bgr8");
      count("forward_us", static_cast<uint64_t>(r.timings.forward_ms * 1e3));
      count("decode_us", static_cast<uint64_t>((r.timings.decode_ms + r.timings.preprocess_ms) * 1e3));
      std::size_t empty = 0;
      const common::InstanceSet set = to_instance_set(r.detections, object_class_of_, img.cols, img.rows, p_.publish_masks, &empty);
      if (empty) count("empty_masks", empty);
      publish(set, msg.header());
    });
  }

  struct Pending {
    std::shared_ptr<const Image> image[3];
  };

  void on_pair(std::shared_ptr<const Image> msg, int slot) {
    const int64_t stamp = common::to_nanoseconds(msg->header().stamp());
    if (last_paired_ && stamp <= *last_paired_) {  // its frame was processed or given up already
      count("late_dropped");
      return;
    }
    Pending& pending = pending_[stamp];
    if (pending.image[slot]) count("duplicate_stamps");
    pending.image[slot] = std::move(msg);
    if (!(pending.image[0] && pending.image[1] && pending.image[2])) {
      while (static_cast<int>(pending_.size()) > p_.pair_queue_frames) {
        pending_.erase(pending_.begin());
        count("unpaired_dropped");
      }
      return;
    }
    const Pending frame = pending;
    last_paired_ = stamp;
    // This frame is complete: older incomplete ones will not be (stamps only grow) and go.
    for (auto it = pending_.begin(); it != pending_.end() && it->first <= stamp;) {
      if (it->first < stamp) count("unpaired_dropped");
      it = pending_.erase(it);
    }
    count("frames_in");
    guarded([&] {
      const Image& color = *frame.image[0];
      if (color.encoding() != "rgb8") {
        throw SegmentationError(SegmentationErrorCode::kWrongImageType, "colour encoding '" + color.encoding() + "' (rgb8 expected)");
      }
      if (frame.image[1]->encoding() != "32SC1") {
        throw SegmentationError(SegmentationErrorCode::kWrongImageType,
                                "instance image encoding '" + frame.image[1]->encoding() + "' (32SC1 expected)");
      }
      if (frame.image[2]->encoding() != "mono8") {
        throw SegmentationError(SegmentationErrorCode::kWrongImageType,
                                "class image encoding '" + frame.image[2]->encoding() + "' (mono8 expected)");
      }
      const OracleResult r = oracle_segment(common::to_mat(*frame.image[1]), common::to_mat(*frame.image[2]),
                                            common::to_mat(color), oracle_, static_cast<uint64_t>(p_.seed), stamp);
      publish(r.set, color.header());
    });
  }

  void publish(const common::InstanceSet& set, const std_msgs::msg::Header& header) {
    out_.publish(common::to_msg(set, header));
    count("frames_out");
    count("instances_out", set.instances.size());
  }

  Params p_;
  OracleParams oracle_ = p_.oracle();
  std::optional<YoloSegmenter> yolo_;
  std::vector<common::ObjectClass> object_class_of_;
  std::map<int64_t, Pending> pending_;  ///< by stamp: frames still missing an image
  std::optional<int64_t> last_paired_;
  runtime::Publisher<corn_msgs::msg::InstanceArray> out_;
};

}  // namespace cornfusion::segmentation

CORNFUSION_REGISTER_COMPONENT(cornfusion::segmentation::Segmenter)
