#include "omnidp/robot/dds_wire.hpp"

#include <arpa/inet.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

#include <cmath>
#include <ctime>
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
#include <map>
#include <mutex>
#include <set>

#include "dds_convert.hpp"
#include "omnidp/clock.hpp"
#include "omnidp/robot/crc.hpp"
#include "omnidp/robot/net_interfaces.hpp"
#include "omnidp/robot/robot_state.hpp"
#include "omnidp_msgsPubSubTypes.h"
#include "sensor_msgsPubSubTypes.h"
#include "unitree_apiPubSubTypes.h"
#include "unitree_hgPubSubTypes.h"

namespace omnidp::robot {

namespace dds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

void DdsOptions::validate() const {
  if (domain_id < 0 || domain_id > 232) throw std::invalid_argument("domain_id must be in 0..232");
  for (const auto& p : peers) {
    in_addr a{};
    if (inet_pton(AF_INET, p.c_str(), &a) != 1)
      throw std::invalid_argument("peers: '" + p + "' is not an IPv4 address");
  }
}

namespace {

using hg_low_state = unitree_hg::msg::dds_::LowState_;
using hg_low_cmd = unitree_hg::msg::dds_::LowCmd_;
using hg_hand_state = unitree_hg::msg::dds_::HandState_;
using hg_hand_cmd = unitree_hg::msg::dds_::HandCmd_;
using ros_cloud = sensor_msgs::msg::dds_::PointCloud2_;
using our_loco = omnidp::msg::dds_::LocoCommand_;

// Which generated type and PubSubType belong to each plain message.
template <typename Plain>
struct Wire;
template <>
struct Wire<LowState> {
  using Dds = hg_low_state;
  using Type = unitree_hg::msg::dds_::LowState_PubSubType;
};
template <>
struct Wire<LowCommand> {
  using Dds = hg_low_cmd;
  using Type = unitree_hg::msg::dds_::LowCmd_PubSubType;
};
template <>
struct Wire<HandState> {
  using Dds = hg_hand_state;
  using Type = unitree_hg::msg::dds_::HandState_PubSubType;
};
template <>
struct Wire<HandCommand> {
  using Dds = hg_hand_cmd;
  using Type = unitree_hg::msg::dds_::HandCmd_PubSubType;
};
template <>
struct Wire<PointCloud2> {
  using Dds = ros_cloud;
  using Type = sensor_msgs::msg::dds_::PointCloud2_PubSubType;
};
template <>
struct Wire<LocoCommandMessage> {
  using Dds = our_loco;
  using Type = omnidp::msg::dds_::LocoCommand_PubSubType;
};

template <>
struct Wire<ApiRequest> {
  using Dds = unitree_api::msg::dds_::Request_;
  using Type = unitree_api::msg::dds_::Request_PubSubType;
};
template <>
struct Wire<ApiResponse> {
  using Dds = unitree_api::msg::dds_::Response_;
  using Type = unitree_api::msg::dds_::Response_PubSubType;
};

// The CRC of a received LowCmd_/LowState_: right, absent (0, as Unitree's arm_sdk example
// sends it) or wrong. Messages without a CRC field are kRight.
enum class Crc { kRight, kAbsent, kWrong };
template <typename M>
Crc crc_of(const M& m) {
  if (m.crc == compute_crc(m)) return Crc::kRight;
  return m.crc == 0 ? Crc::kAbsent : Crc::kWrong;
}

// Receive-side content checks: nullopt = deliver (the CRC is judged apart, per topic).
std::optional<std::string> receive_check(const LowState& m, Crc& crc) {
  crc = crc_of(m);
  return check_low_state(m);
}
std::optional<std::string> receive_check(const LowCommand& m, Crc& crc) {
  crc = crc_of(m);
  return check_low_command(m);
}
std::optional<std::string> receive_check(const HandState& m, Crc&) { return check_hand_state(m); }
std::optional<std::string> receive_check(const HandCommand& m, Crc&) {
  return check_hand_command(m);
}
std::optional<std::string> receive_check(const PointCloud2&, Crc&) { return std::nullopt; }
std::optional<std::string> receive_check(const LocoCommandMessage& m, Crc&) {
  if (!std::isfinite(m.vx) || !std::isfinite(m.vy) || !std::isfinite(m.dyaw) ||
      !std::isfinite(m.height))
    return "non-finite locomotion command";
  return std::nullopt;
}

std::optional<std::string> receive_check(const ApiRequest&, Crc&) { return std::nullopt; }
std::optional<std::string> receive_check(const ApiResponse&, Crc&) { return std::nullopt; }

// Send-side checks.
std::optional<std::string> send_check(const LowState& m) { return check_low_state(m); }
std::optional<std::string> send_check(const LowCommand& m) { return check_low_command(m); }
std::optional<std::string> send_check(const HandState& m) { return check_hand_state(m); }
std::optional<std::string> send_check(const HandCommand& m) { return check_hand_command(m); }
std::optional<std::string> send_check(const PointCloud2& m) {
  if (m.data.size() < static_cast<size_t>(m.row_step) * m.height)
    return "data shorter than row_step * height";
  return std::nullopt;
}
std::optional<std::string> send_check(const LocoCommandMessage& m) {
  Crc unused = Crc::kRight;
  return receive_check(m, unused);
}

std::optional<std::string> send_check(const ApiRequest&) { return std::nullopt; }
std::optional<std::string> send_check(const ApiResponse&) { return std::nullopt; }

class ReaderBase : public dds::DataReaderListener {
 public:
  ~ReaderBase() override = default;
  dds::DataReader* reader = nullptr;
};

}  // namespace

struct DdsWire::Impl {
  DdsOptions options;
  std::string address;
  dds::DomainParticipant* participant = nullptr;
  int participant_id = -1;  // ours, in participant_ids while the participant lives
  dds::Publisher* publisher = nullptr;
  dds::Subscriber* subscriber = nullptr;
  std::map<std::string, dds::TypeSupport> types;
  std::map<std::string, dds::Topic*> topics;
  std::map<std::string, dds::DataWriter*> writers;
  std::vector<std::unique_ptr<ReaderBase>> readers;
  // Three locks, none held while Fast DDS creates a reader or writer: it then matches the new
  // entity with the participant's local ones under *their* locks, and a listener thread inside
  // such a reader's callback may be waiting for one of ours (the simulator answering an API
  // request in its callback while its own thread made its first rt/dex3 writer: a deadlock, seen
  // in omnidp eval). `entities` for types, topics and the reader list (held across the short
  // register_type / create_topic calls only), `writers_mutex` for the writer map, `mutex` for the
  // counters (taken by listener threads).
  std::mutex entities;
  std::mutex writers_mutex;
  mutable std::mutex mutex;
  std::map<std::string, TopicStats> stats;
  // Writers of other participants per topic, from discovery (by GUID, whether or not we read
  // the topic): counted from what discovery hands over by value, not from matched-status deltas.
  std::map<std::string, std::set<eprosima::fastrtps::rtps::GUID_t>> other_writers;

  struct ParticipantListener : dds::DomainParticipantListener {
    Impl* impl = nullptr;
    void on_publisher_discovery(dds::DomainParticipant* p,
                                eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override {
      using Status = eprosima::fastrtps::rtps::WriterDiscoveryInfo::DISCOVERY_STATUS;
      const auto& guid = info.info.guid();
      if (guid.guidPrefix == p->guid().guidPrefix) return;  // ours
      const std::string topic = info.info.topicName().c_str();
      std::lock_guard lock(impl->mutex);
      if (info.status == Status::DISCOVERED_WRITER) impl->other_writers[topic].insert(guid);
      if (info.status == Status::REMOVED_WRITER) impl->other_writers[topic].erase(guid);
    }
    void on_participant_discovery(
        dds::DomainParticipant*,
        eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
      using Status = eprosima::fastrtps::rtps::ParticipantDiscoveryInfo::DISCOVERY_STATUS;
      if (info.status != Status::REMOVED_PARTICIPANT && info.status != Status::DROPPED_PARTICIPANT)
        return;
      const auto prefix =
          info.info.m_guid.guidPrefix;  // gone (or its lease ran out): all its writers
      std::lock_guard lock(impl->mutex);
      for (auto& [topic, guids] : impl->other_writers)
        std::erase_if(guids, [&](const auto& g) { return g.guidPrefix == prefix; });
    }
  };
  ParticipantListener participant_listener;

  // Publication-matched counts for writers.
  struct WriterListener : dds::DataWriterListener {
    Impl* impl;
    std::string topic;
    void on_publication_matched(dds::DataWriter*, const dds::PublicationMatchedStatus& s) override {
      std::lock_guard lock(impl->mutex);
      impl->stats[topic].matched_readers = s.current_count;
    }
  };
  std::vector<std::unique_ptr<WriterListener>> writer_listeners;

  template <typename Plain>
  dds::Topic* topic_for(const std::string& name) {
    using W = Wire<Plain>;
    dds::TypeSupport type(new typename W::Type());
    const std::string type_name = type.get_type_name();
    if (!types.count(type_name)) {
      if (type.register_type(participant) != ReturnCode_t::RETCODE_OK)
        throw DdsError("DDS: cannot register type " + type_name);
      types.emplace(type_name, type);
    }
    auto it = topics.find(name);
    if (it != topics.end()) {
      if (it->second->get_type_name() != type_name)
        throw DdsError("DDS topic " + name + " is already used with type " +
                       it->second->get_type_name());
      return it->second;
    }
    dds::Topic* t = participant->create_topic(name, type_name, dds::TOPIC_QOS_DEFAULT);
    if (!t) throw DdsError("DDS: cannot create topic " + name + " (" + type_name + ")");
    topics.emplace(name, t);
    return t;
  }

  template <typename Plain>
  void subscribe(const std::string& name, Handler<Plain> handler) {
    struct Reader : ReaderBase {
      Impl* impl;
      std::string topic;
      bool crc_required = true;
      Handler<Plain> handler;
      void on_data_available(dds::DataReader* r) override {
        typename Wire<Plain>::Dds sample;
        dds::SampleInfo info;
        while (r->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
          if (!info.valid_data) continue;
          const int64_t t = host_time_ns();
          Plain msg;
          detail::to_plain(sample, msg);
          Crc crc = Crc::kRight;
          const auto problem = receive_check(msg, crc);
          {
            std::lock_guard lock(impl->mutex);
            TopicStats& s = impl->stats[topic];
            if (crc != Crc::kRight && crc_required) {
              s.dropped_crc++;
              s.last_problem = crc == Crc::kAbsent ? "no CRC (crc = 0)" : "CRC mismatch";
              continue;
            }
            if (problem) {
              s.dropped_invalid++;
              s.last_problem = *problem;
              continue;
            }
            if (crc == Crc::kAbsent) s.crc_absent++;  // delivered, as the robot takes them
            if (crc == Crc::kWrong) s.crc_bad++;
            s.received++;
          }
          if (handler) handler(msg, t);
        }
      }
      void on_subscription_matched(dds::DataReader*,
                                   const dds::SubscriptionMatchedStatus& s) override {
        std::lock_guard lock(impl->mutex);
        impl->stats[topic].matched_writers = s.current_count;
      }
    };
    {
      std::lock_guard stats_lock(mutex);
      stats[name];
    }
    dds::Topic* t = nullptr;
    {
      std::lock_guard lock(entities);
      t = topic_for<Plain>(name);
    }
    auto r = std::make_unique<Reader>();
    r->impl = this;
    r->topic = name;
    // The G1 checks the CRC of rt/lowcmd (it drives every motor, legs included) and not that of
    // rt/arm_sdk: Unitree's own arm example sends crc = 0 there (docs/dds.md).
    r->crc_required = name != topic::kArmSdk;
    r->handler = std::move(handler);
    dds::DataReaderQos qos = dds::DATAREADER_QOS_DEFAULT;
    // Best effort matches both reliable and best-effort writers (unitree_sdk2's default reader).
    qos.reliability().kind = dds::BEST_EFFORT_RELIABILITY_QOS;
    qos.history().kind = dds::KEEP_LAST_HISTORY_QOS;
    qos.history().depth = 16;
    qos.data_sharing().off();  // see the participant's transports below
    r->reader = subscriber->create_datareader(t, qos, r.get(), dds::StatusMask::all());
    if (!r->reader) throw DdsError("DDS: cannot create reader for " + name);
    std::lock_guard lock(entities);
    readers.push_back(std::move(r));
  }

  template <typename Plain>
  bool send(const std::string& name, const Plain& msg, bool checked) {
    if (checked) {
      if (auto problem = send_check(msg)) {
        std::lock_guard lock(mutex);
        TopicStats& s = stats[name];
        s.rejected++;
        s.last_problem = *problem;
        return false;
      }
    }
    dds::DataWriter* w = writer_for<Plain>(name);
    typename Wire<Plain>::Dds sample;
    detail::to_dds(msg, sample);
    const bool ok = w->write(&sample);
    std::lock_guard lock(mutex);
    TopicStats& s = stats[name];
    if (ok) {
      s.published++;
    } else {
      s.rejected++;
      s.last_problem = "DataWriter::write failed";
    }
    return ok;
  }

  // The topic's writer, created on first use (outside our locks: see `entities`). Two threads
  // publishing a topic's first sample at once may both create one: the first kept wins.
  template <typename Plain>
  dds::DataWriter* writer_for(const std::string& name) {
    {
      std::lock_guard lock(writers_mutex);
      if (auto it = writers.find(name); it != writers.end()) return it->second;
    }
    dds::Topic* t = nullptr;
    {
      std::lock_guard lock(entities);
      t = topic_for<Plain>(name);
    }
    auto l = std::make_unique<WriterListener>();
    l->impl = this;
    l->topic = name;
    dds::DataWriterQos qos = dds::DATAWRITER_QOS_DEFAULT;  // reliable, keep last 1
    qos.history().kind = dds::KEEP_LAST_HISTORY_QOS;
    qos.history().depth = 1;
    qos.data_sharing().off();  // see the participant's transports below
    dds::DataWriter* w = publisher->create_datawriter(t, qos, l.get(), dds::StatusMask::all());
    if (!w) throw DdsError("DDS: cannot create writer for " + name);
    dds::DataWriter* kept = nullptr;
    {
      std::lock_guard lock(writers_mutex);
      auto [it, inserted] = writers.emplace(name, w);
      kept = it->second;
      if (inserted) writer_listeners.push_back(std::move(l));
    }
    if (kept != w) publisher->delete_datawriter(w);  // its listener `l` outlives it
    return kept;
  }
};

namespace {
// Participant ids in use by this process. Debian's Fast DDS 2.9 numbers a process's participants
// 0, 1, 2, ... and never reuses a number, while unicast discovery (loopback has no multicast)
// only looks for ids 0..maxInitialPeersRange-1 at each peer: a process that makes participants
// again and again (omnidp generate and eval: a simulator, a recorder and a session per episode)
// ran out after 20 and its new participants never found each other ("no robot state ... within
// 5 s" at the 8th episode). Newer Fast DDS picks the smallest free id itself; this does the same.
std::mutex participant_ids_mutex;
std::set<int> participant_ids;
constexpr int kMaxParticipantId = 120;
}  // namespace

DdsWire::DdsWire(const DdsOptions& options) : impl_(std::make_unique<Impl>()) {
  options.validate();
  Impl& m = *impl_;
  m.options = options;
  dds::DomainParticipantQos qos;
  qos.name(options.participant_name);
  // UDPv4 only: no shared-memory transport and no data sharing (set on every reader and
  // writer). Both put locks in /dev/shm that a process killed with SIGKILL can leave held,
  // after which the peers' writes block for good: one `kill -9` of a recorder froze the
  // simulator's whole loop, and every killed process left its segments behind. A robot
  // toolkit's processes get killed; loopback UDP carries these rates with room to spare.
  auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
  udp->maxInitialPeersRange = 20;  // reach participant ids 0..19 of each peer (CycloneDDS too)
  udp->sendBufferSize = 4 << 20;   // the kernel caps these at net.core.{w,r}mem_max
  udp->receiveBufferSize = 4 << 20;
  if (!options.iface.empty()) {
    try {
      m.address = resolve_interface(options.iface);
    } catch (const std::invalid_argument& e) {
      throw DdsError(std::string("DDS: ") + e.what());
    }
    udp->interfaceWhiteList.push_back(m.address);  // that interface only, no other NICs
  }
  qos.transport().user_transports.push_back(udp);
  qos.transport().use_builtin_transports = false;
  std::vector<std::string> peers = options.peers;
  // Loopback has no multicast: discovery needs a unicast peer.
  if (m.address.rfind("127.", 0) == 0) peers.push_back(m.address);
  for (const auto& p : peers) {
    eprosima::fastrtps::rtps::Locator_t loc;
    eprosima::fastrtps::rtps::IPLocator::setIPv4(loc, p);
    qos.wire_protocol().builtin.initialPeersList.push_back(loc);
  }
  // Announce every 0.5 s (default 3 s): a participant that joins after another one's initial
  // announcements learns of it only from the next periodic one, which cost the first seconds
  // of a recording.
  auto& discovery = qos.wire_protocol().builtin.discovery_config;
  discovery.leaseDuration_announcementperiod = eprosima::fastrtps::Duration_t(0, 500'000'000);
  discovery.initial_announcements.count = 10;
  discovery.initial_announcements.period = eprosima::fastrtps::Duration_t(0, 50'000'000);
  m.participant_listener.impl = &m;
  {
    std::lock_guard lock(participant_ids_mutex);
    for (int id = 0; id < kMaxParticipantId && !m.participant; ++id) {
      if (participant_ids.count(id)) continue;
      qos.wire_protocol().participant_id = id;
      m.participant = dds::DomainParticipantFactory::get_instance()->create_participant(
          options.domain_id, qos, &m.participant_listener, dds::StatusMask::none());
      if (m.participant) {
        m.participant_id = id;
        participant_ids.insert(id);
      }
    }
  }
  if (!m.participant)
    throw DdsError("DDS: cannot create a participant on domain " +
                   std::to_string(options.domain_id) + " (interface " + options.iface + ")");
  m.publisher = m.participant->create_publisher(dds::PUBLISHER_QOS_DEFAULT);
  m.subscriber = m.participant->create_subscriber(dds::SUBSCRIBER_QOS_DEFAULT);
  if (!m.publisher || !m.subscriber) throw DdsError("DDS: cannot create publisher/subscriber");
}

DdsWire::~DdsWire() {
  Impl& m = *impl_;
  if (!m.participant) return;
  m.participant->set_listener(nullptr);
  // Readers first, so no callback runs while the rest goes away.
  for (auto& r : m.readers) {
    r->reader->set_listener(nullptr);
    m.subscriber->delete_datareader(r->reader);
  }
  for (auto& [name, w] : m.writers) m.publisher->delete_datawriter(w);
  m.participant->delete_contained_entities();
  dds::DomainParticipantFactory::get_instance()->delete_participant(m.participant);
  std::lock_guard lock(participant_ids_mutex);
  participant_ids.erase(m.participant_id);
}

void DdsWire::on_low_state(const std::string& t, Handler<LowState> h) {
  impl_->subscribe<LowState>(t, std::move(h));
}
void DdsWire::on_low_command(const std::string& t, Handler<LowCommand> h) {
  impl_->subscribe<LowCommand>(t, std::move(h));
}
void DdsWire::on_hand_state(const std::string& t, Handler<HandState> h) {
  impl_->subscribe<HandState>(t, std::move(h));
}
void DdsWire::on_hand_command(const std::string& t, Handler<HandCommand> h) {
  impl_->subscribe<HandCommand>(t, std::move(h));
}
void DdsWire::on_point_cloud(const std::string& t, Handler<PointCloud2> h) {
  impl_->subscribe<PointCloud2>(t, std::move(h));
}
void DdsWire::on_loco_command(const std::string& t, Handler<LocoCommandMessage> h) {
  impl_->subscribe<LocoCommandMessage>(t, std::move(h));
}

void DdsWire::on_api_request(const std::string& t, Handler<ApiRequest> h) {
  impl_->subscribe<ApiRequest>(t, std::move(h));
}
void DdsWire::on_api_response(const std::string& t, Handler<ApiResponse> h) {
  impl_->subscribe<ApiResponse>(t, std::move(h));
}

void DdsWire::advertise_api_request(const std::string& t) { impl_->writer_for<ApiRequest>(t); }
void DdsWire::advertise_api_response(const std::string& t) { impl_->writer_for<ApiResponse>(t); }
void DdsWire::advertise_low_command(const std::string& t) { impl_->writer_for<LowCommand>(t); }
void DdsWire::advertise_hand_command(const std::string& t) { impl_->writer_for<HandCommand>(t); }
void DdsWire::advertise_loco_command(const std::string& t) {
  impl_->writer_for<LocoCommandMessage>(t);
}

bool DdsWire::publish(const std::string& t, const LowCommand& msg) {
  LowCommand m = msg;
  m.crc = compute_crc(m);
  return impl_->send(t, m, true);
}
bool DdsWire::publish(const std::string& t, const LowState& msg) {
  LowState m = msg;
  m.crc = compute_crc(m);
  return impl_->send(t, m, true);
}
bool DdsWire::publish(const std::string& t, const HandCommand& msg) {
  return impl_->send(t, msg, true);
}
bool DdsWire::publish(const std::string& t, const HandState& msg) {
  return impl_->send(t, msg, true);
}
bool DdsWire::publish(const std::string& t, const PointCloud2& msg) {
  return impl_->send(t, msg, true);
}
bool DdsWire::publish(const std::string& t, const LocoCommandMessage& msg) {
  return impl_->send(t, msg, true);
}
bool DdsWire::publish(const std::string& t, const ApiRequest& msg) {
  return impl_->send(t, msg, true);
}
bool DdsWire::publish(const std::string& t, const ApiResponse& msg) {
  return impl_->send(t, msg, true);
}
bool DdsWire::publish_unchecked(const std::string& t, const LowState& msg) {
  return impl_->send(t, msg, false);
}

TopicStats DdsWire::stats(const std::string& t) const {
  std::lock_guard lock(impl_->mutex);
  auto it = impl_->stats.find(t);
  TopicStats s = it == impl_->stats.end() ? TopicStats{} : it->second;
  auto w = impl_->other_writers.find(t);
  s.other_writers = w == impl_->other_writers.end() ? 0 : static_cast<int>(w->second.size());
  return s;
}

const DdsOptions& DdsWire::options() const { return impl_->options; }
const std::string& DdsWire::interface_address() const { return impl_->address; }

}  // namespace omnidp::robot
