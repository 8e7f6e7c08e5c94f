#include "replay_server/replay_log.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <algorithm>
#include <filesystem>
#include <map>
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
        Index(e.offset, reader.offset() - e.offset, batch);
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
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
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
  Index(end_, static_cast<int64_t>(event_.size()), batch);
  end_ += static_cast<int64_t>(event_.size());
  ++next_number_;
  // The periodic sync (without durable acks) only narrows the power-loss
  // window: the batch is written either way, and acknowledged.
  if (const int64_t now = NowMs(); sync_interval_ms_ > 0 && now - last_sync_ms_ >= sync_interval_ms_) (void)Sync();
  return Status::Ok();
}

void ReplayLog::Index(int64_t offset, int64_t bytes, const ddpgfd_msgs::transition_batch_t& batch) {
  entries_.push_back({offset, bytes, batch.num_transitions, batch.actor_id, batch.stream_id, batch.seq});
}

StatusOr<bool> ReplayLog::CompactIfLarge(int64_t keep_transitions, int64_t min_bytes) {
  if (end_ < min_bytes || end_ < next_check_ || entries_.empty()) return false;
  // Scanning is O(kept events): not again until the file has grown by an eighth.
  next_check_ = end_ + std::max<int64_t>(end_ / 8, 1 << 16);
  // The newest events holding keep_transitions: [first, end).
  size_t first = entries_.size();
  int64_t held = 0;
  while (first > 0 && held < keep_transitions) held += entries_[--first].transitions;
  const int64_t from = entries_[first].offset;
  if (first == 0 || from < end_ - from) return false;  // the old part is not yet the larger
  // Streams with nothing left among them keep their last seq in an empty batch.
  std::map<std::pair<int32_t, int64_t>, int64_t> last_seq;
  for (size_t i = 0; i < first; ++i) {
    const Entry& e = entries_[i];
    int64_t& seq = last_seq.try_emplace({e.actor_id, e.stream_id}, e.seq).first->second;
    seq = std::max(seq, e.seq);
  }
  for (size_t i = first; i < entries_.size(); ++i) last_seq.erase({entries_[i].actor_id, entries_[i].stream_id});

  const std::string tmp = path_ + ".tmp";
  const int out = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (out < 0) return Status::Error(Status::Code::kIoError, "cannot compact " + path_ + ": " + ErrnoText(errno));
  auto write_all = [out](const uint8_t* data, size_t size) {
    while (size > 0) {
      const ssize_t n = ::write(out, data, size);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) return false;
      data += n;
      size -= static_cast<size_t>(n);
    }
    return true;
  };
  std::deque<Entry> kept;
  int64_t offset = 0, number = 0;
  bool ok = true;
  for (const auto& [stream, seq] : last_seq) {
    ddpgfd_msgs::transition_batch_t mark{};
    mark.utime = NowUtime();
    mark.actor_id = stream.first;
    mark.stream_id = stream.second;
    mark.seq = seq;
    mark.first_unacked_seq = seq;
    const int size = mark.getEncodedSize();
    data_.resize(static_cast<size_t>(size));
    mark.encode(data_.data(), 0, size);
    event_.clear();
    EncodeLcmEvent(number++, mark.utime, kChannel, data_.data(), size, &event_);
    ok = ok && write_all(event_.data(), event_.size());
    kept.push_back({offset, static_cast<int64_t>(event_.size()), 0, mark.actor_id, mark.stream_id, mark.seq});
    offset += static_cast<int64_t>(event_.size());
  }
  // The newest events as they are (their LCM event numbers too).
  std::vector<uint8_t> buffer(1 << 20);
  for (int64_t at = from; ok && at < end_;) {
    const ssize_t n = ::pread(fd_, buffer.data(), static_cast<size_t>(std::min<int64_t>(end_ - at, 1 << 20)), at);
    if (n < 0 && errno == EINTR) continue;
    ok = n > 0 && write_all(buffer.data(), static_cast<size_t>(n));
    at += std::max<ssize_t>(n, 0);
  }
  for (size_t i = first; i < entries_.size(); ++i) {
    Entry e = entries_[i];
    e.offset = e.offset - from + offset;
    kept.push_back(e);
  }
  const int err = errno;
  ok = ok && fdatasync(out) == 0;
  ::close(out);
  if (ok) ok = ::rename(tmp.c_str(), path_.c_str()) == 0;
  if (!ok) {
    ::unlink(tmp.c_str());
    return Status::Error(Status::Code::kIoError, "cannot compact " + path_ + ": " + ErrnoText(errno ? errno : err) +
                                                     " (the log stays as it was)");
  }
  // The rename is durable once the directory is.
  const std::string dir = std::filesystem::path(path_).parent_path().string();
  if (const int d = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC); d >= 0) {
    fsync(d);
    ::close(d);
  }
  const int reopened = ::open(path_.c_str(), O_RDWR | O_APPEND | O_CLOEXEC);
  if (reopened < 0) {
    return Status::Error(Status::Code::kIoError, "cannot reopen " + path_ + " after compacting: " + ErrnoText(errno));
  }
  ::close(fd_);
  fd_ = reopened;
  entries_ = std::move(kept);
  end_ = offset + (end_ - from);
  next_check_ = end_ + std::max<int64_t>(end_ / 8, 1 << 16);  // from the new size, or the bound drifts up
  ++compactions_;
  return true;
}

Status ReplayLog::Sync() {
  last_sync_ms_ = NowMs();
  ++syncs_;
  if (fdatasync(fd_) != 0) {
    return Status::Error(Status::Code::kIoError, "cannot sync " + path_ + " to disk: " + ErrnoText(errno));
  }
  return Status::Ok();
}

}  // namespace ddpgfd::replay
