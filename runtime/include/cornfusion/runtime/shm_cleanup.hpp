// Fast DDS's shared-memory transport (DdsOptions::Transport::kShmUdp) gives every participant a segment,
// /dev/shm/fastrtps_<16 hex digits> (shm_segment_mb: 64 MB of RAM by default), next to a lock file
// fastrtps_<16 hex digits>_el that the owning process holds (flock) for as long as it lives. A process that
// dies without deleting its participants (a crash, abort(), SIGKILL) leaves both behind, and nothing in
// Fast DDS removes them: a machine that runs the test suite (which kills processes on purpose) or
// restarts crashing components fills /dev/shm, i.e. its RAM. remove_stale_shm_segments() removes the
// segments whose lock nobody holds, as `fastdds shm clean` (Debian's fastdds-tools) does; DdsParticipant
// calls it once per process before it creates its own segment.
#pragma once

#include <cstddef>
#include <string>

namespace cornfusion::runtime {

struct StaleShmSegments {
  std::size_t removed = 0;  ///< segments removed (each with its lock file)
  std::size_t bytes = 0;    ///< their size
};

/// Removes from `dir` every segment fastrtps_<16 hex digits> whose lock file fastrtps_<16 hex digits>_el
/// can be locked (flock, exclusive, non-blocking: its owner is gone) and was last modified more than
/// min_age_s ago (a younger one may belong to a process between creating and locking it), with its lock
/// file. Leaves ports (fastrtps_port*: live processes may still write to them), files it may not remove and
/// everything else alone; never throws.
StaleShmSegments remove_stale_shm_segments(const std::string& dir = "/dev/shm", double min_age_s = 10.0);

}  // namespace cornfusion::runtime
