#include "tools/robot/scene_tool.h"

#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <thread>

#include "common/error.h"
#include "common/process/signal_wait.h"
#include "common/time.h"
#include "msgs/robot_bus_auth.h"
#include "msgs/robot_bus_endpoint.h"

namespace ddpgfd::robot_tools {

using ddpgfd_msgs::scene_reset_t;
using ddpgfd_msgs::scene_state_t;

std::array<double, 7> CheckedScenePose(std::array<double, 7> p, const std::string& what) {
  for (double v : p) {
    if (!std::isfinite(v)) throw StartupError(what + ": seven finite numbers x y z qw qx qy qz");
  }
  if (std::hypot(p[0], p[1], p[2]) > 3.0) throw StartupError(what + ": the socket is more than 3 m from the base");
  const double n = std::sqrt(p[3] * p[3] + p[4] * p[4] + p[5] * p[5] + p[6] * p[6]);
  if (n < 1e-6) throw StartupError(what + ": the quaternion is zero");
  for (size_t i = 3; i < 7; ++i) p[i] /= n;
  return p;
}

namespace {

std::optional<std::array<double, 7>> ParsePose(const std::string& line) {
  std::istringstream in(line);
  std::array<double, 7> p{};
  for (double& v : p) {
    if (!(in >> v)) return std::nullopt;
  }
  std::string rest;
  if (in >> rest) return std::nullopt;
  return p;
}

}  // namespace

int64_t RunSceneTool(bus::Bus& bus, const SceneToolOptions& o) {
  if (!(o.rate_hz > 0 && o.rate_hz <= 100)) throw StartupError("--rate-hz: use (0, 100]");
  std::array<double, 7> pose = CheckedScenePose(o.pose, "--socket-pose");
  const msgs::Key operator_key = msgs::RoleKey(o.key_file, "operator");
  const msgs::Key actor_key = msgs::RoleKey(o.key_file, "actor");
  auto publisher = bus.MakePublisher(bus::kSceneState);
  msgs::SignedSender<scene_state_t> sender(bus::kSceneState.name, operator_key, o.operator_id, NowUtime());
  msgs::RobotBusCounters counters;
  msgs::SignedReceiver<scene_reset_t> receiver(bus::kSceneReset.name, actor_key, {}, &counters);

  // The newest request not yet answered (the bus thread writes, this one answers).
  std::mutex mutex;
  std::optional<scene_reset_t> pending;
  int64_t answered_id = 0, answered_session = 0;
  bus::Subscription sub = bus.Subscribe<scene_reset_t>(bus::kSceneReset, [&](const scene_reset_t& m) {
    if (!receiver.Accept(m, NowUtime())) return;
    std::lock_guard lock(mutex);
    if (m.reset_id == answered_id && m.session_id == answered_session) return;  // asked again: answered already
    pending = m;
  });
  // The operator's answers, read on a thread of their own: a blocked getline
  // cannot be interrupted, so the thread is detached and owns its state with us.
  struct Input {
    std::mutex mutex;
    std::optional<std::string> typed;
    std::atomic<bool> closed{false};
  };
  auto input = std::make_shared<Input>();
  bool prompted = false;
  if (!o.accept_resets) {
    std::thread([input] {
      std::string line;
      while (std::getline(std::cin, line)) {
        std::lock_guard lock(input->mutex);
        input->typed = line;
      }
      input->closed = true;
    }).detach();
  }

  int64_t resets = 0;
  int64_t reset_id = 0, requester = 0;
  auto publish = [&] {
    scene_state_t m{};
    m.source = scene_state_t::SOURCE_CALIBRATION;
    m.reset_id = reset_id;
    m.requester_session_id = requester;
    for (size_t i = 0; i < 3; ++i) m.socket_pos[i] = pose[i];
    for (size_t i = 0; i < 4; ++i) m.socket_quat[i] = pose[3 + i];
    sender.Stamp(m, NowUtime());
    publisher.PublishBestEffort(m);
  };
  spdlog::info("scene: socket at {:.4f} {:.4f} {:.4f}, orientation {:.4f} {:.4f} {:.4f} {:.4f}; {} reset requests",
               pose[0], pose[1], pose[2], pose[3], pose[4], pose[5], pose[6],
               o.accept_resets ? "accepting" : "asking the operator about");
  const auto period_ms = std::max<int64_t>(1, std::llround(1000.0 / o.rate_hz));
  const auto started = std::chrono::steady_clock::now();
  publish();
  while (!TerminationSignalWithin(period_ms)) {
    if (o.seconds > 0 && std::chrono::steady_clock::now() - started > std::chrono::duration<double>(o.seconds)) break;
    std::optional<scene_reset_t> request;
    {
      std::lock_guard lock(mutex);
      request = pending;
    }
    if (request) {
      bool answer = o.accept_resets;
      if (!answer) {
        if (!prompted) {
          prompted = true;
          std::printf("scene reset #%ld requested by actor %d: place the socket, then type its pose "
                      "'x y z qw qx qy qz' (Enter: where it is now)\n> ", static_cast<long>(request->reset_id),
                      request->source_id);
          std::fflush(stdout);
        }
        std::optional<std::string> line;
        {
          std::lock_guard lock(input->mutex);
          line.swap(input->typed);
        }
        if (line) {
          if (line->find_first_not_of(" \t\r") == std::string::npos) {
            answer = true;
          } else if (const auto parsed = ParsePose(*line)) {
            try {
              pose = CheckedScenePose(*parsed, "pose");
              answer = true;
            } catch (const StartupError& e) {
              std::printf("%s; again:\n> ", e.what());
              std::fflush(stdout);
            }
          } else {
            std::printf("seven numbers, x y z qw qx qy qz (or Enter); again:\n> ");
            std::fflush(stdout);
          }
        } else if (input->closed) {
          throw StartupError("scene: a reset was requested and standard input is closed (use --accept-resets)");
        }
      }
      if (answer) {
        reset_id = request->reset_id;
        requester = request->session_id;
        {
          std::lock_guard lock(mutex);
          answered_id = reset_id;
          answered_session = requester;
          if (pending && pending->reset_id == reset_id && pending->session_id == requester) pending.reset();
        }
        prompted = false;
        ++resets;
        spdlog::info("scene: reset #{} answered", reset_id);
      }
    }
    publish();
  }
  sub.reset();
  return resets;
}

}  // namespace ddpgfd::robot_tools
