// The Fast DDS side of a process: one participant, a writer and/or a reader per topic.
// Only this file's .cpp includes Fast DDS headers.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "cornfusion/runtime/dds_options.hpp"
#include "cornfusion/runtime/logger.hpp"
#include "cornfusion/runtime/qos.hpp"
#include "cornfusion/runtime/type_info.hpp"

namespace cornfusion::runtime::detail {

struct DiscoveredEndpoint {
  std::string dds_topic;
  std::string dds_type;
  bool is_writer = false;
  std::string participant;  ///< GUID prefix as text
  Qos qos;
};

class DdsWriter {
 public:
  virtual ~DdsWriter() = default;
  /// Readers of other participants currently matched.
  virtual std::size_t remote_readers() const = 0;
  /// Serialises and writes `sample` (a T of the writer's type). False if DDS refused it.
  virtual bool write(const void* sample) = 0;
};

class DdsReader {
 public:
  virtual ~DdsReader() = default;
};

class DdsParticipant {
 public:
  /// Called on a DDS thread for each sample from another participant (never for our own).
  using SampleCallback = std::function<void(std::shared_ptr<const void>)>;
  /// Called on a DDS thread for QoS incompatibilities and deadline misses: (topic, text).
  using EventCallback = std::function<void(const std::string&, const std::string&)>;

  /// @throws std::runtime_error if the participant cannot be created (message says why).
  DdsParticipant(const DdsOptions& options, const std::string& process_name, Logger logger);
  ~DdsParticipant();

  std::unique_ptr<DdsWriter> create_writer(const std::string& dds_topic, const TypeInfo& type, const Qos& qos);
  std::unique_ptr<DdsReader> create_reader(const std::string& dds_topic, const TypeInfo& type, const Qos& qos,
                                           SampleCallback on_sample);
  void set_event_callback(EventCallback cb);

  /// Endpoints of other participants seen through discovery (alive now).
  std::vector<DiscoveredEndpoint> discovered() const;
  std::string guid_prefix() const;
  uint64_t own_samples_dropped() const;

  struct Impl;  // defined in dds.cpp (Fast DDS entities)

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace cornfusion::runtime::detail
