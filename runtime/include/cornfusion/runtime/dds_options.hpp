// How a process talks DDS: domain, discovery, transports. From the launch file's `dds:` section.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace cornfusion::runtime {

struct DdsOptions {
  /// Without DDS the process is an island: in-process delivery only (tests, single-process runs).
  bool enabled = true;
  uint32_t domain_id = 0;

  /// localhost: unicast discovery on 127.0.0.1 only, nothing leaves the machine (default; like
  ///            ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST).
  /// multicast: standard DDS discovery on every interface (`interfaces` restricts them).
  /// peers:     unicast discovery with the hosts in `initial_peers` (networks without multicast).
  /// server:    Fast DDS discovery-server client of `discovery_server` ("ip:port").
  enum class Discovery { kLocalhost, kMulticast, kPeers, kServer };
  Discovery discovery = Discovery::kLocalhost;
  std::vector<std::string> initial_peers;  ///< IPv4 addresses (peers mode; also added in multicast mode)
  std::vector<std::string> interfaces;     ///< IPv4 addresses of the interfaces to use (empty = all)
  std::string discovery_server;            ///< "ip:port" (server mode)

  /// shm_udp: shared memory to processes on this host, UDP to other hosts (default);
  /// udp: UDP only (e.g. hosts simulated by network namespaces on one machine).
  enum class Transport { kShmUdp, kUdp };
  Transport transport = Transport::kShmUdp;
  /// Shared-memory segment per participant. Must exceed the largest sample (Fast DDS's default
  /// 512 KB silently drops bigger ones); 64 MB carries 16 MB samples with room for queues.
  uint32_t shm_segment_mb = 64;
};

}  // namespace cornfusion::runtime
