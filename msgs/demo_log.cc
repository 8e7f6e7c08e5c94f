#include "msgs/demo_log.h"

#include <lcm/eventlog.h>

#include <cstdio>
#include <filesystem>
#include <memory>

#include "msgs/episode_message.h"
#include "common/error.h"
#include "common/lcm_event_log.h"
#include "common/time.h"
#include "lcmtypes/ddpgfd_msgs/episode_report_t.hpp"
#include "lcmtypes/message_checks.h"

namespace ddpgfd::msgs {

namespace {

constexpr const char* kReportChannel = "EPISODE_REPORT";
constexpr const char* kTransitionsChannel = "TRANSITIONS";

struct LogCloser {
  void operator()(lcm_eventlog_t* log) const { lcm_eventlog_destroy(log); }
};

template <typename T>
void WriteEvent(lcm_eventlog_t* log, const char* channel, const T& message, int64_t utime, const std::string& path) {
  std::vector<uint8_t> bytes(static_cast<size_t>(message.getEncodedSize()));
  message.encode(bytes.data(), 0, static_cast<int>(bytes.size()));
  lcm_eventlog_event_t event{};
  event.timestamp = utime;
  event.channellen = static_cast<int32_t>(std::char_traits<char>::length(channel));
  event.datalen = static_cast<int32_t>(bytes.size());
  event.channel = const_cast<char*>(channel);
  event.data = bytes.data();
  if (lcm_eventlog_write_event(log, &event) != 0) throw StartupError("demos: cannot write " + path);
}

template <typename T>
T DecodeEvent(const std::vector<uint8_t>& bytes, const std::string& where) {
  const uint8_t* data = bytes.data();
  const auto check = lcmtypes::CheckEncoded<T>(data, bytes.size());
  if (check != lcmtypes::CheckResult::kOk) {
    throw StartupError(where + ": not a valid " + lcmtypes::FullTypeName<T>() + " (" + lcmtypes::ToString(check) + ")");
  }
  T message;
  if (message.decode(data, 0, static_cast<int>(bytes.size())) < 0) throw StartupError(where + ": " + lcmtypes::FullTypeName<T>() + " does not decode");
  return message;
}

}  // namespace

void WriteDemoLog(const std::string& path, const core::DemoSet& demos, int n, float gamma) {
  const std::string tmp = path + ".tmp";
  {
    std::unique_ptr<lcm_eventlog_t, LogCloser> log(lcm_eventlog_create(tmp.c_str(), "w"));
    if (!log) throw StartupError("demos: cannot create " + tmp);
    for (size_t i = 0; i < demos.episodes.size(); ++i) {
      const core::Episode& e = demos.episodes[i];
      const int64_t now = NowUtime();
      ddpgfd_msgs::episode_report_t report{};
      report.utime = now;
      report.seq = static_cast<int64_t>(i);
      report.actor_id = -1;
      report.episode_id = static_cast<int64_t>(i);
      report.task = demos.task;
      report.reward = "sparse";
      report.policy_version = -1;
      report.steps = static_cast<int32_t>(e.steps.size());
      for (const auto& s : e.steps) {
        report.sparse_return += s.r;
        report.shaped_return += s.shaped;
      }
      report.final_shaped = e.steps.empty() ? 0.0f : e.steps.back().shaped;
      report.success = e.terminated;
      report.steps_to_success = e.terminated ? report.steps : -1;
      WriteEvent(log.get(), kReportChannel, report, now, tmp);
      auto batch = EpisodeToBatch(e, n, gamma, /*is_demo=*/true, /*policy_version=*/-1, /*actor_id=*/-1,
                                         static_cast<int64_t>(i));
      batch.utime = now;
      batch.seq = static_cast<int64_t>(i);
      WriteEvent(log.get(), kTransitionsChannel, batch, now, tmp);
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw StartupError("demos: cannot rename " + tmp + " to " + path + ": " + ec.message());
}

core::DemoSet ReadDemoLog(const std::string& path, const std::string& expected_task) {
  std::error_code ec;
  (void)std::filesystem::file_size(path, ec);
  if (ec) throw StartupError("demos: cannot read " + path + ": " + ec.message());
  // Every length checked against the file before it is trusted (LCM's own
  // reader allocates and reads whatever an event header claims).
  LcmEventLogReader log(path);
  core::DemoSet set;
  bool have_report = false;
  ddpgfd_msgs::episode_report_t report;
  LcmEventLogReader::Event e;
  for (int64_t index = 0;; ++index) {
    const auto r = log.Next(&e);
    const std::string where = path + ": event " + std::to_string(index) + " (byte " + std::to_string(log.offset()) + ")";
    if (r == LcmEventLogReader::Result::kEnd) break;
    if (r == LcmEventLogReader::Result::kTruncated) throw StartupError(where + ": truncated (an event runs past the end of the file)");
    if (r == LcmEventLogReader::Result::kCorrupt) throw StartupError(where + ": not an LCM log, or junk before the event (corrupt log)");
    const std::string& channel = e.channel;
    if (channel == kReportChannel) {
      report = DecodeEvent<ddpgfd_msgs::episode_report_t>(e.data, where);
      if (set.task.empty()) set.task = report.task;
      if (report.task != set.task) throw StartupError(where + ": task '" + report.task + "' in a log of '" + set.task + "'");
      have_report = true;
    } else if (channel == kTransitionsChannel) {
      const auto batch = DecodeEvent<ddpgfd_msgs::transition_batch_t>(e.data, where);
      if (!have_report || report.episode_id != batch.episode_id) {
        throw StartupError(where + ": transitions without their episode report");
      }
      core::Episode episode;
      if (const Status s = BatchToEpisode(batch, &episode); !s.ok()) throw StartupError(where + ": " + s.message());
      for (const auto& t : batch.transitions) {
        if (!t.is_demo) throw StartupError(where + ": a transition that is not a demonstration");
      }
      if (report.steps != static_cast<int32_t>(episode.steps.size())) {
        throw StartupError(where + ": the report says " + std::to_string(report.steps) + " steps, the episode has " +
                           std::to_string(episode.steps.size()));
      }
      set.episodes.push_back(std::move(episode));
      have_report = false;
    } else {
      throw StartupError(std::string(where).append(": channel '").append(channel) +
                         "' does not belong in a demonstration log (foreign log?)");
    }
  }
  if (set.episodes.empty()) throw StartupError("demos: " + path + " holds no demonstrations");
  if (have_report) throw StartupError("demos: " + path + ": the last episode report has no transitions (truncated?)");
  if (!expected_task.empty() && set.task != expected_task) {
    throw StartupError("demos: " + path + " holds demonstrations of '" + set.task + "', not '" + expected_task + "'");
  }
  set.attempts = static_cast<int>(set.episodes.size());
  return set;
}

}  // namespace ddpgfd::msgs
