// Fast DDS 2.9 behind DdsParticipant. See DESIGN §2 for the facts this relies on.
#include "dds.hpp"

#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <stdexcept>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/attributes/ServerAttributes.h>
#include <fastdds/rtps/common/InstanceHandle.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

#include "cornfusion/runtime/shm_cleanup.hpp"

namespace cornfusion::runtime::detail {
namespace {

namespace dds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;
using eprosima::fastrtps::rtps::IPLocator;

std::string prefix_text(const rtps::GuidPrefix_t& p) {
  std::ostringstream os;
  os << p;
  return os.str();
}

rtps::Locator_t udp_locator(const std::string& address, uint32_t port = 0) {
  rtps::Locator_t l;
  l.kind = LOCATOR_KIND_UDPv4;
  if (!IPLocator::setIPv4(l, address)) throw std::runtime_error("invalid IPv4 address '" + address + "'");
  l.port = port;
  return l;
}

template <typename QosT>
void apply_common(QosT& q, const Qos& qos) {
  q.reliability().kind =
      qos.reliability == Qos::Reliability::kReliable ? dds::RELIABLE_RELIABILITY_QOS : dds::BEST_EFFORT_RELIABILITY_QOS;
  q.history().kind = qos.history == Qos::History::kKeepAll ? dds::KEEP_ALL_HISTORY_QOS : dds::KEEP_LAST_HISTORY_QOS;
  q.history().depth = static_cast<int32_t>(qos.depth == 0 ? 1 : qos.depth);
  q.durability().kind = qos.durability == Qos::Durability::kTransientLocal ? dds::TRANSIENT_LOCAL_DURABILITY_QOS
                                                                          : dds::VOLATILE_DURABILITY_QOS;
  if (qos.deadline_s) q.deadline().period = eprosima::fastrtps::Duration_t(*qos.deadline_s);
  q.data_sharing().off();
  q.endpoint().history_memory_policy = rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;
}

Qos from_rtps(const eprosima::fastrtps::ReliabilityQosPolicy& r, const eprosima::fastrtps::DurabilityQosPolicy& d) {
  Qos q;
  q.reliability = r.kind == dds::RELIABLE_RELIABILITY_QOS ? Qos::Reliability::kReliable : Qos::Reliability::kBestEffort;
  q.durability = d.kind == dds::TRANSIENT_LOCAL_DURABILITY_QOS ? Qos::Durability::kTransientLocal : Qos::Durability::kVolatile;
  return q;
}

}  // namespace

struct DdsParticipant::Impl : public dds::DomainParticipantListener {
  Logger logger;
  dds::DomainParticipant* participant = nullptr;
  dds::Publisher* publisher = nullptr;
  dds::Subscriber* subscriber = nullptr;
  rtps::GuidPrefix_t own_prefix;
  std::mutex mutex;
  std::map<std::string, dds::TypeSupport> types;  // by DDS type name
  std::map<std::string, dds::Topic*> topics;      // by DDS topic name
  std::map<rtps::GUID_t, DiscoveredEndpoint> discovered;
  EventCallback on_event;
  std::atomic<uint64_t> own_dropped{0};

  explicit Impl(Logger l) : logger(std::move(l)) {}

  void event(const std::string& topic, const std::string& text) {
    EventCallback cb;
    {
      std::lock_guard<std::mutex> lock(mutex);
      cb = on_event;
    }
    if (cb) cb(topic, text);
  }

  dds::TypeSupport type_support(const TypeInfo& type) {
    std::lock_guard<std::mutex> lock(mutex);
    auto it = types.find(type.dds_name);
    if (it != types.end()) return it->second;
    dds::TypeSupport ts(type.create_type_support());
    if (ts.register_type(participant, type.dds_name) != ReturnCode_t::RETCODE_OK) {
      throw std::runtime_error(std::string("cannot register DDS type ") + type.dds_name);
    }
    types.emplace(type.dds_name, ts);
    return ts;
  }

  dds::Topic* topic(const std::string& name, const TypeInfo& type) {
    type_support(type);
    std::lock_guard<std::mutex> lock(mutex);
    auto it = topics.find(name);
    if (it != topics.end()) {
      if (it->second->get_type_name() != type.dds_name) {
        throw std::invalid_argument("DDS topic " + name + " already has type " + it->second->get_type_name());
      }
      return it->second;
    }
    dds::Topic* t = participant->create_topic(name, type.dds_name, dds::TOPIC_QOS_DEFAULT);
    if (!t) throw std::runtime_error("cannot create DDS topic " + name);
    topics.emplace(name, t);
    return t;
  }

  // Discovery of other participants' endpoints (for the graph check and `corn topic`).
  void on_publisher_discovery(dds::DomainParticipant*, rtps::WriterDiscoveryInfo&& info) override {
    const auto& d = info.info;
    if (d.guid().guidPrefix == own_prefix) return;
    std::lock_guard<std::mutex> lock(mutex);
    if (info.status == rtps::WriterDiscoveryInfo::REMOVED_WRITER) {
      discovered.erase(d.guid());
    } else {
      discovered[d.guid()] = DiscoveredEndpoint{d.topicName().to_string(), d.typeName().to_string(), true,
                                                prefix_text(d.guid().guidPrefix),
                                                from_rtps(d.m_qos.m_reliability, d.m_qos.m_durability)};
    }
  }

  void on_subscriber_discovery(dds::DomainParticipant*, rtps::ReaderDiscoveryInfo&& info) override {
    const auto& d = info.info;
    if (d.guid().guidPrefix == own_prefix) return;
    std::lock_guard<std::mutex> lock(mutex);
    if (info.status == rtps::ReaderDiscoveryInfo::REMOVED_READER) {
      discovered.erase(d.guid());
    } else {
      discovered[d.guid()] = DiscoveredEndpoint{d.topicName().to_string(), d.typeName().to_string(), false,
                                                prefix_text(d.guid().guidPrefix),
                                                from_rtps(d.m_qos.m_reliability, d.m_qos.m_durability)};
    }
  }

  void on_participant_discovery(dds::DomainParticipant*, rtps::ParticipantDiscoveryInfo&& info) override {
    if (info.status == rtps::ParticipantDiscoveryInfo::REMOVED_PARTICIPANT ||
        info.status == rtps::ParticipantDiscoveryInfo::DROPPED_PARTICIPANT) {
      const auto prefix = info.info.m_guid.guidPrefix;
      std::lock_guard<std::mutex> lock(mutex);
      for (auto it = discovered.begin(); it != discovered.end();) {
        it = it->first.guidPrefix == prefix ? discovered.erase(it) : std::next(it);
      }
    }
  }
};

namespace {

class Writer final : public DdsWriter, public dds::DataWriterListener {
 public:
  Writer(DdsParticipant::Impl& p, const std::string& topic_name) : p_(p), topic_(topic_name) {}
  ~Writer() override {
    if (writer_) p_.publisher->delete_datawriter(writer_);
  }
  void attach(dds::DataWriter* w) { writer_ = w; }

  std::size_t remote_readers() const override { return remote_count_.load(); }

  bool write(const void* sample) override { return writer_->write(const_cast<void*>(sample)); }

  void on_publication_matched(dds::DataWriter*, const dds::PublicationMatchedStatus& s) override {
    const rtps::GUID_t guid = rtps::iHandle2GUID(s.last_subscription_handle);
    if (guid.guidPrefix == p_.own_prefix) return;  // our own reader: served in-process
    std::lock_guard<std::mutex> lock(mutex_);
    if (s.current_count_change > 0) remote_.insert(guid);
    else if (s.current_count_change < 0) remote_.erase(guid);
    remote_count_.store(remote_.size());
  }

  void on_offered_incompatible_qos(dds::DataWriter*, const dds::OfferedIncompatibleQosStatus& s) override {
    p_.event(topic_, "a subscriber requests QoS this publisher cannot offer (policy id " +
                         std::to_string(s.last_policy_id) + ", " + std::to_string(s.total_count) + " so far)");
  }

  void on_offered_deadline_missed(dds::DataWriter*, const dds::OfferedDeadlineMissedStatus& s) override {
    p_.event(topic_, "publisher missed its deadline (" + std::to_string(s.total_count) + " so far)");
  }

 private:
  DdsParticipant::Impl& p_;
  std::string topic_;
  dds::DataWriter* writer_ = nullptr;
  std::mutex mutex_;
  std::set<rtps::GUID_t> remote_;
  std::atomic<std::size_t> remote_count_{0};
};

class Reader final : public DdsReader, public dds::DataReaderListener {
 public:
  Reader(DdsParticipant::Impl& p, const std::string& topic_name, dds::TypeSupport type,
         DdsParticipant::SampleCallback cb)
      : p_(p), topic_(topic_name), type_(std::move(type)), on_sample_(std::move(cb)) {}
  ~Reader() override {
    if (reader_) {
      reader_->set_listener(nullptr);
      p_.subscriber->delete_datareader(reader_);
    }
  }
  void attach(dds::DataReader* r) { reader_ = r; }

  void on_data_available(dds::DataReader* reader) override {
    for (;;) {
      void* data = type_.create_data();
      dds::SampleInfo info;
      if (reader->take_next_sample(data, &info) != ReturnCode_t::RETCODE_OK) {
        type_.delete_data(data);
        return;
      }
      if (!info.valid_data) {
        type_.delete_data(data);
        continue;
      }
      if (info.sample_identity.writer_guid().guidPrefix == p_.own_prefix) {
        // Written by this process: local subscribers already got the very object.
        ++p_.own_dropped;
        type_.delete_data(data);
        continue;
      }
      dds::TypeSupport keep = type_;
      std::shared_ptr<void> sample(data, [keep](void* d) mutable { keep.delete_data(d); });
      on_sample_(std::move(sample));
    }
  }

  void on_requested_incompatible_qos(dds::DataReader*, const dds::RequestedIncompatibleQosStatus& s) override {
    p_.event(topic_, "a publisher offers QoS this subscriber cannot accept (policy id " +
                         std::to_string(s.last_policy_id) + ", " + std::to_string(s.total_count) + " so far)");
  }

  void on_requested_deadline_missed(dds::DataReader*, const dds::RequestedDeadlineMissedStatus& s) override {
    p_.event(topic_, "no sample within the deadline (" + std::to_string(s.total_count) + " so far)");
  }

  void on_sample_lost(dds::DataReader*, const dds::SampleLostStatus& s) override {
    p_.event(topic_, "DDS lost samples (" + std::to_string(s.total_count) + " so far)");
  }

 private:
  DdsParticipant::Impl& p_;
  std::string topic_;
  dds::TypeSupport type_;
  DdsParticipant::SampleCallback on_sample_;
  dds::DataReader* reader_ = nullptr;
};

}  // namespace

DdsParticipant::DdsParticipant(const DdsOptions& options, const std::string& process_name, Logger logger)
    : impl_(std::make_unique<Impl>(std::move(logger))) {
  dds::DomainParticipantQos pqos = dds::PARTICIPANT_QOS_DEFAULT;
  pqos.name(process_name);
  auto& transport = pqos.transport();
  transport.use_builtin_transports = false;
  if (options.transport == DdsOptions::Transport::kShmUdp) {
    // Segments that processes which died left in /dev/shm (64 MB of RAM each): once per process, before
    // this one adds its own.
    static std::once_flag cleaned;
    std::call_once(cleaned, [this] {
      const StaleShmSegments stale = remove_stale_shm_segments();
      if (stale.removed > 0)
        impl_->logger.info("removed " + std::to_string(stale.removed) + " stale Fast DDS shared-memory segment(s) (" +
                           std::to_string(stale.bytes >> 20) + " MB) that processes which died had left in /dev/shm");
    });
    auto shm = std::make_shared<eprosima::fastdds::rtps::SharedMemTransportDescriptor>();
    shm->segment_size(options.shm_segment_mb * 1024u * 1024u);
    transport.user_transports.push_back(shm);
  }
  auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
  // Unicast discovery sends announcements to the well-known ports of participant ids
  // 0..maxInitialPeersRange-1 on each peer; Fast DDS's default of 4 loses the fifth process of a
  // domain on one host (e.g. a 4-process graph plus `corn topic list`).
  udp->maxInitialPeersRange = 32;
  auto& builtin = pqos.wire_protocol().builtin;
  switch (options.discovery) {
    case DdsOptions::Discovery::kLocalhost:
      // Unicast discovery on loopback only: no multicast, nothing leaves the machine.
      udp->interfaceWhiteList = {"127.0.0.1"};
      builtin.metatrafficUnicastLocatorList.push_back(udp_locator("127.0.0.1"));
      builtin.initialPeersList.push_back(udp_locator("127.0.0.1"));
      break;
    case DdsOptions::Discovery::kPeers:
      if (options.initial_peers.empty()) throw std::runtime_error("dds discovery 'peers' needs initial_peers");
      udp->interfaceWhiteList = options.interfaces;
      for (const auto& a : options.interfaces) builtin.metatrafficUnicastLocatorList.push_back(udp_locator(a));
      if (options.interfaces.empty()) builtin.metatrafficUnicastLocatorList.push_back(udp_locator("0.0.0.0"));
      for (const auto& peer : options.initial_peers) builtin.initialPeersList.push_back(udp_locator(peer));
      break;
    case DdsOptions::Discovery::kMulticast:
      udp->interfaceWhiteList = options.interfaces;
      for (const auto& peer : options.initial_peers) builtin.initialPeersList.push_back(udp_locator(peer));
      break;
    case DdsOptions::Discovery::kServer: {
      const auto colon = options.discovery_server.rfind(':');
      if (colon == std::string::npos) throw std::runtime_error("dds discovery_server must be 'ip:port'");
      udp->interfaceWhiteList = options.interfaces;
      eprosima::fastdds::rtps::RemoteServerAttributes server;
      eprosima::fastdds::rtps::get_server_client_default_guidPrefix(0, server.guidPrefix);
      server.metatrafficUnicastLocatorList.push_back(
          udp_locator(options.discovery_server.substr(0, colon),
                      static_cast<uint32_t>(std::stoul(options.discovery_server.substr(colon + 1)))));
      builtin.discovery_config.discoveryProtocol = rtps::DiscoveryProtocol_t::CLIENT;
      builtin.discovery_config.m_DiscoveryServers.push_back(server);
      break;
    }
  }
  transport.user_transports.push_back(udp);

  auto* factory = dds::DomainParticipantFactory::get_instance();
  impl_->participant = factory->create_participant(options.domain_id, pqos, impl_.get(), dds::StatusMask::none());
  if (!impl_->participant) {
    throw std::runtime_error("cannot create the DDS participant on domain " + std::to_string(options.domain_id));
  }
  impl_->own_prefix = impl_->participant->guid().guidPrefix;
  impl_->publisher = impl_->participant->create_publisher(dds::PUBLISHER_QOS_DEFAULT);
  impl_->subscriber = impl_->participant->create_subscriber(dds::SUBSCRIBER_QOS_DEFAULT);
  if (!impl_->publisher || !impl_->subscriber) throw std::runtime_error("cannot create DDS publisher/subscriber");
}

DdsParticipant::~DdsParticipant() {
  if (!impl_->participant) return;
  impl_->participant->set_listener(nullptr);
  impl_->participant->delete_contained_entities();
  dds::DomainParticipantFactory::get_instance()->delete_participant(impl_->participant);
}

std::unique_ptr<DdsWriter> DdsParticipant::create_writer(const std::string& dds_topic, const TypeInfo& type,
                                                         const Qos& qos) {
  dds::Topic* topic = impl_->topic(dds_topic, type);
  dds::DataWriterQos wq = dds::DATAWRITER_QOS_DEFAULT;
  apply_common(wq, qos);
  auto w = std::make_unique<Writer>(*impl_, dds_topic);
  dds::DataWriter* writer = impl_->publisher->create_datawriter(topic, wq, w.get(), dds::StatusMask::all());
  if (!writer) throw std::runtime_error("cannot create a DDS writer on " + dds_topic);
  w->attach(writer);
  return w;
}

std::unique_ptr<DdsReader> DdsParticipant::create_reader(const std::string& dds_topic, const TypeInfo& type,
                                                         const Qos& qos, SampleCallback on_sample) {
  dds::Topic* topic = impl_->topic(dds_topic, type);
  dds::DataReaderQos rq = dds::DATAREADER_QOS_DEFAULT;
  apply_common(rq, qos);
  auto r = std::make_unique<Reader>(*impl_, dds_topic, impl_->type_support(type), std::move(on_sample));
  dds::DataReader* reader = impl_->subscriber->create_datareader(topic, rq, r.get(), dds::StatusMask::all());
  if (!reader) throw std::runtime_error("cannot create a DDS reader on " + dds_topic);
  r->attach(reader);
  return r;
}

void DdsParticipant::set_event_callback(EventCallback cb) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  impl_->on_event = std::move(cb);
}

std::vector<DiscoveredEndpoint> DdsParticipant::discovered() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  std::vector<DiscoveredEndpoint> out;
  for (const auto& [guid, e] : impl_->discovered) out.push_back(e);
  return out;
}

std::string DdsParticipant::guid_prefix() const { return prefix_text(impl_->own_prefix); }
uint64_t DdsParticipant::own_samples_dropped() const { return impl_->own_dropped.load(); }

}  // namespace cornfusion::runtime::detail
