#include "robot_driver/scene_publisher.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>

#include "common/bus/channels.h"
#include "common/time.h"

namespace ddpgfd::robot_driver {

using ddpgfd_msgs::scene_reset_t;
using ddpgfd_msgs::scene_state_t;

ScenePublisher::ScenePublisher(bus::Bus& bus, const msgs::Key& driver_key, const msgs::Key& actor_key,
                               RobotBackend& backend, int32_t source_id, int64_t session_id, double period_s)
    : backend_(backend),
      publisher_(bus.MakePublisher(bus::kSceneState)),
      sender_(bus::kSceneState.name, driver_key, source_id, session_id),
      requests_(bus::kSceneReset.name, actor_key, {}, &request_counters_),
      period_ns_(std::llround(period_s * 1e9)),
      thread_([this] { Run(); }) {
  subscription_ = bus.Subscribe<scene_reset_t>(bus::kSceneReset, [this](const scene_reset_t& m) {
    if (!requests_.Accept(m, NowUtime())) return;
    backend_.RequestSceneReset(m.reset_id, m.session_id, static_cast<uint64_t>(m.seed));
  });
}

ScenePublisher::~ScenePublisher() {
  subscription_.reset();
  stop_.store(true, std::memory_order_release);
  if (thread_.joinable()) thread_.join();
}

void ScenePublisher::Run() {
  RobotBackend::ScenePose pose, sent;
  bool have_sent = false;
  int64_t last_ns = 0;
  while (!stop_.load(std::memory_order_acquire)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    if (!backend_.Scene(&pose)) continue;
    const bool answered = !have_sent || pose.reset_id != sent.reset_id ||
                          pose.requester_session_id != sent.requester_session_id;
    const int64_t now = MonotonicNs();
    if (!answered && now - last_ns < period_ns_) continue;
    scene_state_t m{};
    m.source = scene_state_t::SOURCE_TWIN;
    m.reset_id = pose.reset_id;
    m.requester_session_id = pose.requester_session_id;
    for (size_t i = 0; i < 3; ++i) m.socket_pos[i] = pose.socket_pos[i];
    for (size_t i = 0; i < 4; ++i) m.socket_quat[i] = pose.socket_quat[i];
    sender_.Stamp(m, NowUtime());
    if (Status s = publisher_.Publish(m); !s.ok()) {
      spdlog::warn("SCENE_STATE: {}", s.message());
      continue;
    }
    published_.fetch_add(1, std::memory_order_relaxed);
    sent = pose;
    have_sent = true;
    last_ns = now;
  }
}

}  // namespace ddpgfd::robot_driver
