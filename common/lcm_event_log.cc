#include "common/lcm_event_log.h"

#include <algorithm>
#include <cerrno>
#include <system_error>

#include "common/error.h"

namespace ddpgfd {

namespace {

uint64_t BigEndian(const uint8_t* p, int bytes) {
  uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) v = (v << 8) | p[i];
  return v;
}

void PutBigEndian(uint64_t v, int bytes, std::vector<uint8_t>* out) {
  for (int i = bytes - 1; i >= 0; --i) out->push_back(static_cast<uint8_t>(v >> (8 * i)));
}

constexpr uint8_t kSyncBytes[4] = {0xED, 0xA1, 0xDA, 0x01};

}  // namespace

LcmEventLogReader::LcmEventLogReader(const std::string& path) : path_(path) {
  file_ = std::fopen(path.c_str(), "rb");
  if (file_ == nullptr) throw StartupError("cannot open " + path + ": " + std::generic_category().message(errno));
  if (std::fseek(file_, 0, SEEK_END) != 0 || (size_ = std::ftell(file_)) < 0 || std::fseek(file_, 0, SEEK_SET) != 0) {
    std::fclose(file_);
    throw StartupError("cannot read " + path + " (not a regular file?)");
  }
}

LcmEventLogReader::~LcmEventLogReader() {
  if (file_ != nullptr) std::fclose(file_);
}

LcmEventLogReader::Result LcmEventLogReader::Next(Event* event) {
  if (done_) return last_;
  auto finish = [&](Result r) {
    done_ = true;
    last_ = r;
    return r;
  };
  const int64_t left = size_ - offset_;
  if (left == 0) return finish(Result::kEnd);
  uint8_t header[kHeaderBytes];
  const auto got = static_cast<int64_t>(std::fread(header, 1, static_cast<size_t>(std::min(left, kHeaderBytes)), file_));
  // What there is of the sync word must be the sync word: else this is no event (junk, not a log).
  for (int64_t i = 0; i < std::min<int64_t>(got, 4); ++i) {
    if (header[i] != kSyncBytes[i]) return finish(Result::kCorrupt);
  }
  if (got < kHeaderBytes) return finish(Result::kTruncated);
  const auto channel_len = static_cast<int64_t>(static_cast<int32_t>(BigEndian(header + 20, 4)));
  const auto data_len = static_cast<int64_t>(static_cast<int32_t>(BigEndian(header + 24, 4)));
  if (channel_len <= 0 || channel_len > kMaxChannelBytes || data_len < 0) return finish(Result::kCorrupt);
  // Checked against the file before a byte is allocated.
  if (kHeaderBytes + channel_len + data_len > left) return finish(Result::kTruncated);
  event->number = static_cast<int64_t>(BigEndian(header + 4, 8));
  event->utime = static_cast<int64_t>(BigEndian(header + 12, 8));
  event->offset = offset_;
  event->channel.resize(static_cast<size_t>(channel_len));
  event->data.resize(static_cast<size_t>(data_len));
  if (std::fread(event->channel.data(), 1, event->channel.size(), file_) != event->channel.size() ||
      std::fread(event->data.data(), 1, event->data.size(), file_) != event->data.size()) {
    return finish(Result::kTruncated);
  }
  offset_ += kHeaderBytes + channel_len + data_len;
  return Result::kEvent;
}

// A linear scan in 64 KiB blocks; a sync word may straddle two blocks, so
// each block after the first starts 3 bytes early.
bool LcmEventLogReader::SkipToNextSync() {
  int64_t from = offset_ + 1;
  std::vector<uint8_t> block(size_t{64} * 1024);
  while (from + 4 <= size_) {
    if (std::fseek(file_, from, SEEK_SET) != 0) break;
    const int64_t want = std::min<int64_t>(static_cast<int64_t>(block.size()), size_ - from);
    const auto got = static_cast<int64_t>(std::fread(block.data(), 1, static_cast<size_t>(want), file_));
    if (got < 4) break;
    const uint8_t* begin = block.data();
    const uint8_t* end = begin + got;
    const uint8_t* hit = std::search(begin, end, std::begin(kSyncBytes), std::end(kSyncBytes));
    if (hit != end) {
      offset_ = from + (hit - begin);
      done_ = false;
      return std::fseek(file_, offset_, SEEK_SET) == 0;
    }
    from += got - 3;
  }
  offset_ = size_;
  done_ = true;
  last_ = Result::kEnd;
  return false;
}

void EncodeLcmEvent(int64_t number, int64_t utime, const std::string& channel, const uint8_t* data, int32_t size,
                    std::vector<uint8_t>* out) {
  out->insert(out->end(), std::begin(kSyncBytes), std::end(kSyncBytes));
  PutBigEndian(static_cast<uint64_t>(number), 8, out);
  PutBigEndian(static_cast<uint64_t>(utime), 8, out);
  PutBigEndian(static_cast<uint32_t>(channel.size()), 4, out);
  PutBigEndian(static_cast<uint32_t>(size), 4, out);
  out->insert(out->end(), channel.begin(), channel.end());
  out->insert(out->end(), data, data + size);
}

}  // namespace ddpgfd
