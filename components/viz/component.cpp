// OverlayPublisher: the recognition overlay (recognition_overlay.hpp) as a sensor_msgs/Image topic, live
// and recordable. Per colour image: the instances of filled_topic as filled masks, those of every
// outline_topics entry as outlines (one colour each), and, from features_topic, each leaf's and stalk's
// distance at its instance in the last layer. Images and instance arrays are paired by exact stamp (a frame
// still incomplete while max_pending_frames newer ones wait is dropped, counted); CornFeatures carry the
// LiDAR reference stamp, so the newest features within features_tolerance_s of the image are used.
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "corn_msgs/msg/CornFeatures.h"
#include "corn_msgs/msg/InstanceArray.h"
#include "cornfusion/common/image.hpp"
#include "cornfusion/common/instances.hpp"
#include "cornfusion/common/message_error.hpp"
#include "cornfusion/common/time.hpp"
#include "cornfusion/runtime/registry.hpp"
#include "cornfusion/viz/recognition_overlay.hpp"
#include "sensor_msgs/msg/Image.h"

namespace cornfusion::viz {

struct OverlayPublisherParams {
  std::string image_topic = "/camera/color/image_raw";
  std::string filled_topic = "/segmentation/instances";
  std::vector<std::string> outline_topics{"/leaves/merged"};
  std::string features_topic;  ///< "" = no distance labels
  double features_tolerance_s = 0.06;
  std::string output_topic = "/overlay/image";
  int max_pending_frames = 10;
  double fill_alpha = 0.4;

  static void describe(runtime::ParamBinder<OverlayPublisherParams>& p) {
    using P = OverlayPublisherParams;
    p.field("image_topic", &P::image_topic, "colour images (rgb8) to draw on");
    p.field("filled_topic", &P::filled_topic, "InstanceArray drawn as filled masks; empty = none");
    p.field("outline_topics", &P::outline_topics, "InstanceArrays drawn as outlines, in order (yellow, cyan, magenta, ...)");
    p.field("features_topic", &P::features_topic, "CornFeatures whose distances label the last layer's instances; empty = none");
    p.field("features_tolerance_s", &P::features_tolerance_s, "largest |feature stamp - image stamp| for labels [s]")
        .range(0.0, 10.0);
    p.field("output_topic", &P::output_topic, "the overlay image (rgb8)");
    p.field("max_pending_frames", &P::max_pending_frames, "frames waiting for their layers before the oldest is dropped")
        .range(1, 1000);
    p.field("fill_alpha", &P::fill_alpha, "opacity of the filled masks").range(0.0, 1.0);
  }
};

class OverlayPublisher : public runtime::Component {
 public:
  using Params = OverlayPublisherParams;
  explicit OverlayPublisher(const runtime::ComponentContext& ctx) : Component(ctx), p_(params<Params>()) {
    if (!p_.filled_topic.empty()) layer_topics_.push_back(p_.filled_topic);
    for (const auto& t : p_.outline_topics) layer_topics_.push_back(t);
    out_ = publisher<sensor_msgs::msg::Image>(p_.output_topic, runtime::Qos::sensor_data());
    runtime::Qos q = runtime::Qos::sensor_data();
    q.depth = 30;
    subscribe<sensor_msgs::msg::Image>(p_.image_topic, q, [this](std::shared_ptr<const sensor_msgs::msg::Image> m) {
      pending(m->header().stamp()).image = m;
      flush();
    });
    // Best effort: accepts reliable and best-effort publishers alike.
    for (std::size_t k = 0; k < layer_topics_.size(); ++k) {
      subscribe<corn_msgs::msg::InstanceArray>(layer_topics_[k], q, [this, k](std::shared_ptr<const corn_msgs::msg::InstanceArray> m) {
        pending(m->header().stamp()).layers[k] = m;
        flush();
      });
    }
    if (!p_.features_topic.empty()) {
      subscribe<corn_msgs::msg::CornFeatures>(p_.features_topic, q, [this](std::shared_ptr<const corn_msgs::msg::CornFeatures> m) {
        features_ = m;
      });
    }
  }

 private:
  struct Pending {
    std::shared_ptr<const sensor_msgs::msg::Image> image;
    std::vector<std::shared_ptr<const corn_msgs::msg::InstanceArray>> layers;
    bool complete() const {
      if (!image) return false;
      for (const auto& l : layers) {
        if (!l) return false;
      }
      return true;
    }
  };

  Pending& pending(const builtin_interfaces::msg::Time& t) {
    auto [it, fresh] = pending_.try_emplace(common::to_nanoseconds(t));
    if (fresh) it->second.layers.resize(layer_topics_.size());
    return it->second;
  }

  void flush() {
    for (auto it = pending_.begin(); it != pending_.end();) {
      if (it->second.complete()) {
        draw(it->first, it->second);
        it = pending_.erase(it);
      } else {
        ++it;
      }
    }
    while (pending_.size() > static_cast<std::size_t>(p_.max_pending_frames)) {
      pending_.erase(pending_.begin());
      count("frames_incomplete");
    }
  }

  void draw(int64_t stamp_ns, const Pending& f) {
    static const cv::Scalar kColors[] = {{0, 255, 255}, {255, 255, 0}, {255, 0, 255}, {0, 128, 255}, {255, 255, 255}};
    try {
      const cv::Mat rgb = common::to_mat(*f.image);
      if (f.image->encoding() != "rgb8") {
        throw common::MessageError(common::MessageErrorCode::kUnsupportedEncoding,
                                   "image encoding '" + f.image->encoding() + "' (rgb8 expected)");
      }
      std::vector<common::InstanceSet> sets;
      sets.reserve(f.layers.size());
      for (const auto& l : f.layers) sets.push_back(common::from_msg(*l));
      std::vector<OverlayLayer> layers;
      std::size_t outline = 0;
      for (std::size_t k = 0; k < sets.size(); ++k) {
        OverlayLayer l;
        l.instances = &sets[k];
        l.name = layer_topics_[k];
        const bool filled = k == 0 && !p_.filled_topic.empty();
        l.style = filled ? OverlayLayer::Style::kFilled : OverlayLayer::Style::kOutline;
        if (!filled) l.color_bgr = kColors[outline++ % 5];
        layers.push_back(l);
      }
      std::vector<OverlayLabel> labels;
      if (features_ && std::abs(static_cast<double>(common::to_nanoseconds(features_->header().stamp()) - stamp_ns)) * 1e-9 <=
                           p_.features_tolerance_s) {
        auto add = [&labels](const corn_msgs::msg::CornFeature& c, const char* what) {
          char buf[64];
          std::snprintf(buf, sizeof buf, "%s %.2f m", what, c.mean_distance_m());
          labels.push_back(OverlayLabel{c.id(), buf});
        };
        for (const auto& c : features_->leaves()) add(c, "leaf");
        for (const auto& c : features_->stalks()) add(c, "stalk");
      } else if (!p_.features_topic.empty()) {
        count("features_missing");
      }
      OverlayStyle style;
      style.fill_alpha = p_.fill_alpha;
      const cv::Mat out = recognition_overlay(rgb, layers, labels, style);
      out_.publish(common::from_mat(out, "rgb8", f.image->header()));
      count("frames_out");
    } catch (const common::MessageError& e) {
      count(std::string("malformed_") + common::to_string(e.code()));
      logger().warn(std::string("frame not drawn: ") + e.what());
    } catch (const std::invalid_argument& e) {
      count("mismatched_layers");
      logger().warn(std::string("frame not drawn: ") + e.what());
    }
  }

  Params p_;
  std::vector<std::string> layer_topics_;
  std::map<int64_t, Pending> pending_;
  std::shared_ptr<const corn_msgs::msg::CornFeatures> features_;
  runtime::Publisher<sensor_msgs::msg::Image> out_;
};

}  // namespace cornfusion::viz

CORNFUSION_REGISTER_COMPONENT(cornfusion::viz::OverlayPublisher)
