#include "replay_server/replay_log.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <filesystem>
#include <system_error>

#include "common/error.h"
#include "common/lcm_event_log.h"
#include "common/time.h"
#include "lcmtypes/message_checks.h"

namespace ddpgfd::replay {

namespace {

constexpr const char* kChannel = "TRANSITIONS";

int64_t NowMs() { return NowUtime() / 1000; }

std::string ErrnoText(int err) { return std::error_code(err, std::generic_category()).message(); }

bool DecodeBatch(const LcmEventLogReader::Event& e, ddpgfd_msgs::transition_batch_t* batch) {
  const auto size = static_cast<int>(e.data.size());
  return lcmtypes::CheckEncoded<ddpgfd_msgs::transition_batch_t>(e.data.data(), e.data.size()) ==
             lcmtypes::CheckResult::kOk &&
         batch->decode(e.data.data(), 0, size) == size;
}

}  // namespace

ReplayLog::ReplayLog(const std::string& path,
                     const std::function<void(const ddpgfd_msgs::transition_batch_t&)>& on_batch,
                     int64_t sync_interval_ms)
    : path_(path), sync_interval_ms_(sync_interval_ms) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(path, ec)) {
    if (!fs::is_regular_file(path, ec)) throw StartupError("replay log: " + path + " is not a regular file");
    LcmEventLogReader reader(path);
    LcmEventLogReader::Event e;
    int64_t damage_start = -1;  // where the damaged region being skipped began
    bool first = true;
    while (true) {
      const LcmEventLogReader::Result r = reader.Next(&e);
      if (r == LcmEventLogReader::Result::kEnd) break;
      ddpgfd_msgs::transition_batch_t batch;
      if (r == LcmEventLogReader::Result::kEvent && e.channel == kChannel && DecodeBatch(e, &batch)) {
        if (damage_start >= 0) {
          skipped_bytes_ += e.offset - damage_start;
          ++damaged_regions_;
          damage_start = -1;
        }
        on_batch(batch);
        ++restored_batches_;
        end_ = reader.offset();
        next_number_ = e.number + 1;
        first = false;
        continue;
      }
      if (r == LcmEventLogReader::Result::kEvent) {
        // A whole event on another channel at the start: some other log.
        if (first && e.channel != kChannel) {
          throw StartupError("replay log: " + path + " starts with an event on " + e.channel + ", not " + kChannel +
                             ": not a replay log");
        }
        if (damage_start < 0) damage_start = e.offset;  // framed, but not a batch: damage
        first = false;
        continue;
      }
      // No event here (a bad sync word or length): skip to the next sync word.
      if (damage_start < 0) damage_start = reader.offset();
      first = false;
      if (!reader.SkipToNextSync()) break;
    }
    const auto size = static_cast<int64_t>(fs::file_size(path));
    if (size > end_) {
      // Damage to the end (a write a crash interrupted): nothing was acknowledged for it.
      torn_bytes_ = size - end_;
      fs::resize_file(path, static_cast<uintmax_t>(end_), ec);
      if (ec) throw StartupError("replay log: cannot cut the torn end of " + path + ": " + ec.message());
    }
  } else if (path.find('/') != std::string::npos) {
    fs::create_directories(fs::path(path).parent_path(), ec);
    if (ec) throw StartupError("replay log: cannot create the directory of " + path + ": " + ec.message());
  }
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd_ < 0) throw StartupError("replay log: cannot open " + path + " for appending: " + ErrnoText(errno));
  last_sync_ms_ = NowMs();
}

ReplayLog::~ReplayLog() {
  if (fd_ >= 0) {
    fdatasync(fd_);
    ::close(fd_);
  }
}

Status ReplayLog::Append(const ddpgfd_msgs::transition_batch_t& batch) {
  const int size = batch.getEncodedSize();
  data_.resize(static_cast<size_t>(size));
  if (batch.encode(data_.data(), 0, size) != size) return Status::Invalid("the batch does not encode");
  event_.clear();
  EncodeLcmEvent(next_number_, NowUtime(), kChannel, data_.data(), size, &event_);
  size_t done = 0;
  while (done < event_.size()) {
    const ssize_t n = ::write(fd_, event_.data() + done, event_.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int err = n < 0 ? errno : ENOSPC;
      ++failed_appends_;
      // Cut back to the last whole event, so nothing torn stays between events.
      const bool cut = ::ftruncate(fd_, end_) == 0;
      return Status::Error(Status::Code::kIoError, "cannot append to " + path_ + ": " + ErrnoText(err) +
                                                       (cut ? " (cut back to the last whole event)"
                                                            : " (and cannot cut the partial event off: " +
                                                                  ErrnoText(errno) + ")"));
    }
    done += static_cast<size_t>(n);
  }
  end_ += static_cast<int64_t>(event_.size());
  ++next_number_;
  if (const int64_t now = NowMs(); now - last_sync_ms_ >= sync_interval_ms_) {
    fdatasync(fd_);
    last_sync_ms_ = now;
  }
  return Status::Ok();
}

}  // namespace ddpgfd::replay
