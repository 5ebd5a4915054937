// The Cyclone side of the interop test: Cyclone's C API and idlc's generated C types only.
#include "cyclone_reader.hpp"

#include <cstdlib>
#include <stdexcept>
#include <utility>

#include <dds/dds.h>

#include "sensor_msgs/msg/Image.h"        // idlc output (gen-cyclone/), not fastddsgen's
#include "sensor_msgs/msg/Imu.h"
#include "sensor_msgs/msg/PointCloud2.h"

namespace cornfusion::interop::cyclone {
namespace {

using Clock = std::chrono::steady_clock;

[[noreturn]] void fail(const std::string& what, dds_return_t rc) {
  throw std::runtime_error("Cyclone DDS: " + what + " failed: " + dds_strretcode(rc) + " (" +
                           std::to_string(rc) + ")");
}

dds_entity_t check_entity(dds_entity_t e, const std::string& what) {
  if (e < 0) {
    fail(what, e);
  }
  return e;
}

const dds_topic_descriptor_t& idlc_descriptor(CycloneType type) {
  switch (type) {
    case CycloneType::kPointCloud2:
      return sensor_msgs_msg_PointCloud2_desc;
    case CycloneType::kImage:
      return sensor_msgs_msg_Image_desc;
    case CycloneType::kImu:
      return sensor_msgs_msg_Imu_desc;
  }
  throw std::logic_error("unknown CycloneType");
}

const char* type_label(CycloneType type) {
  switch (type) {
    case CycloneType::kPointCloud2:
      return "PointCloud2";
    case CycloneType::kImage:
      return "Image";
    case CycloneType::kImu:
      return "Imu";
  }
  return "?";
}

/// idlc's descriptor with m_typename replaced. The descriptors are generated with idlc -t, so they
/// carry no XTypes type information (its COMPLETE TypeObject would still name the idlc type);
/// the flag and the two blobs are cleared anyway, so the copy never advertises any.
dds_topic_descriptor_t renamed_descriptor(const dds_topic_descriptor_t& d, const char* type_name) {
  return dds_topic_descriptor_t{d.m_size,
                                d.m_align,
                                d.m_flagset & ~DDS_TOPIC_XTYPES_METADATA,
                                d.m_nkeys,
                                type_name,
                                d.m_keys,
                                d.m_nops,
                                d.m_ops,
                                d.m_meta,
                                dds_type_meta_ser{nullptr, 0},
                                dds_type_meta_ser{nullptr, 0},
                                d.restrict_data_representation};
}

dds_duration_t remaining_ns(Clock::time_point deadline) {
  const auto left = std::chrono::duration_cast<std::chrono::nanoseconds>(deadline - Clock::now());
  return left.count() > 0 ? static_cast<dds_duration_t>(left.count()) : 0;
}

std::string str(const char* s) { return s != nullptr ? std::string(s) : std::string(); }

std::vector<uint8_t> bytes(const dds_sequence_uint8& seq) {
  if (seq._length == 0 || seq._buffer == nullptr) {
    return {};
  }
  return std::vector<uint8_t>(seq._buffer, seq._buffer + seq._length);
}

HeaderData convert(const std_msgs_msg_Header& h) {
  HeaderData out;
  out.stamp.sec = h.stamp.sec;
  out.stamp.nanosec = h.stamp.nanosec;
  out.frame_id = str(h.frame_id);
  return out;
}

Vector3Data convert(const geometry_msgs_msg_Vector3& v) { return Vector3Data{v.x, v.y, v.z}; }

QuaternionData convert(const geometry_msgs_msg_Quaternion& q) { return QuaternionData{q.x, q.y, q.z, q.w}; }

std::array<double, 9> convert9(const double (&a)[9]) {
  std::array<double, 9> out{};
  for (std::size_t i = 0; i < out.size(); ++i) {
    out[i] = a[i];
  }
  return out;
}

PointCloud2Data convert(const sensor_msgs_msg_PointCloud2& m) {
  PointCloud2Data out;
  out.header = convert(m.header);
  out.height = m.height;
  out.width = m.width;
  for (uint32_t i = 0; i < m.fields._length; ++i) {
    const sensor_msgs_msg_PointField& f = m.fields._buffer[i];
    out.fields.push_back(PointFieldData{str(f.name), f.offset, f.datatype, f.count});
  }
  out.is_bigendian = m.is_bigendian;
  out.point_step = m.point_step;
  out.row_step = m.row_step;
  out.data = bytes(m.data);
  out.is_dense = m.is_dense;
  return out;
}

ImageData convert(const sensor_msgs_msg_Image& m) {
  ImageData out;
  out.header = convert(m.header);
  out.height = m.height;
  out.width = m.width;
  out.encoding = str(m.encoding);
  out.is_bigendian = m.is_bigendian;
  out.step = m.step;
  out.data = bytes(m.data);
  return out;
}

ImuData convert(const sensor_msgs_msg_Imu& m) {
  ImuData out;
  out.header = convert(m.header);
  out.orientation = convert(m.orientation);
  out.orientation_covariance = convert9(m.orientation_covariance);
  out.angular_velocity = convert(m.angular_velocity);
  out.angular_velocity_covariance = convert9(m.angular_velocity_covariance);
  out.linear_acceleration = convert(m.linear_acceleration);
  out.linear_acceleration_covariance = convert9(m.linear_acceleration_covariance);
  return out;
}

/// Returns a loan taken by dds_take, also when the conversion throws.
class Loan {
 public:
  Loan(dds_entity_t reader, void** samples, int32_t n) : reader_(reader), samples_(samples), n_(n) {}
  ~Loan() {
    if (n_ > 0) {
      (void)dds_return_loan(reader_, samples_, n_);
    }
  }
  Loan(const Loan&) = delete;
  Loan& operator=(const Loan&) = delete;

 private:
  dds_entity_t reader_;
  void** samples_;
  int32_t n_;
};

}  // namespace

std::string ros_dds_type_name(CycloneType type) {
  return std::string("sensor_msgs::msg::dds_::") + type_label(type) + "_";
}

std::string idlc_type_name(CycloneType type) { return str(idlc_descriptor(type).m_typename); }

std::string loopback_config_xml() {
  // Cyclone 0.10 schema. Interfaces/NetworkInterface: the only interface used (what is
  // advertised in discovery and where transmit sockets are bound). AllowMulticast false: no
  // multicast socket, no multicast SPDP; discovery is unicast to the Peers, whose port-less
  // address expands to the well-known SPDP ports of participant indices 0..MaxAutoParticipantIndex.
  // ParticipantIndex auto: this participant takes the first free well-known port pair, so a Fast
  // DDS participant that only knows "127.0.0.1" as initial peer finds it.
  return "<CycloneDDS><Domain Id=\"any\">"
         "<General>"
         "<Interfaces><NetworkInterface address=\"127.0.0.1\"/></Interfaces>"
         "<AllowMulticast>false</AllowMulticast>"
         "</General>"
         "<Discovery>"
         "<ParticipantIndex>auto</ParticipantIndex>"
         "<MaxAutoParticipantIndex>9</MaxAutoParticipantIndex>"
         "<Peers><Peer address=\"127.0.0.1\"/></Peers>"
         "</Discovery>"
         "</Domain></CycloneDDS>";
}

// ---- CycloneParticipant ------------------------------------------------------------------------

CycloneParticipant::CycloneParticipant(uint32_t domain_id) {
  std::string config = loopback_config_xml();
  // Optional trace for debugging (e.g. to see the sockets and locators Cyclone chose).
  if (const char* trace = std::getenv("CORNFUSION_CYCLONE_TRACE"); trace != nullptr && *trace != '\0') {
    const std::string tracing = std::string("<Tracing><Verbosity>finest</Verbosity><OutputFile>") + trace +
                                "</OutputFile></Tracing>";
    config.insert(config.find("</Domain>"), tracing);
  }
  domain_ = check_entity(dds_create_domain(domain_id, config.c_str()), "dds_create_domain");
  participant_ = dds_create_participant(domain_id, nullptr, nullptr);
  if (participant_ < 0) {
    const dds_return_t rc = participant_;
    (void)dds_delete(domain_);
    fail("dds_create_participant", rc);
  }
}

CycloneParticipant::~CycloneParticipant() {
  // Deleting the domain deletes the participant and everything below it.
  (void)dds_delete(domain_);
}

// ---- CycloneReader -----------------------------------------------------------------------------

struct CycloneReader::Impl {
  explicit Impl(CycloneType t)
      : type(t), type_name(ros_dds_type_name(t)),
        descriptor(renamed_descriptor(idlc_descriptor(t), type_name.c_str())) {}

  ~Impl() {
    for (dds_entity_t e : {match_waitset, data_waitset, reader, topic_entity}) {
      if (e > 0) {
        (void)dds_delete(e);
      }
    }
  }

  void require(CycloneType wanted) const {
    if (type != wanted) {
      throw std::logic_error(std::string("CycloneReader of ") + type_label(type) + " asked for a " +
                             type_label(wanted));
    }
  }

  /// Takes one valid sample and hands it to `consume`; false on timeout.
  template <class Consume>
  bool take_one(std::chrono::milliseconds timeout, Consume&& consume) {
    const Clock::time_point deadline = Clock::now() + timeout;
    for (;;) {
      void* samples[1] = {nullptr};
      dds_sample_info_t infos[1];
      const dds_return_t n = dds_take(reader, samples, infos, 1, 1);
      if (n < 0) {
        fail("dds_take", n);
      }
      if (n > 0) {
        Loan loan(reader, samples, n);
        if (infos[0].valid_data) {
          consume(samples[0]);
          return true;
        }
        continue;  // an invalid sample (instance state change): look again
      }
      if (Clock::now() >= deadline) {
        return false;
      }
      dds_attach_t triggered[1];
      const dds_return_t rc = dds_waitset_wait(data_waitset, triggered, 1, remaining_ns(deadline));
      if (rc < 0) {
        fail("dds_waitset_wait", rc);
      }
    }
  }

  const CycloneType type;
  const std::string type_name;  // storage for descriptor.m_typename
  const dds_topic_descriptor_t descriptor;
  dds_entity_t topic_entity = 0;
  dds_entity_t reader = 0;
  dds_entity_t read_condition = 0;  // owned by the reader
  dds_entity_t match_waitset = 0;
  dds_entity_t data_waitset = 0;
};

CycloneReader::CycloneReader(CycloneParticipant& participant, CycloneType type, const std::string& topic)
    : impl_(std::make_unique<Impl>(type)) {
  Impl& d = *impl_;
  const dds_entity_t pp = participant.participant();
  d.topic_entity = check_entity(dds_create_topic(pp, &d.descriptor, topic.c_str(), nullptr, nullptr),
                                "dds_create_topic(" + topic + ")");

  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(10));
  dds_qset_history(qos, DDS_HISTORY_KEEP_ALL, 0);
  dds_qset_durability(qos, DDS_DURABILITY_VOLATILE);
  d.reader = dds_create_reader(pp, d.topic_entity, qos, nullptr);
  dds_delete_qos(qos);
  check_entity(d.reader, "dds_create_reader(" + topic + ")");

  // Matching: a waitset on the reader's SUBSCRIPTION_MATCHED status (reading the status resets it).
  const dds_return_t mask_rc = dds_set_status_mask(d.reader, DDS_SUBSCRIPTION_MATCHED_STATUS);
  if (mask_rc < 0) {
    fail("dds_set_status_mask", mask_rc);
  }
  d.match_waitset = check_entity(dds_create_waitset(pp), "dds_create_waitset");
  if (const dds_return_t rc = dds_waitset_attach(d.match_waitset, d.reader, 0); rc < 0) {
    fail("dds_waitset_attach(reader)", rc);
  }
  // Data: a read condition, triggered while any sample is in the reader cache.
  d.read_condition = check_entity(dds_create_readcondition(d.reader, DDS_ANY_STATE), "dds_create_readcondition");
  d.data_waitset = check_entity(dds_create_waitset(pp), "dds_create_waitset");
  if (const dds_return_t rc = dds_waitset_attach(d.data_waitset, d.read_condition, 0); rc < 0) {
    fail("dds_waitset_attach(readcondition)", rc);
  }
}

CycloneReader::~CycloneReader() = default;

bool CycloneReader::wait_for_writers(int32_t count, std::chrono::milliseconds timeout) {
  Impl& d = *impl_;
  const Clock::time_point deadline = Clock::now() + timeout;
  for (;;) {
    dds_subscription_matched_status_t status;
    if (const dds_return_t rc = dds_get_subscription_matched_status(d.reader, &status); rc < 0) {
      fail("dds_get_subscription_matched_status", rc);
    }
    if (static_cast<int32_t>(status.current_count) >= count) {
      return true;
    }
    if (Clock::now() >= deadline) {
      return false;
    }
    dds_attach_t triggered[1];
    if (const dds_return_t rc = dds_waitset_wait(d.match_waitset, triggered, 1, remaining_ns(deadline)); rc < 0) {
      fail("dds_waitset_wait", rc);
    }
  }
}

std::vector<MatchedWriter> CycloneReader::matched_writers() const {
  const Impl& d = *impl_;
  std::vector<dds_instance_handle_t> handles(16);
  for (;;) {
    const dds_return_t n = dds_get_matched_publications(d.reader, handles.data(), handles.size());
    if (n < 0) {
      fail("dds_get_matched_publications", n);
    }
    if (static_cast<std::size_t>(n) <= handles.size()) {
      handles.resize(static_cast<std::size_t>(n));
      break;
    }
    handles.resize(static_cast<std::size_t>(n));  // more than room for: ask again
  }
  std::vector<MatchedWriter> out;
  for (dds_instance_handle_t h : handles) {
    dds_builtintopic_endpoint_t* ep = dds_get_matched_publication_data(d.reader, h);
    if (ep == nullptr) {
      continue;  // unmatched meanwhile
    }
    out.push_back(MatchedWriter{str(ep->topic_name), str(ep->type_name)});
    dds_builtintopic_free_endpoint(ep);
  }
  return out;
}

std::optional<PointCloud2Data> CycloneReader::take_point_cloud2(std::chrono::milliseconds timeout) {
  impl_->require(CycloneType::kPointCloud2);
  std::optional<PointCloud2Data> out;
  impl_->take_one(timeout, [&out](const void* s) { out = convert(*static_cast<const sensor_msgs_msg_PointCloud2*>(s)); });
  return out;
}

std::optional<ImageData> CycloneReader::take_image(std::chrono::milliseconds timeout) {
  impl_->require(CycloneType::kImage);
  std::optional<ImageData> out;
  impl_->take_one(timeout, [&out](const void* s) { out = convert(*static_cast<const sensor_msgs_msg_Image*>(s)); });
  return out;
}

std::optional<ImuData> CycloneReader::take_imu(std::chrono::milliseconds timeout) {
  impl_->require(CycloneType::kImu);
  std::optional<ImuData> out;
  impl_->take_one(timeout, [&out](const void* s) { out = convert(*static_cast<const sensor_msgs_msg_Imu*>(s)); });
  return out;
}

}  // namespace cornfusion::interop::cyclone
