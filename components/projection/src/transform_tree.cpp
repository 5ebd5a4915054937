#include "cornfusion/projection/transform_tree.hpp"

#include <stdexcept>

namespace cornfusion::projection {

void TransformTree::set(const std::string& parent, const std::string& child, const Eigen::Isometry3d& T) {
  if (parent.empty() || child.empty() || parent == child) {
    throw std::invalid_argument("transform '" + parent + "' -> '" + child + "': frames must be named and differ");
  }
  if (!T.matrix().allFinite()) throw std::invalid_argument("transform '" + parent + "' -> '" + child + "' is not finite");
  parent_[child] = {parent, T};
}

std::optional<std::pair<std::string, Eigen::Isometry3d>> TransformTree::to_root(
    const std::string& frame, std::map<std::string, Eigen::Isometry3d>* chain) const {
  std::string f = frame;
  Eigen::Isometry3d T_f_frame = Eigen::Isometry3d::Identity();  // T_<current f>_<frame>
  for (std::size_t steps = 0; steps <= parent_.size(); ++steps) {
    if (chain) (*chain)[f] = T_f_frame;
    const auto it = parent_.find(f);
    if (it == parent_.end()) return std::make_pair(f, T_f_frame);
    T_f_frame = it->second.second * T_f_frame;
    f = it->second.first;
  }
  return std::nullopt;  // more steps than frames: a loop
}

std::optional<Eigen::Isometry3d> TransformTree::lookup(const std::string& target, const std::string& source) const {
  if (target == source) return Eigen::Isometry3d::Identity();
  std::map<std::string, Eigen::Isometry3d> up_from_source;  // ancestor a -> T_a_source
  const auto s = to_root(source, &up_from_source);
  if (!s) return std::nullopt;
  // Walk up from the target until an ancestor of the source: T_target_source = T_a_target^-1 T_a_source.
  std::string f = target;
  Eigen::Isometry3d T_f_target = Eigen::Isometry3d::Identity();
  for (std::size_t steps = 0; steps <= parent_.size(); ++steps) {
    const auto hit = up_from_source.find(f);
    if (hit != up_from_source.end()) {
      return T_f_target.inverse() * hit->second;
    }
    const auto it = parent_.find(f);
    if (it == parent_.end()) return std::nullopt;
    T_f_target = it->second.second * T_f_target;
    f = it->second.first;
  }
  return std::nullopt;
}

}  // namespace cornfusion::projection
