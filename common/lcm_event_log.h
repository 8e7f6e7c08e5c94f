#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

namespace ddpgfd {

// Reads an LCM event log (the format of lcm-logger, lcm-logplayer and the
// project's demonstration logs) with every length checked against the file
// before anything is allocated or read: an event header claiming more bytes
// than the file has left is "truncated", never a huge allocation or a read
// past the end (LCM's own lcm_eventlog_read_next_event trusts the header).
// Junk instead of an event's sync word is "corrupt" (LCM's reader skips
// ahead to the next sync word and so silently loses events).
//
// Format, per event, big-endian: uint32 sync 0xEDA1DA01, int64 event
// number, int64 timestamp (us), int32 channel length, int32 data length,
// the channel (no terminator), the data.
class LcmEventLogReader {
 public:
  static constexpr uint32_t kSync = 0xEDA1DA01u;
  static constexpr int64_t kHeaderBytes = 4 + 8 + 8 + 4 + 4;
  static constexpr int32_t kMaxChannelBytes = 256;  // LCM_MAX_CHANNEL_NAME_LENGTH + margin

  struct Event {
    int64_t number = 0;
    int64_t utime = 0;   // the logger's timestamp
    int64_t offset = 0;  // of the event's first byte in the file
    std::string channel;
    std::vector<uint8_t> data;
  };
  enum class Result { kEvent, kEnd, kTruncated, kCorrupt };

  // Throws StartupError naming the file when it cannot be opened.
  explicit LcmEventLogReader(const std::string& path);
  ~LcmEventLogReader();
  LcmEventLogReader(const LcmEventLogReader&) = delete;
  LcmEventLogReader& operator=(const LcmEventLogReader&) = delete;

  // The next event, or the end, or what is wrong at offset(): kTruncated
  // (the file ends inside the event) or kCorrupt (no sync word, a negative
  // or oversized length). After anything but kEvent, Next keeps returning it.
  Result Next(Event* event);
  // After a failed Next: moves to the next sync word past the failed event's
  // first byte (a damaged region is skipped, the events after it are read
  // again) and returns true, or returns false at the end of the file. The
  // bytes between are the caller's to report: offset() before and after.
  bool SkipToNextSync();
  int64_t offset() const { return offset_; }  // where the next (or the failed) event starts
  int64_t file_size() const { return size_; }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::FILE* file_ = nullptr;
  int64_t size_ = 0, offset_ = 0;
  bool done_ = false;
  Result last_ = Result::kEnd;
};

// One event in the same format, appended to `out` (the writer's half: one
// write() of these bytes is the whole event, so a failed write can be cut
// off at the event's first byte).
void EncodeLcmEvent(int64_t number, int64_t utime, const std::string& channel, const uint8_t* data, int32_t size,
                    std::vector<uint8_t>* out);

}  // namespace ddpgfd
