// The leaf post-processing stages as components (DESIGN §5 steps 4-6; docs/algorithms/leaf_postprocess.md).
// Each is its own component, so a launch file can swap or drop one:
//   MaskPostprocess  /segmentation/instances -> /leaves/postprocessed
//   LeafMerge        /leaves/postprocessed (+ with radius_m > 0 or a depth rule: /camera/aligned_depth_to_color/image_raw,
//                    /camera/color/camera_info) -> /leaves/merged
//   OverlapCheck     /leaves/merged + /camera/aligned_depth_to_color/image_raw + /camera/color/camera_info
//                    -> /leaves/checked
// All topics are remappable. Inputs of one frame are paired by exact header stamp (stamp_join.hpp); an output
// carries the instances' header. Bad input is counted and the frame skipped: malformed_<code> (corn_msgs /
// Image / CameraInfo that common cannot read), error_<code> (PostprocessError), plus dropped_<why>_<input>
// for stamp pairing and empty_input for frames without instances (published as they are).
#include <array>
#include <functional>
#include <memory>
#include <string>

#include "corn_msgs/msg/InstanceArray.h"
#include "cornfusion/common/camera_info.hpp"
#include "cornfusion/common/image.hpp"
#include "cornfusion/common/instances.hpp"
#include "cornfusion/common/time.hpp"
#include "cornfusion/leaf_postprocess/error.hpp"
#include "cornfusion/leaf_postprocess/leaf_merge.hpp"
#include "cornfusion/leaf_postprocess/mask_postprocess.hpp"
#include "cornfusion/leaf_postprocess/overlap_check.hpp"
#include "cornfusion/leaf_postprocess/stamp_join.hpp"
#include "cornfusion/runtime/registry.hpp"
#include "sensor_msgs/msg/CameraInfo.h"
#include "sensor_msgs/msg/Image.h"

namespace cornfusion::leaf_postprocess {
namespace {

using InstancesMsg = corn_msgs::msg::InstanceArray;
using ImageMsg = sensor_msgs::msg::Image;
using InfoMsg = sensor_msgs::msg::CameraInfo;
using Join = ExactStampJoin<InstancesMsg, ImageMsg, InfoMsg>;

constexpr const char* kDepthTopic = "/camera/aligned_depth_to_color/image_raw";
constexpr const char* kInfoTopic = "/camera/color/camera_info";

DepthFrame depth_frame(const ImageMsg& depth, const InfoMsg& info) {
  const common::CameraIntrinsics k = common::intrinsics_from_camera_info(info);
  DepthFrame d;
  d.depth_mm = common::to_mat(depth);
  d.fx_px = k.fx_px;
  d.fy_px = k.fy_px;
  d.cx_px = k.cx_px;
  d.cy_px = k.cy_px;
  return d;
}

/// Runs `fn` (which converts and processes one frame), counting what goes wrong instead of throwing.
template <typename F>
void guarded(runtime::Component& c, F&& fn) {
  try {
    fn();
  } catch (const common::MessageError& e) {
    c.count(std::string("malformed_") + common::to_string(e.code()));
    c.logger().warn(e.what());
  } catch (const PostprocessError& e) {
    c.count(std::string("error_") + to_string(e.code()));
    c.logger().warn(e.what());
  }
}

/// Counts the join's new drops since the last call as dropped_<why>_<input>.
class DropCounter {
 public:
  explicit DropCounter(std::array<const char*, 3> inputs) : inputs_(inputs) {}
  void update(runtime::Component& c, const Join::Drops& d) {
    report(c, "unmatched", d.unmatched, last_.unmatched);
    report(c, "late", d.late, last_.late);
    report(c, "duplicate", d.duplicate, last_.duplicate);
    report(c, "overflow", d.overflow, last_.overflow);
    last_ = d;
  }

 private:
  void report(runtime::Component& c, const char* why, const std::array<uint64_t, 3>& now,
              const std::array<uint64_t, 3>& before) {
    for (std::size_t i = 0; i < 3; ++i) {
      if (now[i] > before[i]) c.count(std::string("dropped_") + why + "_" + inputs_[i], now[i] - before[i]);
    }
  }
  std::array<const char*, 3> inputs_;
  Join::Drops last_;
};

}  // namespace

/// A stage reading instances with the depth image and camera info of the same frame (paired by stamp).
class DepthPairedStage : public runtime::Component {
 protected:
  using Handler = std::function<void(const InstancesMsg&, const ImageMsg&, const InfoMsg&)>;

  explicit DepthPairedStage(const runtime::ComponentContext& ctx)
      : Component(ctx),
        join_(1, [this](int64_t, const std::shared_ptr<const InstancesMsg>& i, const std::shared_ptr<const ImageMsg>& d,
                        const std::shared_ptr<const InfoMsg>& c) { handler_(*i, *d, *c); }),
        drops_({"instances", "depth", "camera_info"}) {}

  /// Subscribes `instances_topic`, the depth image and the camera info; `handler` gets each complete set.
  /// Each input keeps up to `queue_size` messages waiting for its partners. Call once.
  void subscribe_paired(const std::string& instances_topic, int queue_size, Handler handler) {
    handler_ = std::move(handler);
    join_.set_max_pending(static_cast<std::size_t>(queue_size));
    const auto qos = runtime::Qos::sensor_data();
    subscribe<InstancesMsg>(instances_topic, qos, [this](std::shared_ptr<const InstancesMsg> m) {
      const int64_t t = common::to_nanoseconds(m->header().stamp());  // before m is moved
      join_.add<0>(t, std::move(m));
      drops_.update(*this, join_.drops());
    });
    subscribe<ImageMsg>(kDepthTopic, qos, [this](std::shared_ptr<const ImageMsg> m) {
      const int64_t t = common::to_nanoseconds(m->header().stamp());  // before m is moved
      join_.add<1>(t, std::move(m));
      drops_.update(*this, join_.drops());
    });
    subscribe<InfoMsg>(kInfoTopic, qos, [this](std::shared_ptr<const InfoMsg> m) {
      const int64_t t = common::to_nanoseconds(m->header().stamp());  // before m is moved
      join_.add<2>(t, std::move(m));
      drops_.update(*this, join_.drops());
    });
  }

 private:
  Handler handler_;
  Join join_;
  DropCounter drops_;
};

/// Mask post-processing (mask_postprocess.hpp): /segmentation/instances -> /leaves/postprocessed.
class MaskPostprocess : public runtime::Component {
 public:
  using Params = MaskPostprocessParams;
  explicit MaskPostprocess(const runtime::ComponentContext& ctx) : Component(ctx), p_(params<Params>()) {
    out_ = publisher<InstancesMsg>("/leaves/postprocessed", runtime::Qos::reliable());
    subscribe<InstancesMsg>("/segmentation/instances", runtime::Qos::sensor_data(),
                            [this](std::shared_ptr<const InstancesMsg> m) { on_instances(*m); });
  }

 private:
  void on_instances(const InstancesMsg& msg) {
    count("frames_in");
    guarded(*this, [&] {
      const common::InstanceSet in = common::from_msg(msg);
      if (in.instances.empty()) count("empty_input");
      const MaskPostprocessResult r = postprocess_masks(in, p_);
      if (r.dropped_instances > 0) count("instances_dropped", r.dropped_instances);
      if (r.dropped_blobs > 0) count("blobs_dropped", r.dropped_blobs);
      out_.publish(common::to_msg(r.instances, msg.header()));
      count("frames_out");
    });
  }
  Params p_;
  runtime::Publisher<InstancesMsg> out_;
};

/// Leaf merging (leaf_merge.hpp): /leaves/postprocessed (+ depth, camera info) -> /leaves/merged.
class LeafMerge : public DepthPairedStage {
 public:
  using Params = LeafMergeParams;
  explicit LeafMerge(const runtime::ComponentContext& ctx)
      : DepthPairedStage(ctx), p_(params<Params>()) {
    out_ = publisher<InstancesMsg>("/leaves/merged", runtime::Qos::reliable());
    if (p_.radius_m > 0.0 || p_.max_depth_step_m > 0.0 || p_.max_gap_depth_step_m > 0.0) {  // needs depth: paired
      subscribe_paired("/leaves/postprocessed", p_.queue_size, [this](const InstancesMsg& i, const ImageMsg& d, const InfoMsg& c) {
        on_frame(i, &d, &c);
      });
    } else {  // pixel radius without the depth gate (the paper): no depth needed
      subscribe<InstancesMsg>("/leaves/postprocessed", runtime::Qos::sensor_data(),
                              [this](std::shared_ptr<const InstancesMsg> m) { on_frame(*m, nullptr, nullptr); });
    }
  }

 private:
  void on_frame(const InstancesMsg& msg, const ImageMsg* depth, const InfoMsg* info) {
    count("frames_in");
    guarded(*this, [&] {
      const common::InstanceSet in = common::from_msg(msg);
      if (in.instances.empty()) count("empty_input");
      DepthFrame d;
      if (depth != nullptr && info != nullptr) d = depth_frame(*depth, *info);
      const LeafMergeResult r = merge_leaves(in, p_, depth != nullptr ? &d : nullptr);
      if (r.merged_leaves > 0) count("merged_leaves", r.merged_leaves);
      if (r.fragments_without_depth > 0) count("fragments_without_depth", r.fragments_without_depth);
      if (r.spacing_widened > 0) count("spacing_widened", r.spacing_widened);
      if (r.links_refused_by_depth > 0) count("links_refused_by_depth", r.links_refused_by_depth);
      if (r.links_refused_touching > 0) count("links_refused_touching", r.links_refused_touching);
      if (r.links_refused_gap_behind > 0) count("links_refused_gap_behind", r.links_refused_gap_behind);
      out_.publish(common::to_msg(r.instances, msg.header()));
      count("frames_out");
    });
  }
  Params p_;
  runtime::Publisher<InstancesMsg> out_;
};

/// Overlap check (overlap_check.hpp): /leaves/merged + depth + camera info -> /leaves/checked.
class OverlapCheck : public DepthPairedStage {
 public:
  using Params = OverlapCheckParams;
  explicit OverlapCheck(const runtime::ComponentContext& ctx)
      : DepthPairedStage(ctx), p_(params<Params>()) {
    out_ = publisher<InstancesMsg>("/leaves/checked", runtime::Qos::reliable());
    subscribe_paired("/leaves/merged", p_.queue_size, [this](const InstancesMsg& i, const ImageMsg& d, const InfoMsg& c) {
      on_frame(i, d, c);
    });
  }

 private:
  void on_frame(const InstancesMsg& msg, const ImageMsg& depth, const InfoMsg& info) {
    count("frames_in");
    guarded(*this, [&] {
      const common::InstanceSet in = common::from_msg(msg);
      if (in.instances.empty()) count("empty_input");
      const OverlapCheckResult r = check_overlap(in, depth_frame(depth, info), p_);
      if (r.split > 0) count("split_leaves", r.split);
      if (r.dropped_leaves > 0) count("dropped_leaves", r.dropped_leaves);
      if (r.without_depth > 0) count("leaves_without_depth", r.without_depth);
      out_.publish(common::to_msg(r.instances, msg.header()));
      count("frames_out");
    });
  }
  Params p_;
  runtime::Publisher<InstancesMsg> out_;
};

}  // namespace cornfusion::leaf_postprocess

CORNFUSION_REGISTER_COMPONENT(cornfusion::leaf_postprocess::MaskPostprocess)
CORNFUSION_REGISTER_COMPONENT(cornfusion::leaf_postprocess::LeafMerge)
CORNFUSION_REGISTER_COMPONENT(cornfusion::leaf_postprocess::OverlapCheck)
