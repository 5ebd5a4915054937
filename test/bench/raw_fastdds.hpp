// Raw Fast DDS ping/pong endpoints for the transport benchmark: the baseline our runtime is
// compared with. Same participant setup as the runtime's defaults (shared memory with a 64 MB
// segment + UDP, unicast discovery on 127.0.0.1) and the same QoS, but no runtime in between.
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <string>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

#include "cornfusion/runtime/qos.hpp"
#include "sensor_msgs/msg/PointCloud2PubSubTypes.h"

namespace cornfusion::bench {

namespace dds = eprosima::fastdds::dds;

/// The QoS of every endpoint in the benchmark: reliable, keep-all, volatile (lossless bursts).
inline runtime::Qos keep_all() {
  runtime::Qos q;
  q.history = runtime::Qos::History::kKeepAll;
  return q;
}

/// A participant with one writer on `out` and one reader on `in` (PointCloud2, reliable keep-all).
class RawEndpoint : public dds::DataReaderListener, public dds::DataWriterListener {
 public:
  using OnSample = std::function<void(const sensor_msgs::msg::PointCloud2&)>;

  RawEndpoint(uint32_t domain, const std::string& out, const std::string& in, OnSample on_sample)
      : on_sample_(std::move(on_sample)) {
    dds::DomainParticipantQos pqos = dds::PARTICIPANT_QOS_DEFAULT;
    pqos.transport().use_builtin_transports = false;
    auto shm = std::make_shared<eprosima::fastdds::rtps::SharedMemTransportDescriptor>();
    shm->segment_size(64u * 1024u * 1024u);
    pqos.transport().user_transports.push_back(shm);
    auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
    udp->interfaceWhiteList = {"127.0.0.1"};
    pqos.transport().user_transports.push_back(udp);
    eprosima::fastrtps::rtps::Locator_t loc;
    eprosima::fastrtps::rtps::IPLocator::setIPv4(loc, "127.0.0.1");
    loc.port = 0;
    pqos.wire_protocol().builtin.metatrafficUnicastLocatorList.push_back(loc);
    pqos.wire_protocol().builtin.initialPeersList.push_back(loc);
    participant_ = dds::DomainParticipantFactory::get_instance()->create_participant(domain, pqos);
    type_.register_type(participant_);
    auto* pub = participant_->create_publisher(dds::PUBLISHER_QOS_DEFAULT);
    auto* sub = participant_->create_subscriber(dds::SUBSCRIBER_QOS_DEFAULT);
    auto* tout = participant_->create_topic(out, type_.get_type_name(), dds::TOPIC_QOS_DEFAULT);
    auto* tin = participant_->create_topic(in, type_.get_type_name(), dds::TOPIC_QOS_DEFAULT);
    dds::DataWriterQos wq = dds::DATAWRITER_QOS_DEFAULT;
    wq.reliability().kind = dds::RELIABLE_RELIABILITY_QOS;
    wq.history().kind = dds::KEEP_ALL_HISTORY_QOS;
    wq.data_sharing().off();
    wq.endpoint().history_memory_policy = eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;
    writer_ = pub->create_datawriter(tout, wq, this);
    dds::DataReaderQos rq = dds::DATAREADER_QOS_DEFAULT;
    rq.reliability().kind = dds::RELIABLE_RELIABILITY_QOS;
    rq.history().kind = dds::KEEP_ALL_HISTORY_QOS;
    rq.data_sharing().off();
    rq.endpoint().history_memory_policy = eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;
    reader_ = sub->create_datareader(tin, rq, this);
  }

  ~RawEndpoint() override {
    reader_->set_listener(nullptr);
    participant_->delete_contained_entities();
    dds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }

  bool write(const sensor_msgs::msg::PointCloud2& m) { return writer_->write(const_cast<sensor_msgs::msg::PointCloud2*>(&m)); }
  int matched_readers() const { return matched_.load(); }

  void on_data_available(dds::DataReader* reader) override {
    dds::SampleInfo info;
    while (reader->take_next_sample(&sample_, &info) == ReturnCode_t::RETCODE_OK) {
      if (info.valid_data) on_sample_(sample_);
    }
  }
  void on_publication_matched(dds::DataWriter*, const dds::PublicationMatchedStatus& s) override {
    matched_.store(s.current_count);
  }

 private:
  OnSample on_sample_;
  dds::TypeSupport type_{new sensor_msgs::msg::PointCloud2PubSubType()};
  dds::DomainParticipant* participant_ = nullptr;
  dds::DataWriter* writer_ = nullptr;
  dds::DataReader* reader_ = nullptr;
  sensor_msgs::msg::PointCloud2 sample_;
  std::atomic<int> matched_{0};
};

}  // namespace cornfusion::bench
