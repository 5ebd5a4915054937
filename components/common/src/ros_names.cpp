#include "cornfusion/common/ros_names.hpp"

#include <cctype>
#include <stdexcept>

namespace cornfusion::common {
namespace {

bool is_token(std::string_view t) {
  if (t.empty() || std::isdigit(static_cast<unsigned char>(t.front()))) return false;
  for (char c : t) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_')) return false;
  }
  return true;
}

}  // namespace

bool is_valid_ros_topic(std::string_view name) noexcept {
  if (name.size() < 2 || name.front() != '/') return false;
  std::size_t start = 1;
  while (start <= name.size()) {
    const std::size_t end = name.find('/', start);
    const std::string_view token = name.substr(start, end == std::string_view::npos ? std::string_view::npos : end - start);
    if (!is_token(token)) return false;
    if (end == std::string_view::npos) return true;
    start = end + 1;
  }
  return false;  // trailing '/'
}

std::string dds_topic_name(std::string_view ros_topic) {
  if (!is_valid_ros_topic(ros_topic)) {
    throw std::invalid_argument("not a fully qualified ROS topic name: '" + std::string(ros_topic) + "'");
  }
  return "rt" + std::string(ros_topic);
}

std::optional<std::string> ros_topic_name(std::string_view dds_topic) {
  if (dds_topic.substr(0, 3) != "rt/") return std::nullopt;
  std::string ros(dds_topic.substr(2));
  if (!is_valid_ros_topic(ros)) return std::nullopt;
  return ros;
}

std::string dds_type_name(std::string_view ros_type) {
  const std::size_t a = ros_type.find('/');
  const std::size_t b = a == std::string_view::npos ? a : ros_type.find('/', a + 1);
  if (b == std::string_view::npos || ros_type.find('/', b + 1) != std::string_view::npos ||
      !is_token(ros_type.substr(0, a)) || !is_token(ros_type.substr(a + 1, b - a - 1)) ||
      !is_token(ros_type.substr(b + 1))) {
    throw std::invalid_argument("not a ROS type name 'pkg/msg/Type': '" + std::string(ros_type) + "'");
  }
  return std::string(ros_type.substr(0, a)) + "::" + std::string(ros_type.substr(a + 1, b - a - 1)) + "::dds_::" +
         std::string(ros_type.substr(b + 1)) + "_";
}

std::optional<std::string> ros_type_name(std::string_view dds_type) {
  const std::size_t a = dds_type.find("::");
  if (a == std::string_view::npos) return std::nullopt;
  const std::size_t b = dds_type.find("::dds_::", a + 2);
  if (b == std::string_view::npos || dds_type.size() < b + 9 || dds_type.back() != '_') return std::nullopt;
  const std::string_view pkg = dds_type.substr(0, a);
  const std::string_view sub = dds_type.substr(a + 2, b - a - 2);
  const std::string_view type = dds_type.substr(b + 8, dds_type.size() - b - 9);
  if (!is_token(pkg) || !is_token(sub) || !is_token(type)) return std::nullopt;
  return std::string(pkg) + "/" + std::string(sub) + "/" + std::string(type);
}

}  // namespace cornfusion::common
