#include "replay_server/replay_log.h"

#include <cerrno>
#include <system_error>

#include <unistd.h>

#include <filesystem>
#include <memory>

#include "common/error.h"
#include "common/time.h"
#include "lcmtypes/message_checks.h"

namespace ddpgfd::replay {

namespace {

constexpr const char* kChannel = "TRANSITIONS";

struct EventFree {
  void operator()(lcm_eventlog_event_t* e) const { lcm_eventlog_free_event(e); }
};

int64_t NowMs() { return NowUtime() / 1000; }

}  // namespace

ReplayLog::ReplayLog(const std::string& path,
                     const std::function<void(const ddpgfd_msgs::transition_batch_t&)>& on_batch,
                     int64_t sync_interval_ms)
    : path_(path), sync_interval_ms_(sync_interval_ms) {
  namespace fs = std::filesystem;
  int64_t good_end = 0;
  if (fs::exists(path)) {
    lcm_eventlog_t* in = lcm_eventlog_create(path.c_str(), "r");
    if (in == nullptr) throw StartupError("replay log: cannot read " + path);
    while (true) {
      std::unique_ptr<lcm_eventlog_event_t, EventFree> event(lcm_eventlog_read_next_event(in));
      if (!event) break;
      const std::string where = path + ": event " + std::to_string(event->eventnum);
      if (std::string(event->channel, static_cast<size_t>(event->channellen)) != kChannel) {
        lcm_eventlog_destroy(in);
        throw StartupError(where + " is not on " + std::string(kChannel) + ": not a replay log");
      }
      const auto* data = static_cast<const uint8_t*>(event->data);
      ddpgfd_msgs::transition_batch_t batch;
      if (lcmtypes::CheckEncoded<ddpgfd_msgs::transition_batch_t>(data, static_cast<size_t>(event->datalen)) !=
              lcmtypes::CheckResult::kOk ||
          batch.decode(data, 0, event->datalen) < 0) {
        lcm_eventlog_destroy(in);
        throw StartupError(where + " is not a valid transition batch");
      }
      on_batch(batch);
      ++restored_batches_;
      good_end = static_cast<int64_t>(std::ftell(in->f));
    }
    lcm_eventlog_destroy(in);
    const auto size = static_cast<int64_t>(fs::file_size(path));
    if (size > good_end) {
      // A write the crash interrupted: nothing was acknowledged for it.
      torn_bytes_ = size - good_end;
      fs::resize_file(path, static_cast<uintmax_t>(good_end));
    }
  } else if (path.find('/') != std::string::npos) {
    fs::create_directories(fs::path(path).parent_path());
  }
  log_ = lcm_eventlog_create(path.c_str(), "a");
  if (log_ == nullptr) throw StartupError("replay log: cannot open " + path + " for appending");
  last_sync_ms_ = NowMs();
}

ReplayLog::~ReplayLog() {
  if (log_ != nullptr) {
    std::fflush(log_->f);
    fdatasync(fileno(log_->f));
    lcm_eventlog_destroy(log_);
  }
}

Status ReplayLog::Append(const ddpgfd_msgs::transition_batch_t& batch) {
  const int size = batch.getEncodedSize();
  buffer_.resize(static_cast<size_t>(size));
  if (batch.encode(buffer_.data(), 0, size) != size) return Status::Invalid("the batch does not encode");
  lcm_eventlog_event_t event{};
  event.timestamp = NowUtime();
  event.channellen = static_cast<int32_t>(std::char_traits<char>::length(kChannel));
  event.datalen = size;
  event.channel = const_cast<char*>(kChannel);
  event.data = buffer_.data();
  if (lcm_eventlog_write_event(log_, &event) != 0 || std::fflush(log_->f) != 0) {
    return Status::Error(Status::Code::kIoError, "cannot append to " + path_ + ": " + std::error_code(errno, std::generic_category()).message());
  }
  if (const int64_t now = NowMs(); now - last_sync_ms_ >= sync_interval_ms_) {
    fdatasync(fileno(log_->f));
    last_sync_ms_ = now;
  }
  return Status::Ok();
}

}  // namespace ddpgfd::replay
