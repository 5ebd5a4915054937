#include "cornfusion/common/instances.hpp"

#include <cmath>

#include "cornfusion/common/image.hpp"

namespace cornfusion::common {
namespace {

MessageError bad(const std::string& what) { return MessageError(MessageErrorCode::kBadField, what); }

ObjectClass class_of(uint8_t v, uint32_t id) {
  if (v <= 2) return static_cast<ObjectClass>(v);
  throw bad("instance " + std::to_string(id) + ": unknown object_class " + std::to_string(v));
}

}  // namespace

const char* to_string(ObjectClass c) noexcept {
  switch (c) {
    case ObjectClass::kLeaf: return "leaf";
    case ObjectClass::kStalk: return "stalk";
    case ObjectClass::kUnknown: break;
  }
  return "unknown";
}

InstanceSet from_msg(const corn_msgs::msg::InstanceArray& msg) {
  if (msg.image_width() == 0 || msg.image_height() == 0) {
    throw MessageError(MessageErrorCode::kZeroSize, "InstanceArray image size is " + std::to_string(msg.image_width()) +
                                                        "x" + std::to_string(msg.image_height()));
  }
  InstanceSet set;
  set.image_width = static_cast<int>(msg.image_width());
  set.image_height = static_cast<int>(msg.image_height());
  set.source = msg.source();
  set.instances.reserve(msg.instances().size());
  const cv::Rect image(0, 0, set.image_width, set.image_height);
  for (const auto& m : msg.instances()) {
    Instance in;
    in.id = m.id();
    in.object_class = class_of(m.object_class(), m.id());
    in.score = m.score();
    if (!std::isfinite(in.score)) throw bad("instance " + std::to_string(m.id()) + ": score is not finite");
    const auto& b = m.box();
    in.box = cv::Rect(static_cast<int>(b.x_offset()), static_cast<int>(b.y_offset()), static_cast<int>(b.width()),
                      static_cast<int>(b.height()));
    if (b.x_offset() > msg.image_width() || b.y_offset() > msg.image_height() ||
        b.width() > msg.image_width() - b.x_offset() || b.height() > msg.image_height() - b.y_offset()) {
      throw bad("instance " + std::to_string(m.id()) + ": box outside the " + std::to_string(set.image_width) + "x" +
                std::to_string(set.image_height) + " image");
    }
    for (const auto& poly : m.contours()) {
      if (poly.points().size() < 3) {
        throw bad("instance " + std::to_string(m.id()) + ": a contour has " + std::to_string(poly.points().size()) +
                  " vertices (at least 3)");
      }
      Contour c;
      c.reserve(poly.points().size());
      for (const auto& p : poly.points()) {
        if (!std::isfinite(p.x()) || !std::isfinite(p.y())) {
          throw bad("instance " + std::to_string(m.id()) + ": non-finite contour vertex");
        }
        c.emplace_back(p.x(), p.y());
      }
      in.contours.push_back(std::move(c));
    }
    in.fragment_ids = m.fragment_ids();
    if (!m.mask().data().empty() || m.mask().width() != 0 || m.mask().height() != 0) {
      if (m.mask().encoding() != "mono8") {
        throw MessageError(MessageErrorCode::kUnsupportedEncoding, "instance " + std::to_string(m.id()) +
                                                                       ": mask encoding '" + m.mask().encoding() +
                                                                       "' (mono8 expected)");
      }
      const cv::Mat mask = to_mat(m.mask());
      if (mask.cols != in.box.width || mask.rows != in.box.height) {
        throw bad("instance " + std::to_string(m.id()) + ": mask is " + std::to_string(mask.cols) + "x" +
                  std::to_string(mask.rows) + ", box is " + std::to_string(in.box.width) + "x" +
                  std::to_string(in.box.height));
      }
      in.mask = mask.clone();
    }
    set.instances.push_back(std::move(in));
  }
  return set;
}

corn_msgs::msg::InstanceArray to_msg(const InstanceSet& set, const std_msgs::msg::Header& header) {
  corn_msgs::msg::InstanceArray msg;
  msg.header(header);
  msg.image_width(static_cast<uint32_t>(set.image_width));
  msg.image_height(static_cast<uint32_t>(set.image_height));
  msg.source(set.source);
  msg.instances().reserve(set.instances.size());
  for (const auto& in : set.instances) {
    corn_msgs::msg::Instance2D m;
    m.id(in.id);
    m.object_class(static_cast<uint8_t>(in.object_class));
    m.score(in.score);
    m.box().x_offset(static_cast<uint32_t>(in.box.x));
    m.box().y_offset(static_cast<uint32_t>(in.box.y));
    m.box().width(static_cast<uint32_t>(in.box.width));
    m.box().height(static_cast<uint32_t>(in.box.height));
    for (const auto& c : in.contours) {
      geometry_msgs::msg::Polygon poly;
      poly.points().reserve(c.size());
      for (const auto& p : c) {
        geometry_msgs::msg::Point32 q;
        q.x(p.x);
        q.y(p.y);
        poly.points().push_back(q);
      }
      m.contours().push_back(std::move(poly));
    }
    m.fragment_ids(in.fragment_ids);
    if (!in.mask.empty()) {
      if (in.mask.type() != CV_8UC1 || in.mask.cols != in.box.width || in.mask.rows != in.box.height) {
        throw bad("instance " + std::to_string(in.id) + ": mask must be CV_8UC1 of the box size");
      }
      m.mask(from_mat(in.mask, "mono8", header));
    }
    msg.instances().push_back(std::move(m));
  }
  return msg;
}

}  // namespace cornfusion::common
