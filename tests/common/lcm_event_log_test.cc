// LcmEventLogReader: events as LCM's own writer wrote them come back byte for
// byte; a truncated file, a header whose data length runs past the end (the
// 0x7fffffff that crashes lcm_eventlog_read_next_event), junk instead of a
// sync word and a negative length are reported, never a crash or a huge
// allocation.
#include "common/lcm_event_log.h"

#include <gtest/gtest.h>
#include <lcm/eventlog.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "common/error.h"

namespace ddpgfd {
namespace {

namespace fs = std::filesystem;
using Result = LcmEventLogReader::Result;

class LcmEventLogTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("ddpgfd-eventlog-" + std::to_string(getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }

  // Two events through LCM's writer: ("A", 3 bytes, t=100) and ("BB", 0 bytes, t=200).
  std::string WriteTwoEvents() {
    const std::string path = Path("two.lcmlog");
    lcm_eventlog_t* log = lcm_eventlog_create(path.c_str(), "w");
    uint8_t data[3] = {1, 2, 3};
    char a[] = "A", bb[] = "BB";
    lcm_eventlog_event_t e1{0, 100, 1, 3, a, data};
    lcm_eventlog_event_t e2{0, 200, 2, 0, bb, data};
    lcm_eventlog_write_event(log, &e1);
    lcm_eventlog_write_event(log, &e2);
    lcm_eventlog_destroy(log);
    return path;
  }
  static std::vector<uint8_t> Read(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  }
  static void Write(const std::string& path, const std::vector<uint8_t>& bytes) {
    std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  }

  fs::path dir_;
};

TEST_F(LcmEventLogTest, ReadsWhatLcmWrote) {
  const std::string path = WriteTwoEvents();
  // 28 header bytes + channel + data per event: (28 + 1 + 3) + (28 + 2 + 0) = 62.
  ASSERT_EQ(fs::file_size(path), 62u);
  LcmEventLogReader reader(path);
  LcmEventLogReader::Event e;
  ASSERT_EQ(reader.Next(&e), Result::kEvent);
  EXPECT_EQ(e.channel, "A");
  EXPECT_EQ(e.utime, 100);
  EXPECT_EQ(e.offset, 0);
  EXPECT_EQ(e.data, (std::vector<uint8_t>{1, 2, 3}));
  ASSERT_EQ(reader.Next(&e), Result::kEvent);
  EXPECT_EQ(e.channel, "BB");
  EXPECT_EQ(e.utime, 200);
  EXPECT_EQ(e.offset, 32);
  EXPECT_TRUE(e.data.empty());
  EXPECT_EQ(reader.Next(&e), Result::kEnd);
  EXPECT_EQ(reader.Next(&e), Result::kEnd);
}

TEST_F(LcmEventLogTest, TruncatedFileAndHugeLengthAreTruncatedNotACrash) {
  auto bytes = Read(WriteTwoEvents());
  // Cut in the middle of the second event's header.
  const std::string cut = Path("cut.lcmlog");
  Write(cut, std::vector<uint8_t>(bytes.begin(), bytes.begin() + 40));
  {
    LcmEventLogReader reader(cut);
    LcmEventLogReader::Event e;
    EXPECT_EQ(reader.Next(&e), Result::kEvent);
    EXPECT_EQ(reader.Next(&e), Result::kTruncated);
    EXPECT_EQ(reader.offset(), 32);
  }
  // The first event's data length set to 0x7fffffff (bytes 24..27 of its header).
  const std::string huge = Path("huge.lcmlog");
  bytes[24] = 0x7f;
  bytes[25] = bytes[26] = bytes[27] = 0xff;
  Write(huge, bytes);
  LcmEventLogReader reader(huge);
  LcmEventLogReader::Event e;
  EXPECT_EQ(reader.Next(&e), Result::kTruncated);
  EXPECT_EQ(reader.offset(), 0);
}

TEST_F(LcmEventLogTest, JunkAndNegativeLengthsAreCorrupt) {
  auto bytes = Read(WriteTwoEvents());
  auto junk = bytes;
  junk[32] ^= 0xff;  // the second event's sync word
  Write(Path("junk.lcmlog"), junk);
  {
    LcmEventLogReader reader(Path("junk.lcmlog"));
    LcmEventLogReader::Event e;
    EXPECT_EQ(reader.Next(&e), Result::kEvent);
    EXPECT_EQ(reader.Next(&e), Result::kCorrupt);
  }
  auto negative = bytes;
  negative[24] = 0xff;  // data length < 0
  Write(Path("negative.lcmlog"), negative);
  LcmEventLogReader reader(Path("negative.lcmlog"));
  LcmEventLogReader::Event e;
  EXPECT_EQ(reader.Next(&e), Result::kCorrupt);
}

TEST_F(LcmEventLogTest, AfterDamageTheNextSyncWordResumesReading) {
  auto bytes = Read(WriteTwoEvents());
  // Event one's data length claims 0x7fffffff; 5 junk bytes between the events.
  bytes[24] = 0x7f;
  bytes[25] = bytes[26] = bytes[27] = 0xff;
  bytes.insert(bytes.begin() + 32, {9, 9, 9, 9, 9});
  Write(Path("damaged.lcmlog"), bytes);
  LcmEventLogReader reader(Path("damaged.lcmlog"));
  LcmEventLogReader::Event e;
  ASSERT_EQ(reader.Next(&e), Result::kTruncated);
  ASSERT_TRUE(reader.SkipToNextSync());
  EXPECT_EQ(reader.offset(), 37);  // 32 bytes of event one + 5 of junk skipped
  ASSERT_EQ(reader.Next(&e), Result::kEvent);
  EXPECT_EQ(e.channel, "BB");
  EXPECT_EQ(e.offset, 37);
  EXPECT_EQ(reader.Next(&e), Result::kEnd);
  EXPECT_FALSE(reader.SkipToNextSync());
  EXPECT_EQ(reader.offset(), 67);
}

TEST_F(LcmEventLogTest, ASyncWordAcrossTwoScanBlocksIsFound) {
  // 64 KiB scan blocks: the sync word of the event after the junk starts 2
  // bytes before the first block's end (the scan starts at offset 1).
  const auto good = Read(WriteTwoEvents());
  std::vector<uint8_t> bytes(65'535, 0);
  bytes.insert(bytes.end(), good.begin() + 32, good.end());
  Write(Path("far.lcmlog"), bytes);
  LcmEventLogReader reader(Path("far.lcmlog"));
  LcmEventLogReader::Event e;
  ASSERT_EQ(reader.Next(&e), Result::kCorrupt);
  ASSERT_TRUE(reader.SkipToNextSync());
  EXPECT_EQ(reader.offset(), 65'535);
  ASSERT_EQ(reader.Next(&e), Result::kEvent);
  EXPECT_EQ(e.channel, "BB");
}

TEST_F(LcmEventLogTest, EncodedEventsAreTheBytesLcmWrites) {
  std::vector<uint8_t> bytes;
  const uint8_t data[3] = {1, 2, 3};
  EncodeLcmEvent(0, 100, "A", data, 3, &bytes);
  EncodeLcmEvent(1, 200, "BB", data, 0, &bytes);
  EXPECT_EQ(bytes, Read(WriteTwoEvents()));
}

TEST_F(LcmEventLogTest, MissingFileIsAStartupErrorAndEmptyFileIsEnd) {
  EXPECT_THROW(LcmEventLogReader(Path("missing.lcmlog")), StartupError);
  Write(Path("empty.lcmlog"), {});
  LcmEventLogReader reader(Path("empty.lcmlog"));
  LcmEventLogReader::Event e;
  EXPECT_EQ(reader.Next(&e), Result::kEnd);
}

}  // namespace
}  // namespace ddpgfd
