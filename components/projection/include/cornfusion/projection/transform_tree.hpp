// The static transforms of the rig (/tf_static) as a tree of frames, and lookups between any two of its
// frames (what tf2 does for static transforms). Eigen only; the component fills it from tf2_msgs/TFMessage.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <utility>

#include <Eigen/Geometry>

namespace cornfusion::projection {

class TransformTree {
 public:
  /// Sets child's pose in parent: p_parent = T_parent_child p_child. A child has one parent: a second call
  /// for the same child replaces the first (as tf2 does).
  /// @throws std::invalid_argument for empty or equal frame names or a non-finite transform.
  void set(const std::string& parent, const std::string& child, const Eigen::Isometry3d& T_parent_child);

  /// T_target_source (p_target = T p_source) through the tree, or nullopt when the frames are not connected
  /// (a frame unknown, no common ancestor, or a loop). Identity for target == source.
  std::optional<Eigen::Isometry3d> lookup(const std::string& target, const std::string& source) const;

  std::size_t size() const noexcept { return parent_.size(); }

 private:
  /// T_root_frame and the root's name, or nullopt on a loop.
  std::optional<std::pair<std::string, Eigen::Isometry3d>> to_root(const std::string& frame,
                                                                   std::map<std::string, Eigen::Isometry3d>* chain) const;
  std::map<std::string, std::pair<std::string, Eigen::Isometry3d>> parent_;  // child -> (parent, T_parent_child)
};

}  // namespace cornfusion::projection
