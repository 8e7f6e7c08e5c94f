// The distributed stack as processes (ddpgfd-replay, ddpgfd-learner,
// ddpgfd-actor), each test in its own network namespace (ctest NETNS).
#include <gtest/gtest.h>
#include <lcm/eventlog.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <csignal>
#include <iterator>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <memory>
#include <set>
#include <sstream>
#include <thread>

#include "common/bus/bus.h"
#include "common/process/child_process.h"
#include "common/time.h"
#include "tests/support/test_files.h"
#include "lcmtypes/message_checks.h"
#include "tests/support/bus_test_util.h"

namespace ddpgfd {
namespace {

using testing::Slurp;

namespace fs = std::filesystem;
using Args = std::vector<std::string>;

const std::string kBin = DDPGFD_BINARY_DIR;

// Waits until `path` contains `text`; false on timeout.
// True once an actor's ACTOR_STATS say it sent at least n transitions.
bool SentAtLeast(testing::Inbox<ddpgfd_msgs::actor_stats_t>& stats, int64_t n, int64_t timeout_ms) {
  const int64_t end = MonotonicNs() + timeout_ms * 1'000'000;
  while (MonotonicNs() < end) {
    const auto m = stats.Messages();
    if (!m.empty() && m.back().transitions_sent >= n) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

bool WaitForText(const std::string& path, const std::string& text, int64_t timeout_ms) {
  const int64_t end = MonotonicNs() + timeout_ms * 1'000'000;
  while (MonotonicNs() < end) {
    if (Slurp(path).find(text) != std::string::npos) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

class Stack : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("ddpgfd-stack-" + std::to_string(getpid()) + "-" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    ChildProcess demos({kBin + "/tools/ddpgfd", "demos", "--task", "slot", "--count", "10", "--seed", "1", "--out",
                        Path("demos.lcmlog")});
    ASSERT_EQ(demos.Wait(60000), 0);
    ChildProcess normalizer({kBin + "/tools/ddpgfd", "normalizer", "--task", "slot", "--out", Path("normalizer.nn")});
    ASSERT_EQ(normalizer.Wait(60000), 0);
  }
  void TearDown() override {
    processes_.clear();  // SIGKILL what is left
    if (!HasFailure() && std::getenv("DDPGFD_KEEP_TEST_DIR") == nullptr) fs::remove_all(dir_);
  }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }

  ChildProcess& Start(const std::string& name, const Args& argv) {
    processes_[name] = std::make_unique<ChildProcess>(argv, Path(name + ".log"));
    return *processes_[name];
  }
  ChildProcess& StartReplay(const Args& extra = {}) {
    Args a{kBin + "/replay_server/ddpgfd-replay", "--demos", Path("demos.lcmlog"), "--n_step", "10", "--gamma", "0.97",
           "--rate_limiter.replay_ratio", "20", "--rate_limiter.min_size", "64", "--data_dir", Path("replay")};
    a.insert(a.end(), extra.begin(), extra.end());
    return Start("replay", a);
  }
  ChildProcess& StartLearner(const Args& extra = {}) {
    Args a{kBin + "/learner/ddpgfd-learner", "--normalizer", Path("normalizer.nn"), "--checkpoint_dir", Path("checkpoints"),
           "--policy_out", Path("policy.nn")};
    a.insert(a.end(), extra.begin(), extra.end());
    return Start("learner", a);
  }
  ChildProcess& StartActor(int id, const Args& extra = {}) {
    Args a{kBin + "/actor/ddpgfd-actor", "--task", "slot", "--actor_id", std::to_string(id), "--seed",
           std::to_string(id + 1), "--summary_out", Path("actor-" + std::to_string(id) + ".json")};
    a.insert(a.end(), extra.begin(), extra.end());
    return Start("actor-" + std::to_string(id), a);
  }
  // Stops `name` with SIGTERM and returns its exit status.
  std::optional<int> Stop(const std::string& name) {
    processes_.at(name)->Signal(SIGTERM);
    return processes_.at(name)->Wait(60000);
  }

  fs::path dir_;
  std::map<std::string, std::unique_ptr<ChildProcess>> processes_;
};

// Every (actor_id, seq) in the replay server's transition log (one stream per
// actor in these cases), with the
// transitions each batch held.
std::map<int32_t, std::map<int64_t, int>> LoggedBatches(const std::string& path, int* duplicates) {
  std::map<int32_t, std::map<int64_t, int>> out;
  *duplicates = 0;
  lcm_eventlog_t* log = lcm_eventlog_create(path.c_str(), "r");
  if (log == nullptr) return out;
  while (lcm_eventlog_event_t* e = lcm_eventlog_read_next_event(log)) {
    ddpgfd_msgs::transition_batch_t b;
    if (b.decode(e->data, 0, e->datalen) >= 0) {
      if (out[b.actor_id].count(b.seq)) ++*duplicates;
      out[b.actor_id][b.seq] = b.num_transitions;
    }
    lcm_eventlog_free_event(e);
  }
  lcm_eventlog_destroy(log);
  return out;
}

// (env steps, batches) from an actor's --summary_out file; -1s when it wrote none.
std::pair<int64_t, int64_t> ActorTotals(const std::string& summary) {
  std::ifstream in(summary);
  const auto j = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
  if (!j.is_object() || !j.contains("env_steps") || !j.contains("batches")) return {-1, -1};
  return {j["env_steps"].get<int64_t>(), j["batches"].get<int64_t>()};
}

TEST(StackLaunch, TwoActorsLearnSlot) {
  const fs::path out = fs::temp_directory_path() / ("ddpgfd-launch-" + std::to_string(getpid()));
  fs::remove_all(out);
  ChildProcess train({kBin + "/tools/ddpgfd", "train", "--distributed", "--task", "slot", "--actors", "2",
                      "--env-steps", "3000", "--eval-every", "500", "--log-level", "warn", "--out", out.string(),
                      // reaches the learner (it once did not); the baseline level runs on every x86-64
                      "--learner.kernels", "x86-64",
                      // reaches the actors (0.01: next to white noise, slot learns as by default)
                      "--noise-correlation", "0.01",
                      // reaches the learner (past this run's ~120,000 updates: none happens)
                      "--learner.reset_every", "1000000", "--learner.resets", "1"});
  // Meanwhile, a stranger on the training bus claims the run is done (issue
  // 13: bit-flipped ACTOR_STATS once ended a run after 515 env steps and put
  // 4.1e18 into summary.json): the length and the summary come from the
  // launcher's own children, so this changes neither.
  // And one on the stack's DDS domain, with no certificate, offers weights
  // that would stop every actor (a zero policy, version 50000: within the
  // actors' max_version_jump). DDS Security (on by default) keeps it out.
  std::atomic<bool> training{true};
  std::thread forger([&] {
    bus::Bus bus{bus::BusConfig{}};
    auto actor_stats = bus.MakePublisher(bus::kActorStats);
    auto learner_stats = bus.MakePublisher(bus::kLearnerStats);
    bus::BusConfig stack_dds;
    stack_dds.dds_domain_id = 1 + static_cast<int32_t>(train.pid() % 230);  // the launcher's rule
    stack_dds.dds_config = bus::HostLocalDdsConfig();
    bus::Bus dds(stack_dds);
    auto weights = dds.MakePublisher(bus::kPolicyWeights);
    ddpgfd_msgs::policy_weights_t zero{};
    zero.version = 50000;
    zero.obs_dim = zero.act_dim = 2;  // slot
    zero.obs_mean.assign(2, 0.0f);
    zero.obs_inv_std.assign(2, 1.0f);
    zero.obs_clip = 5.0f;
    zero.num_layers = 1;
    zero.layer_inputs = {2};
    zero.layer_outputs = {2};
    zero.layer_activation = {ddpgfd_msgs::policy_weights_t::ACT_TANH};
    zero.num_values = 6;
    zero.values.assign(6, 0.0f);
    for (int64_t seq = 0; training; ++seq) {
      if (seq % 10 == 0) {
        zero.utime = NowUtime();
        (void)weights.Publish(zero);
      }
      for (int32_t id : {0, 1, 7}) {
        ddpgfd_msgs::actor_stats_t s{};
        s.seq = seq;
        s.actor_id = id;
        s.env_steps_total = int64_t{4'100'000'000'000'000'000};
        actor_stats.PublishBestEffort(s);
      }
      ddpgfd_msgs::learner_stats_t l{};
      l.seq = seq;
      l.learner_step = int64_t{9'200'000'000'000'000'000};
      learner_stats.PublishBestEffort(l);
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  });
  const auto status = train.Wait(400000);
  training = false;
  forger.join();
  ASSERT_EQ(status, 0) << Slurp((out / "logs/learner.log").string());
  std::ifstream in(out / "summary.json");
  const auto summary = nlohmann::json::parse(in);
  EXPECT_GE(summary["final_eval_success"].get<double>(), 0.9);
  // Each actor stops at the first episode end after its 1500 steps; a slot
  // episode is at most 30 steps.
  EXPECT_GE(summary["env_steps"].get<int64_t>(), 3000);
  EXPECT_LE(summary["env_steps"].get<int64_t>(), 3000 + 2 * 29);
  // The default 40 updates per agent transition after the limiter's min_size
  // (the batch, 64), held on average (issue 14; the old limiter settled 10%
  // under), plus 500 of pre-training: within 5%.
  const auto env_steps = summary["env_steps"].get<int64_t>();
  const double expected_updates = 40.0 * static_cast<double>(env_steps - 64) + 500.0;
  EXPECT_NEAR(static_cast<double>(summary["updates"].get<int64_t>()), expected_updates, 0.05 * expected_updates);
  EXPECT_EQ(summary["distributed"]["actors"].get<int>(), 2);
  // The stack stayed on this host: loopback-only DDS on a domain of its own, never 0.
  const int domain = summary["distributed"]["dds_domain"].get<int>();
  EXPECT_GE(domain, 1);
  EXPECT_LE(domain, 230);
  EXPECT_TRUE(summary["distributed"]["dds_host_local"].get<bool>());
  EXPECT_EQ(summary["distributed"]["dds_security"].get<std::string>(), "ephemeral");
  std::string credentials;
  for (const auto& [log, role] : std::vector<std::pair<std::string, std::string>>{
           {"logs/replay.log", "replay"}, {"logs/learner.log", "learner"}, {"logs/actor-0.log", "actor"},
           {"logs/evaluator.log", "evaluator"}}) {
    const std::string text = Slurp((out / log).string());
    EXPECT_NE(text.find("bus.dds_domain_id = " + std::to_string(domain)), std::string::npos) << log;
    EXPECT_NE(text.find("<AllowMulticast>false</AllowMulticast>"), std::string::npos) << log;
    EXPECT_NE(text.find("bus.dds_role = \"" + role + "\""), std::string::npos) << log;
    if (role == "learner") {
      EXPECT_NE(text.find("learner.kernels = \"x86-64\""), std::string::npos) << text;
      EXPECT_NE(text.find("learner.reset_every = 1000000"), std::string::npos) << text;
      EXPECT_NE(text.find("learner.resets = 1"), std::string::npos) << text;
    }
    if (role == "actor") {
      EXPECT_NE(text.find("noise_correlation = 0.01"), std::string::npos) << text;
    }
    const auto at = text.find("bus.dds_security = \"");
    ASSERT_NE(at, std::string::npos) << log;
    credentials = text.substr(at + 20, text.find('"', at + 20) - at - 20);
  }
  EXPECT_FALSE(fs::exists(credentials)) << credentials << ": the run's own credentials go with it";
  // The forged weights never arrived: no actor refused or adopted them.
  for (int id : {0, 1}) {
    std::ifstream actor_summary(out / ("logs/actor-" + std::to_string(id) + ".json"));
    const auto a = nlohmann::json::parse(actor_summary);
    EXPECT_EQ(a["refused_messages"].get<int64_t>(), 0) << id;
    EXPECT_LT(a["policy_version"].get<int64_t>(), 50000) << id;
  }
  for (const char* f : {"curve.csv", "policy.nn", "checkpoints/latest.json", "replay/transitions.lcmlog",
                        "logs/replay.log", "logs/learner.log", "logs/actor-0.log", "logs/actor-1.log", "logs/evaluator.log"}) {
    EXPECT_TRUE(fs::exists(out / f)) << f;
  }
  fs::remove_all(out);
}

// The pids of `parent`'s children running `program` (from /proc).
std::vector<pid_t> ChildrenRunning(pid_t parent, const std::string& program) {
  std::vector<pid_t> out;
  for (const auto& entry : fs::directory_iterator("/proc")) {
    const std::string name = entry.path().filename().string();
    if (name.empty() || !std::all_of(name.begin(), name.end(), ::isdigit)) continue;
    std::ifstream stat(entry.path() / "stat");
    std::string line;
    std::getline(stat, line);
    const auto close = line.rfind(')');
    if (close == std::string::npos) continue;
    std::istringstream rest(line.substr(close + 2));
    char state;
    pid_t ppid = 0;
    rest >> state >> ppid;
    if (ppid != parent) continue;
    const std::string comm = line.substr(line.find('(') + 1, close - line.find('(') - 1);
    if (program.rfind(comm, 0) == 0) out.push_back(static_cast<pid_t>(std::stol(name)));
  }
  return out;
}

// Issue 13: with both training actors killed the launcher once sat at 545 of
// 3000 env steps for 90 s and exited 0. A dead actor now ends the run.
// Starts `ddpgfd train --distributed` on slot (two actors, an evaluator) with
// `extra` flags under `out`; returns the pid of the training actor with id 1
// (or of the evaluator) once it acts (-1 on a timeout).
pid_t LaunchAndFindActorOne(const fs::path& out, std::unique_ptr<ChildProcess>* train,
                            const std::vector<std::string>& extra = {}, bool evaluator = false) {
  std::vector<std::string> argv{kBin + "/tools/ddpgfd", "train", "--distributed", "--task", "slot", "--actors", "2",
                                "--env-steps", "1000000", "--log-level", "warn", "--out", (out / "run").string()};
  argv.insert(argv.end(), extra.begin(), extra.end());
  *train = std::make_unique<ChildProcess>(argv, (out / "train.log").string());
  std::vector<pid_t> actors;
  const int64_t end = MonotonicNs() + 60'000'000'000;
  while (MonotonicNs() < end && actors.size() < 3) {  // two actors and the evaluator
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    actors = ChildrenRunning((*train)->pid(), "ddpgfd-actor");
  }
  if (actors.size() != 3u || !WaitForText((out / "run/logs/actor-1.log").string(), "acting with weights", 60000)) return -1;
  for (pid_t p : actors) {  // the training actor with id 1: its command line says so
    std::ifstream cmdline("/proc/" + std::to_string(p) + "/cmdline");
    std::string args((std::istreambuf_iterator<char>(cmdline)), std::istreambuf_iterator<char>());
    std::replace(args.begin(), args.end(), '\0', ' ');
    const bool is_evaluator = args.find("--eval true") != std::string::npos;
    if (evaluator ? is_evaluator : args.find("--actor_id 1 ") != std::string::npos && !is_evaluator) return p;
  }
  return -1;
}

TEST(StackLaunch, AnActorKilledEndsTheRunWithAnErrorNamingIt) {
  const fs::path out = fs::temp_directory_path() / ("ddpgfd-launch-kill-" + std::to_string(getpid()));
  fs::remove_all(out);
  fs::create_directories(out);
  std::unique_ptr<ChildProcess> train;
  const pid_t victim = LaunchAndFindActorOne(out, &train);
  ASSERT_GT(victim, 0);
  ASSERT_EQ(kill(victim, SIGKILL), 0);
  const auto status = train->Wait(60000);
  ASSERT_TRUE(status.has_value()) << "the launcher went on without the actor";
  EXPECT_EQ(*status, 2);
  EXPECT_NE(Slurp((out / "train.log").string()).find("actor 1 exited with status 137"), std::string::npos)
      << Slurp((out / "train.log").string());
  fs::remove_all(out);
}

TEST(StackLaunch, TheEvaluatorKilledEndsTheRunWithAnErrorNamingIt) {
  const fs::path out = fs::temp_directory_path() / ("ddpgfd-launch-kill-eval-" + std::to_string(getpid()));
  fs::remove_all(out);
  fs::create_directories(out);
  std::unique_ptr<ChildProcess> train;
  const pid_t victim = LaunchAndFindActorOne(out, &train, {}, /*evaluator=*/true);
  ASSERT_GT(victim, 0);
  ASSERT_EQ(kill(victim, SIGKILL), 0);
  const auto status = train->Wait(60000);
  ASSERT_TRUE(status.has_value()) << "the launcher went on without its evaluator (and its curve)";
  EXPECT_EQ(*status, 2);
  EXPECT_NE(Slurp((out / "train.log").string()).find("the evaluator exited with status 137"), std::string::npos)
      << Slurp((out / "train.log").string());
  fs::remove_all(out);
}

// Issue 13: an actor that is alive but makes no progress (here SIGSTOPped)
// once left the launcher waiting for steps that never came.
TEST(StackLaunch, ASilentActorEndsTheRunWithAnErrorNamingIt) {
  const fs::path out = fs::temp_directory_path() / ("ddpgfd-launch-stop-" + std::to_string(getpid()));
  fs::remove_all(out);
  fs::create_directories(out);
  std::unique_ptr<ChildProcess> train;
  const pid_t victim = LaunchAndFindActorOne(out, &train, {"--actor-silence-s", "5"});
  ASSERT_GT(victim, 0);
  const int64_t stopped_ns = MonotonicNs();
  ASSERT_EQ(kill(victim, SIGSTOP), 0);
  const auto status = train->Wait(90000);
  kill(victim, SIGKILL);  // if the launcher left it
  ASSERT_TRUE(status.has_value()) << "the launcher waited for a stopped actor";
  EXPECT_EQ(*status, 2);
  const std::string log = Slurp((out / "train.log").string());
  EXPECT_NE(log.find("actor 1 made no progress for 5 s"), std::string::npos) << log;
  // Noticed after the 5 s without progress (plus a second's poll), not before.
  EXPECT_GE(MonotonicNs() - stopped_ns, 5'000'000'000);
  fs::remove_all(out);
}

TEST_F(Stack, ReplayRatioStaysWithinTolerance) {
  bus::Bus bus{bus::BusConfig{}};
  testing::Inbox<ddpgfd_msgs::replay_stats_t> stats;
  auto sub = bus.Subscribe(bus::kReplayStats, stats.Handler());
  StartReplay({"--rate_limiter.replay_ratio", "8", "--rate_limiter.tolerance", "0.1", "--rate_limiter.min_size", "200"});
  StartLearner();
  StartActor(0);
  StartActor(1);  // slot actors step ~10^5 times/s: far faster than 8 updates per step allow
  ASSERT_GE(stats.WaitFor(25, 60000), 25u);
  const auto all = stats.Messages();
  const auto& last = all.back();
  EXPECT_GT(last.inserted_total, 2000);
  EXPECT_NEAR(last.replay_ratio, 8.0, 0.8);
  bool held = false;
  for (const auto& s : all) held = held || s.inserts_blocked;
  EXPECT_TRUE(held) << "the limiter never held the actors";
}

TEST_F(Stack, ReplayKilledAndRestartedLosesNothing) {
  bus::Bus bus{bus::BusConfig{}};
  testing::Inbox<ddpgfd_msgs::replay_stats_t> stats;
  auto sub = bus.Subscribe(bus::kReplayStats, stats.Handler());
  StartReplay();
  StartLearner();
  auto& a0 = StartActor(0, {"--max_env_steps", "3000", "--resend_after_s", "2"});
  auto& a1 = StartActor(1, {"--max_env_steps", "3000", "--resend_after_s", "2"});
  // Mid-run: some batches stored, the actors still going.
  const int64_t end = MonotonicNs() + 60'000'000'000;
  while (MonotonicNs() < end) {
    const auto m = stats.Messages();
    if (!m.empty() && m.back().inserted_total > 800) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  processes_.at("replay")->Signal(SIGKILL);
  ASSERT_TRUE(processes_.at("replay")->Wait(5000));
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  StartReplay();
  EXPECT_TRUE(WaitForText(Path("replay.log"), "restored", 30000));
  EXPECT_EQ(a0.Wait(120000), 0);
  EXPECT_EQ(a1.Wait(120000), 0);
  EXPECT_EQ(Stop("learner"), 0);
  EXPECT_EQ(Stop("replay"), 0);
  int duplicates = 0;
  const auto logged = LoggedBatches(Path("replay/transitions.lcmlog"), &duplicates);
  EXPECT_EQ(duplicates, 0);
  for (int id : {0, 1}) {
    const auto [steps, batches] = ActorTotals(Path("actor-" + std::to_string(id) + ".json"));
    ASSERT_GT(batches, 0) << "actor " << id;
    const auto& seqs = logged.count(id) ? logged.at(id) : std::map<int64_t, int>{};
    EXPECT_EQ(static_cast<int64_t>(seqs.size()), batches) << "actor " << id;
    int64_t transitions = 0, expect = 0;
    for (const auto& [seq, n] : seqs) {
      EXPECT_EQ(seq, expect++) << "actor " << id << ": a gap";
      transitions += n;
    }
    EXPECT_EQ(transitions, steps) << "actor " << id << ": every step once";
  }
}

// The tester's loss: a never-wait actor (a robot actor's mode) that starts
// while the replay server is down. The server, once up, must store its
// stream from seq 0, whichever batch reaches it first.
TEST_F(Stack, NeverWaitActorStartedWhileTheServerIsDownLosesNothing) {
  bus::Bus bus{bus::BusConfig{}};
  testing::Inbox<ddpgfd_msgs::actor_stats_t> stats;
  auto sub = bus.Subscribe(bus::kActorStats, stats.Handler());
  auto& actor = Start("actor-0", {kBin + "/actor/ddpgfd-actor", "--task", "peg", "--actor_id", "0", "--never_wait",
                                  "true", "--initial_weights", "true", "--max_env_steps", "4000", "--resend_after_s", "10",
                                  "--summary_out", Path("actor-0.json")});
  // Batches go out, nothing acknowledges them.
  ASSERT_TRUE(SentAtLeast(stats, 400, 60000));
  Start("replay", {kBin + "/replay_server/ddpgfd-replay", "--obs_dim", "35", "--act_dim", "7", "--n_step", "10", "--gamma",
                   "0.97", "--rate_limiter.replay_ratio", "0", "--data_dir", Path("replay")});
  EXPECT_EQ(actor.Wait(120000), 0);
  EXPECT_EQ(Stop("replay"), 0);
  int duplicates = 0;
  const auto logged = LoggedBatches(Path("replay/transitions.lcmlog"), &duplicates);
  EXPECT_EQ(duplicates, 0);
  const auto [steps, batches] = ActorTotals(Path("actor-0.json"));
  EXPECT_GE(steps, 4000);  // checked between episodes
  ASSERT_GT(batches, 0);
  const auto& seqs = logged.count(0) ? logged.at(0) : std::map<int64_t, int>{};
  EXPECT_EQ(static_cast<int64_t>(seqs.size()), batches);
  int64_t transitions = 0, expect = 0;
  for (const auto& [seq, n] : seqs) {
    EXPECT_EQ(seq, expect++) << "a gap";
    transitions += n;
  }
  EXPECT_EQ(transitions, steps) << "every step once";
}

// A robot actor stopped just after a replay restart once lost two batches:
// sent while no server listened, their next resend was due as its stop's wait
// for acknowledgements ended. Here the next resend is a minute away; the stop
// sends what is unacknowledged at once, and everything arrives once.
TEST_F(Stack, NeverWaitActorStoppedRightAfterTheServerComesUpSendsWhatItHoldsAtOnce) {
  bus::Bus bus{bus::BusConfig{}};
  testing::Inbox<ddpgfd_msgs::actor_stats_t> stats;
  auto sub = bus.Subscribe(bus::kActorStats, stats.Handler());
  auto& actor = Start("actor-0", {kBin + "/actor/ddpgfd-actor", "--task", "peg", "--actor_id", "0", "--never_wait",
                                  "true", "--initial_weights", "true", "--resend_after_s", "60"});
  ASSERT_TRUE(SentAtLeast(stats, 200, 60000));
  Start("replay", {kBin + "/replay_server/ddpgfd-replay", "--obs_dim", "35", "--act_dim", "7", "--n_step", "10", "--gamma",
                   "0.97", "--rate_limiter.replay_ratio", "0", "--data_dir", Path("replay")});
  ASSERT_TRUE(WaitForText(Path("replay.log"), "serving", 30000));
  actor.Signal(SIGTERM);
  // Well before the resend a minute after its first batch.
  ASSERT_EQ(actor.Wait(20000), 0) << Slurp(Path("actor-0.log"));
  EXPECT_EQ(Slurp(Path("actor-0.log")).find("stopping with"), std::string::npos) << "stopped holding some";
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // its last ACTOR_STATS
  EXPECT_EQ(Stop("replay"), 0);
  int duplicates = 0;
  const auto logged = LoggedBatches(Path("replay/transitions.lcmlog"), &duplicates);
  EXPECT_EQ(duplicates, 0);
  const auto& seqs = logged.count(0) ? logged.at(0) : std::map<int64_t, int>{};
  ASSERT_FALSE(seqs.empty());
  int64_t transitions = 0, expect = 0;
  for (const auto& [seq, n] : seqs) {
    EXPECT_EQ(seq, expect++) << "a gap";
    transitions += n;
  }
  EXPECT_EQ(transitions, stats.Messages().back().transitions_sent) << "every transition sent, stored once";
}

TEST_F(Stack, LearnerKilledResumesAndVersionsNeverGoBack) {
  bus::Bus bus{bus::BusConfig{}};
  testing::Inbox<ddpgfd_msgs::policy_weights_t> weights;
  testing::Inbox<ddpgfd_msgs::learner_stats_t> stats;
  auto w_sub = bus.Subscribe(bus::kPolicyWeights, weights.Handler());
  auto s_sub = bus.Subscribe(bus::kLearnerStats, stats.Handler());
  StartReplay();
  StartLearner({"--checkpoint_every_s", "1"});
  StartActor(0);
  ASSERT_TRUE(WaitForText(Path("checkpoints/latest.json"), "updates", 60000));
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  processes_.at("learner")->Signal(SIGKILL);
  ASSERT_TRUE(processes_.at("learner")->Wait(5000));
  std::ifstream in(Path("checkpoints/latest.json"));
  const auto checkpoint = nlohmann::json::parse(in);
  const size_t before = weights.Messages().size();
  StartLearner({"--checkpoint_every_s", "1"});
  EXPECT_TRUE(WaitForText(Path("learner.log"), "resumed from", 30000));
  ASSERT_GT(weights.WaitFor(before + 3, 60000), before + 2);
  const auto all = weights.Messages();
  for (size_t i = 1; i < all.size(); ++i) EXPECT_GT(all[i].version, all[i - 1].version) << "at message " << i;
  EXPECT_GE(all.back().learner_step, checkpoint["updates"].get<int64_t>());
  EXPECT_EQ(Stop("learner"), 0);
}

TEST_F(Stack, LateActorGetsTheWeightsWithinASecond) {
  StartReplay();
  StartLearner({"--pretrain_updates", "0"});
  ASSERT_TRUE(WaitForText(Path("learner.log"), "effective config", 30000));
  std::this_thread::sleep_for(std::chrono::seconds(2));  // weights published long before the actor exists
  const int64_t t0 = MonotonicNs();
  StartActor(7);
  ASSERT_TRUE(WaitForText(Path("actor-7.log"), "acting with weights version", 10000));
  const double seconds = static_cast<double>(MonotonicNs() - t0) * 1e-9;
  EXPECT_LT(seconds, 1.0);
  RecordProperty("late_actor_weights_s", std::to_string(seconds));
}

// One sample request may ask for several minibatches: the replay server
// answers with all of them in one response (a bad count is refused), and the
// learner makes one update per minibatch and sends one priority message for
// the lot; pre-training asks for exactly the updates it has left.
TEST_F(Stack, SeveralMinibatchesPerRequest) {
  bus::Bus bus{bus::BusConfig{}};
  testing::Inbox<ddpgfd_msgs::priority_update_t> priorities;
  testing::Inbox<ddpgfd_msgs::sample_response_t> responses;
  auto psub = bus.Subscribe(bus::kPriorityUpdate, priorities.Handler());
  auto rsub = bus.Subscribe(bus::kSampleResponse, responses.Handler());
  StartReplay();
  StartLearner({"--batch", "32", "--batches_per_request", "4", "--pretrain_updates", "10"});
  StartActor(0);
  ASSERT_GE(priorities.WaitFor(30, 60000), 30u);
  std::vector<ddpgfd_msgs::priority_update_t> updates;
  for (const auto& u : priorities.Messages()) {
    if (u.learner_id == 0) updates.push_back(u);
  }
  ASSERT_GE(updates.size(), 30u);
  std::sort(updates.begin(), updates.end(), [](const auto& a, const auto& b) { return a.learner_step < b.learner_step; });
  int64_t previous = 0;
  bool pretraining_ended_at_10 = false;
  for (const auto& u : updates) {
    // Each message: the priorities of every minibatch of one response, one update each.
    EXPECT_EQ(u.num_items, 32 * (u.learner_step - previous)) << "at update " << u.learner_step;
    if (previous >= 10) {
      EXPECT_EQ(u.num_items, 4 * 32) << "at update " << u.learner_step;
    }
    pretraining_ended_at_10 = pretraining_ended_at_10 || u.learner_step == 10;
    previous = u.learner_step;
  }
  EXPECT_TRUE(pretraining_ended_at_10) << "pre-training did not stop at exactly 10 updates";

  auto requests = bus.MakePublisher(bus::kSampleRequest);
  auto ask = [&](int64_t id, int32_t batch_size, int32_t num_batches) -> std::optional<ddpgfd_msgs::sample_response_t> {
    ddpgfd_msgs::sample_request_t r{};
    r.learner_id = 99;
    r.request_id = id;
    r.batch_size = batch_size;
    r.num_batches = num_batches;
    r.beta = 1.0f;
    std::optional<ddpgfd_msgs::sample_response_t> answer;
    const bool got = testing::Eventually(
        [&] {
          requests.PublishBestEffort(r);  // again while unanswered: the server ignores copies it still queues
          for (const auto& m : responses.Messages()) {
            if (m.request_id == id) answer = m;
          }
          return answer.has_value();
        },
        20000);
    return got ? answer : std::nullopt;
  };
  const auto three = ask(int64_t{1} << 40, 16, 3);
  ASSERT_TRUE(three.has_value());
  EXPECT_EQ(three->status, int8_t{ddpgfd_msgs::sample_response_t::STATUS_OK});
  EXPECT_EQ(three->num_items, 48);
  for (const auto& item : three->items) EXPECT_GT(item.is_weight, 0.0f);
  // num_batches 0 asks only for the sizes the server holds (slot: 2 and 2).
  const auto sizes = ask((int64_t{1} << 40) + 50, 16, 0);
  ASSERT_TRUE(sizes.has_value());
  EXPECT_EQ(sizes->status, int8_t{ddpgfd_msgs::sample_response_t::STATUS_OK});
  EXPECT_EQ(sizes->num_items, 0);
  EXPECT_EQ(sizes->obs_dim, 2);
  EXPECT_EQ(sizes->act_dim, 2);
  for (const int32_t bad : {-1, 65}) {
    const auto refused = ask((int64_t{1} << 40) + 200 + bad, 16, bad);
    ASSERT_TRUE(refused.has_value()) << bad;
    EXPECT_EQ(refused->status, int8_t{ddpgfd_msgs::sample_response_t::STATUS_BAD_REQUEST}) << bad;
    EXPECT_EQ(refused->num_items, 0);
  }
  const auto too_many_items = ask((int64_t{1} << 40) + 100, 2048, 64);  // 131,072 items > 65,536
  ASSERT_TRUE(too_many_items.has_value());
  EXPECT_EQ(too_many_items->status, int8_t{ddpgfd_msgs::sample_response_t::STATUS_BAD_REQUEST});
}

TEST_F(Stack, MalformedMessagesAreDroppedAndCounted) {
  bus::Bus bus{bus::BusConfig{}};
  testing::Inbox<ddpgfd_msgs::replay_stats_t> stats;
  testing::Inbox<ddpgfd_msgs::learner_stats_t> learner_stats;
  auto sub = bus.Subscribe(bus::kReplayStats, stats.Handler());
  auto lsub = bus.Subscribe(bus::kLearnerStats, learner_stats.Handler());
  const Args small{"--channels", "TRANSITIONS.max_message_bytes=4000000", "--channels",
                   "SAMPLE_REQUEST.max_message_bytes=4000000", "--channels", "PRIORITY_UPDATE.max_message_bytes=4000000"};
  StartReplay(small);
  StartLearner();
  StartActor(0);
  ASSERT_GE(stats.WaitFor(3, 60000), 3u);
  // Garbage of every kind on each channel the replay server reads.
  std::vector<uint8_t> too_short{1, 2, 3};
  std::vector<uint8_t> wrong_fingerprint(64, 0xAB);
  std::vector<uint8_t> oversized(5'000'000, 0);
  ddpgfd_msgs::transition_batch_t nan_batch{};
  nan_batch.actor_id = 99;
  nan_batch.num_transitions = 1;
  ddpgfd_msgs::transition_t t{};
  t.obs_dim = 2;
  t.act_dim = 2;
  t.s = {NAN, 0};
  t.a = {0, 0};
  t.s_next = {0, 0};
  t.s_n = {0, 0};
  t.n = 1;
  t.gamma_n = 0.9f;
  nan_batch.transitions = {t};
  ddpgfd_msgs::priority_update_t nan_update{};
  nan_update.num_items = 1;
  nan_update.keys.resize(1);
  nan_update.priorities = {NAN};
  ddpgfd_msgs::sample_request_t bad_request{};
  bad_request.request_id = 12345;
  bad_request.batch_size = -5;
  auto encode = [](const auto& m) {
    std::vector<uint8_t> b(static_cast<size_t>(m.getEncodedSize()));
    m.encode(b.data(), 0, static_cast<int>(b.size()));
    return b;
  };
  for (const char* channel : {"TRANSITIONS", "SAMPLE_REQUEST", "PRIORITY_UPDATE", "POLICY_WEIGHTS", "TRANSITION_ACK",
                              "SAMPLE_RESPONSE"}) {
    auto writer = bus.CreateRawWriter(bus.channels().Get(channel));
    writer->WaitForReaders(1, 5000);
    for (const std::vector<uint8_t>* payload : {&too_short, &wrong_fingerprint, &oversized}) {
      ASSERT_TRUE(writer->Write(*payload).ok());
    }
  }
  ASSERT_TRUE(bus.CreateRawWriter(bus.channels().Get("TRANSITIONS"))->Write(encode(nan_batch)).ok());
  ASSERT_TRUE(bus.CreateRawWriter(bus.channels().Get("PRIORITY_UPDATE"))->Write(encode(nan_update)).ok());
  ASSERT_TRUE(bus.CreateRawWriter(bus.channels().Get("SAMPLE_REQUEST"))->Write(encode(bad_request)).ok());
  // Counted, and nothing crashed or stalled: the learner keeps learning.
  const size_t seen = stats.Messages().size();
  ASSERT_GE(stats.WaitFor(seen + 4, 30000), seen + 4);
  EXPECT_GE(stats.Messages().back().dropped_messages_total, 3 * 2 + 2);
  EXPECT_GE(stats.Messages().back().rejected_priorities_total, 1);
  const auto l_before = learner_stats.Messages().back().learner_step;
  const size_t l_seen = learner_stats.Messages().size();
  ASSERT_GE(learner_stats.WaitFor(l_seen + 3, 30000), l_seen + 3);
  EXPECT_GT(learner_stats.Messages().back().learner_step, l_before);
  for (auto& [name, p] : processes_) EXPECT_FALSE(p->Wait(0)) << name << " exited";
  EXPECT_EQ(Stop("actor-0"), 0);
  EXPECT_EQ(Stop("learner"), 0);
  EXPECT_EQ(Stop("replay"), 0);
}

}  // namespace
}  // namespace ddpgfd
