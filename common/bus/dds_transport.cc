#include "common/bus/dds_transport.h"

#include <dds/dds.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <map>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

#include "common/error.h"
#include "common/time.h"
#include "envelope.h"

namespace ddpgfd::bus {

namespace {

std::string DdsError(dds_return_t rc) { return dds_strretcode(rc); }

// The QoS of a channel's readers and writers (both sides must ask for the same).
dds_qos_t* MakeQos(const Qos& qos) {
  dds_qos_t* q = dds_create_qos();
  if (qos.reliability == Reliability::kReliable) {
    dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(qos.max_blocking_ms));
  } else {
    dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
  }
  dds_qset_durability(q, qos.durability == Durability::kTransientLocal ? DDS_DURABILITY_TRANSIENT_LOCAL
                                                                       : DDS_DURABILITY_VOLATILE);
  if (qos.history == History::kKeepAll) {
    dds_qset_history(q, DDS_HISTORY_KEEP_ALL, 0);
    // Bounded queues on both sides: a slow reader stops acknowledging, the
    // writer's queue fills and dds_write blocks — backpressure, not loss.
    dds_qset_resource_limits(q, qos.depth, DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);
  } else {
    dds_qset_history(q, DDS_HISTORY_KEEP_LAST, qos.depth);
  }
  return q;
}

class DdsWriter final : public RawWriter {
 public:
  DdsWriter(dds_entity_t writer, std::string channel, const Qos& qos)
      : writer_(writer), channel_(std::move(channel)), qos_(qos) {}

  ~DdsWriter() override {
    // Deleting a writer discards what readers have not acknowledged yet.
    if (qos_.reliability == Reliability::kReliable) {
      dds_wait_for_acks(writer_, DDS_MSECS(qos_.max_blocking_ms));
    }
    dds_delete(writer_);
  }

  Status Write(std::span<const uint8_t> payload) override {
    ddpgfd_dds_Envelope envelope{};
    envelope.publish_utime = NowUtime();
    envelope.payload._maximum = static_cast<uint32_t>(payload.size());
    envelope.payload._length = static_cast<uint32_t>(payload.size());
    // Serialised during dds_write; never freed through the envelope.
    envelope.payload._buffer = const_cast<uint8_t*>(payload.data());
    envelope.payload._release = false;
    const dds_return_t rc = dds_write(writer_, &envelope);
    if (rc == DDS_RETCODE_TIMEOUT) {
      return Status::Error(Status::Code::kTimeout, "DDS " + channel_ + ": reader queue full for " +
                                                       std::to_string(qos_.max_blocking_ms) + " ms");
    }
    if (rc != DDS_RETCODE_OK) {
      return Status::Error(Status::Code::kTransportError, "DDS " + channel_ + ": " + DdsError(rc));
    }
    return Status::Ok();
  }

  bool WaitForReaders(int32_t count, int64_t timeout_ms) override {
    const int64_t deadline = MonotonicNs() + timeout_ms * 1'000'000;
    while (true) {
      dds_publication_matched_status_t status{};
      if (dds_get_publication_matched_status(writer_, &status) == DDS_RETCODE_OK &&
          status.current_count >= static_cast<uint32_t>(count)) {
        return true;
      }
      if (MonotonicNs() >= deadline) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }

 private:
  dds_entity_t writer_;
  std::string channel_;
  Qos qos_;
};

class DdsSubscription final : public RawSubscription {
 public:
  DdsSubscription(dds_entity_t participant, dds_entity_t reader, RawHandler handler)
      : reader_(reader), handler_(std::move(handler)) {
    waitset_ = dds_create_waitset(participant);
    read_condition_ = dds_create_readcondition(reader_, DDS_ANY_STATE);
    wake_ = dds_create_guardcondition(participant);
    if (waitset_ < 0 || read_condition_ < 0 || wake_ < 0 ||
        dds_waitset_attach(waitset_, read_condition_, 0) < 0 || dds_waitset_attach(waitset_, wake_, 1) < 0) {
      Cleanup();
      throw StartupError("DDS: cannot set up a reader waitset");
    }
    thread_ = std::thread([this] { Loop(); });
  }

  ~DdsSubscription() override {
    stop_ = true;
    dds_set_guardcondition(wake_, true);
    if (thread_.joinable()) thread_.join();
    Cleanup();
  }

 private:
  void Cleanup() {
    if (waitset_ > 0) dds_delete(waitset_);
    if (wake_ > 0) dds_delete(wake_);
    dds_delete(reader_);  // deletes the read condition with it
  }

  void Loop() {
    constexpr int kMaxTake = 64;
    void* samples[kMaxTake];
    dds_sample_info_t infos[kMaxTake];
    dds_attach_t triggered[2];
    while (!stop_) {
      if (dds_waitset_wait(waitset_, triggered, 2, DDS_MSECS(500)) < 0) {
        spdlog::error("DDS: waitset failed; reader stopped");
        return;
      }
      while (!stop_) {
        samples[0] = nullptr;  // loan the samples from the reader
        const dds_return_t n = dds_take(reader_, samples, infos, kMaxTake, kMaxTake);
        if (n <= 0) break;
        for (int i = 0; i < n; ++i) {
          if (!infos[i].valid_data) continue;
          const auto* envelope = static_cast<const ddpgfd_dds_Envelope*>(samples[i]);
          handler_(std::span<const uint8_t>(envelope->payload._buffer, envelope->payload._length));
        }
        dds_return_loan(reader_, samples, n);
      }
    }
  }

  dds_entity_t reader_;
  dds_entity_t waitset_ = 0;
  dds_entity_t read_condition_ = 0;
  dds_entity_t wake_ = 0;
  RawHandler handler_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

// A domain made with dds_create_domain lives, threads and all, until it is
// deleted -- after its last participant is gone, and then until exit, where
// its receive threads ran into OpenSSL's atexit cleanup (a SIGSEGV at exit
// with DDS Security). Each transport holds a reference; the last deletes it.
struct DomainRefs {
  std::mutex mutex;
  std::map<int32_t, std::pair<dds_entity_t, int>> by_id;  // domain id -> (handle, transports)
};
DomainRefs& Domains() {
  static auto* domains = new DomainRefs;  // never destroyed: a transport may outlive static objects
  return *domains;
}

// True when the domain is this process's and counted (release it later).
bool AcquireDomain(int32_t domain_id, const std::string& config) {
  DomainRefs& d = Domains();
  std::lock_guard lock(d.mutex);
  if (auto it = d.by_id.find(domain_id); it != d.by_id.end()) {
    ++it->second.second;
    return true;
  }
  const dds_entity_t domain = dds_create_domain(static_cast<dds_domainid_t>(domain_id), config.c_str());
  if (domain == DDS_RETCODE_PRECONDITION_NOT_MET) return false;  // made outside the bus; not ours to delete
  if (domain < 0) throw StartupError("bus.dds_config: Cyclone DDS rejected the configuration: " + DdsError(domain));
  d.by_id.emplace(domain_id, std::make_pair(domain, 1));
  return true;
}

void ReleaseDomain(int32_t domain_id) {
  DomainRefs& d = Domains();
  std::lock_guard lock(d.mutex);
  auto it = d.by_id.find(domain_id);
  if (it == d.by_id.end() || --it->second.second > 0) return;
  dds_delete(it->second.first);
  d.by_id.erase(it);
}

}  // namespace

DdsTransport::DdsTransport(int32_t domain_id, const std::string& config, std::string security_role)
    : security_role_(std::move(security_role)), domain_id_(domain_id) {
  owns_domain_ = !config.empty() && AcquireDomain(domain_id, config);
  participant_ = dds_create_participant(static_cast<dds_domainid_t>(domain_id), nullptr, nullptr);
  if (participant_ < 0) {
    if (owns_domain_) ReleaseDomain(domain_id);
    throw StartupError("DDS: cannot create a participant in domain " + std::to_string(domain_id) + ": " +
                       DdsError(participant_) +
                       (security_role_.empty() ? " (check CYCLONEDDS_URI / bus.dds_config)"
                                               : " (check bus.dds_security: the " + security_role_ +
                                                     " certificate, key and signed documents, and their dates)"));
  }
}

DdsTransport::~DdsTransport() {
  dds_delete(participant_);
  if (owns_domain_) ReleaseDomain(domain_id_);
}

int32_t DdsTransport::TopicFor(const std::string& name, const char* use) {
  std::lock_guard lock(topics_mutex_);
  auto it = topics_.find(name);
  if (it != topics_.end()) return it->second;
  const dds_entity_t topic = dds_create_topic(participant_, &ddpgfd_dds_Envelope_desc, name.c_str(), nullptr, nullptr);
  if (topic == DDS_RETCODE_NOT_ALLOWED_BY_SECURITY) {  // the role may neither publish nor subscribe to it
    throw StartupError("DDS Security: role " + security_role_ + " may not " + use + " " + name + " (permissions.p7s)");
  }
  if (topic < 0) throw StartupError("DDS: cannot create topic " + name + ": " + DdsError(topic));
  topics_.emplace(name, topic);
  return topic;
}

std::unique_ptr<RawWriter> DdsTransport::CreateWriter(const ChannelSpec& spec) {
  dds_qos_t* qos = MakeQos(spec.qos);
  const dds_entity_t writer = dds_create_writer(participant_, TopicFor(spec.name, "publish"), qos, nullptr);
  dds_delete_qos(qos);
  if (writer == DDS_RETCODE_NOT_ALLOWED_BY_SECURITY) {
    throw StartupError("DDS Security: role " + security_role_ + " may not publish " + spec.name + " (permissions.p7s)");
  }
  if (writer < 0) throw StartupError("DDS: cannot create a writer on " + spec.name + ": " + DdsError(writer));
  return std::make_unique<DdsWriter>(writer, spec.name, spec.qos);
}

std::unique_ptr<RawSubscription> DdsTransport::Subscribe(const ChannelSpec& spec, RawHandler handler) {
  dds_qos_t* qos = MakeQos(spec.qos);
  const dds_entity_t reader = dds_create_reader(participant_, TopicFor(spec.name, "subscribe to"), qos, nullptr);
  dds_delete_qos(qos);
  if (reader == DDS_RETCODE_NOT_ALLOWED_BY_SECURITY) {
    throw StartupError("DDS Security: role " + security_role_ + " may not subscribe to " + spec.name + " (permissions.p7s)");
  }
  if (reader < 0) throw StartupError("DDS: cannot create a reader on " + spec.name + ": " + DdsError(reader));
  return std::make_unique<DdsSubscription>(participant_, reader, std::move(handler));
}

}  // namespace ddpgfd::bus
