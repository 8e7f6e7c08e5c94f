#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "common/rt/latest_value.h"
#include "robot_driver/robot_backend.h"
#include "sim/insertion_env.h"

namespace ddpgfd::robot_driver {

// The `twin.*` keys (robot_driver/README.md).
struct TwinConfig {
  std::string task = "peg";  // sim/insertion_task.h: peg | drive | clip | cable
  int64_t seed = 1;          // InsertionEnv::Reset's: the home pose's noise, the socket's place
  std::string models_dir;    // "" : sim::ModelsDir()
  int32_t max_catchup_steps = 3;  // physics steps at most per tick when behind wall time
  double resync_after_s = 0.1;    // further behind than this: drop the backlog (MuJoCo's simulate: 0.1 s)
  // The test hook: an external force on the plug (xfrc_applied at its centre
  // of mass, world frame) from push_at_s of twin time after Open, for
  // push_duration_s. push_at_s 0: never.
  double push_at_s = 0.0;
  std::vector<double> push_force{0.0, 0.0, 0.0};  // N, world x y z
  double push_duration_s = 0.2;

  void Validate() const;  // throws StartupError naming the twin.* key
};

// The digital twin (DESIGN.md "robot driver"): the same MJCF arm, task scene
// and joint-velocity servos as sim/ (sim::InsertionEnv), gravity-compensated,
// stepped at dt = 1 ms, one physics step per tick, tracking wall time.
//
// Wall time: every Read(now_ns) owes the physics (now - t0) / dt steps since
// the first Read. A tick that finds itself behind (a late or missed tick)
// catches up at most max_catchup_steps steps (never a burst that would jump
// the arm); one further behind than resync_after_s drops the backlog and
// counts a re-sync, so the twin's time then runs behind wall time by the
// stall (as MuJoCo's `simulate` does).
//
// tau_ext: the generalised force on the arm's 7 joints of (a) every contact
// (the contact rows of the constraint force, J_c^T f_c; joint limits and
// joint friction are the arm's own, not external) plus (b) every applied
// Cartesian wrench (xfrc_applied, the push hook), J^T w. This is the
// simulator's exact external torque, with no sensor noise or model error.
// f_ext: the wrench at the flange that explains tau_ext best, least squares
// through the flange Jacobian ((J J^T + lambda I) F = J tau_ext, lambda =
// 1e-9), in the base frame, torque about the flange origin. With one wrench
// on the plug and no other contact it is that wrench moved to the flange.
// A contact on a link below the flange is mapped onto the flange as well as
// least squares can (a real arm's estimate has the same limitation).
class MujocoTwin final : public RobotBackend {
 public:
  static constexpr double kDt = 0.001;  // s: one physics step per 1 kHz tick
  static constexpr int64_t kDtNs = 1'000'000;

  explicit MujocoTwin(TwinConfig config);
  ~MujocoTwin() override;

  std::string name() const override { return "mujoco_twin"; }
  void Open() override;
  bool Read(int64_t now_ns, RobotReading* out) override;
  void Write(const JointArray& qd) override;
  bool ClearFault() override;
  void Close() override;
  std::string Summary() const override;
  bool has_scene() const override { return true; }
  void RequestSceneReset(int64_t reset_id, int64_t requester_session_id, uint64_t seed) override;
  bool Scene(ScenePose* out) override;  // one reader thread (the scene publisher)

  // Counters (written by the loop, read by any thread).
  struct Counters {
    std::atomic<int64_t> steps{0};          // physics steps
    std::atomic<int64_t> catchup_steps{0};  // steps beyond one per tick (catching up)
    std::atomic<int64_t> resyncs{0};        // backlogs dropped
    std::atomic<int64_t> dropped_steps{0};  // steps dropped by those
    std::atomic<int64_t> faults{0};         // physics gone non-finite
    std::atomic<int64_t> scene_resets{0};   // sockets re-placed on request
  };
  const Counters& counters() const { return counters_; }

  // For tests: the scene, and twin time since Open (s).
  const sim::InsertionEnv& env() const { return *env_; }
  double twin_time_s() const;

 private:
  void StepOnce();
  bool PhysicsBroken();
  void ComputeExternal(RobotReading* out);
  void ApplySceneRequest();  // on the loop, between physics steps
  // One writer (the loop): a load and a store, no locked read-modify-write.
  static void Add(std::atomic<int64_t>& c, int64_t n) { c.store(c.load(std::memory_order_relaxed) + n, std::memory_order_relaxed); }

  TwinConfig config_;
  std::unique_ptr<sim::InsertionEnv> env_;
  JointArray command_{};
  bool open_ = false;
  bool fault_ = false;
  bool clock_started_ = false;
  int64_t synced_ns_ = 0;  // the wall time the physics state belongs to
  double time0_ = 0.0;     // mjData time at Open
  int flange_body_ = -1, base_body_ = -1;
  int warnings_seen_ = 0;
  // Scratch, sized at Open: nothing is allocated per tick.
  std::vector<double> contact_force_, qfrc_, jacp_, jacr_;
  Counters counters_;
  // Scene requests (any thread -> the loop): the newest one wins. A mutex,
  // not atomics, since the three values belong together -- but the loop
  // only ever try-locks it, so it never waits for a requester.
  std::mutex request_mutex_;
  bool request_pending_ = false;
  int64_t request_id_ = 0, request_session_ = 0;
  uint64_t request_seed_ = 0;
  rt::LatestValue<ScenePose> scene_;  // the loop -> the scene publisher
  ScenePose scene_now_;               // the loop's own copy
  ScenePose scene_read_;              // the reader's newest
  bool scene_read_valid_ = false;
};

}  // namespace ddpgfd::robot_driver
