// ddpgfd: the project's command line. `ddpgfd train ...` trains in one process
// (or, with --distributed, launches the stack as processes);
// `ddpgfd demos ...` records demonstrations into a log; `ddpgfd normalizer`
// writes a task's observation normaliser for ddpgfd-learner; `ddpgfd safety
// keys|clear` makes the robot bus's key file and clears a gate fault;
// `ddpgfd robot-demo` drives the arm through the gate with the demonstrator;
// `ddpgfd scene` publishes a real cell's socket pose and answers scene resets;
// `ddpgfd security init DIR` makes the training domain's DDS Security credentials;
// `ddpgfd eval` and `ddpgfd render` run a policy file's episodes and score or draw them;
// `ddpgfd status` shows every process on the buses, live.
#include <spdlog/spdlog.h>

#include <unistd.h>

#include <cstdio>

#include "common/error.h"
#include "common/logging.h"
#include "common/process/run_service.h"
#include "common/process/signal_wait.h"
#include "common/bus/bus.h"
#include "msgs/demo_log.h"
#include "msgs/robot_bus_auth.h"
#include "tools/demos/demo_recorder.h"
#include "tools/demos/robot_log_demos.h"
#include "tools/eval/eval_commands.h"
#include "tools/status/status_command.h"
#include "tools/robot/operator_clear.h"
#include "tools/robot/robot_demo.h"
#include "tools/robot/robot_demos.h"
#include "tools/robot/robot_jog.h"
#include "tools/robot/scene_tool.h"
#include "tools/security/dds_credentials.h"
#include "tools/train/distributed_trainer.h"
#include "tools/train/in_process_trainer.h"
#include "tools/train/task_defaults.h"
#include "tools/train/task_normalizer.h"

using namespace ddpgfd;

int main(int argc, char** argv) {
  CLI::App app{"ddpgfd: DDPG from Demonstrations for insertion tasks"};
  app.name("ddpgfd");
  app.require_subcommand(1);
  CLI::App* train_cmd = app.add_subcommand("train", "train a policy in one process (actor -> replay -> learner)");
  train::TrainConfig config;
  std::string log_level = "info";
  bool no_demos = false;
  ConfigRegistry registry;
  train::RegisterTrainConfig(registry, config);
  registry.Add("log-level", &log_level, "trace|debug|info|warn|error");
  train_cmd->add_flag("--no-demos", no_demos, "no demonstrations: plain DDPG (same machinery)");
  train::DistributedOptions distributed;
  bool use_distributed = false;
  train_cmd->add_flag("--distributed", use_distributed,
                      "run the stack as processes: ddpgfd-replay, ddpgfd-learner, --actors ddpgfd-actor and an evaluator");
  train_cmd->add_option("--actors", distributed.actors, "--distributed: sim actor processes (--robot: beside the robot; default 0)")
      ->capture_default_str()->check(CLI::Range(0, 256));
  bool use_robot = false;
  train::RobotOptions& robot = distributed.robot;
  train_cmd->add_flag("--robot", use_robot,
                      "train on the arm in real time: ddpgfd-driver (the MuJoCo twin by default), ddpgfd-safety and "
                      "--robot-actors robot actors beside ddpgfd-replay and ddpgfd-learner (implies --distributed); "
                      "--env-steps counts the robot's steps");
  train_cmd->add_option("--robot-actors", robot.actors, "--robot: robot actors (one per arm)")->capture_default_str()->check(CLI::Range(1, 16));
  train_cmd->add_option("--driver.backend", robot.driver_backend, "--robot: the driver's backend: mujoco_twin | vendor")->capture_default_str();
  train_cmd->add_option("--key-file", robot.key_file, "--robot: robot-bus key file (default: a new OUT/robot.keys)");
  train_cmd->add_option("--safety-config", robot.safety_config, "--robot: ddpgfd-safety's config (default: deploy/config/safety-contact.toml)");
  train_cmd->add_option("--policy", robot.policy, "--robot: the robot actors start with this policy file (default: untrained weights)");
  train_cmd->add_option("--robot-minutes", robot.minutes, "--robot: stop after this many minutes of robot time (0: at --env-steps)")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  train_cmd->add_option("--robot-eval-every", robot.eval_every_episodes, "--robot: every k-th robot episode without noise (the robot curve)")
      ->capture_default_str()->check(CLI::Range(1, 1000));
  train_cmd->add_flag("--auto-clear", robot.auto_clear, "--robot with the twin: clear a gate fault after 2 s, as an operator would (counted)");
  train_cmd->add_option("--publish-every", distributed.publish_every, "--distributed: learner updates between weight publications")
      ->capture_default_str()->check(CLI::Range(1, 1000000));
  bool no_evaluator = false;
  train_cmd->add_flag("--no-evaluator", no_evaluator, "--distributed: no evaluator process (no curve)");
  train_cmd->add_flag("--mirror", distributed.mirror, "--distributed: also run ddpgfd-mirror (DDS streams onto LCM for lcm-spy)");
  train_cmd->add_option("--dds-domain", distributed.dds_domain,
                        "--distributed: the stack's DDS domain (default: one of this run's own, never 0)")
      ->check(CLI::Range(0, 230));
  train_cmd->add_option("--dds-config", distributed.dds_config,
                        "--distributed: Cyclone DDS config for the stack, XML or file://PATH (default: this host only, "
                        "loopback)");
  train_cmd->add_option("--actor-silence-s", distributed.actor_silence_s,
                        "--distributed: a training actor whose env steps do not move for this long ends the run (exit 2)")
      ->capture_default_str()->check(CLI::Range(1.0, 86400.0));
  train_cmd->add_option("--dds-security", distributed.dds_security,
                        "--distributed: DDS Security credentials directory (ddpgfd security init), or off "
                        "(default: fresh credentials for this run only)");
  CLI::App* demos_cmd = app.add_subcommand(
      "demos", "record demonstrations into an LCM log: the scripted demonstrator in simulation (default), on the arm "
               "through the safety gate (--robot), or converted from a recorded robot log (--from-log)");
  std::string demo_task = "peg", demo_out;
  int demo_count = 100;
  int64_t demo_seed = 1;
  int demo_n_step = config.n_step;
  float demo_gamma = config.learner.gamma;
  demos_cmd->add_option("--task", demo_task, "task: slot, peg, drive, clip, cable")->capture_default_str();
  demos_cmd->add_option("--count", demo_count, "successful demonstrations to record")->capture_default_str()->check(CLI::Range(1, 100000));
  demos_cmd->add_option("--seed", demo_seed, "seed of the socket poses and the demonstrator's imperfections")->capture_default_str()->check(CLI::NonNegativeNumber);
  demos_cmd->add_option("--out", demo_out, "the log to write (LCM event log)")->required();
  demos_cmd->add_option("--n-step", demo_n_step, "n of the stored n-step fields (train rebuilds them with its own)")->capture_default_str()->check(CLI::Range(1, 1000));
  demos_cmd->add_option("--gamma", demo_gamma, "discount of the stored n-step fields")->capture_default_str()->check(CLI::Range(0.0, 1.0));
  std::string demo_from_log;
  bool demo_on_robot = false;
  robot_tools::RobotDemoOptions robot_demos;
  auto* from_log_opt = demos_cmd->add_option(
      "--from-log", demo_from_log,
      "convert an LCM log holding ROBOT_STATE and SCENE_STATE (lcm-logger of the robot bus: an arm moved by hand, "
      "teleoperated or scripted) into demonstrations, one per scene, with the joint P-controller");
  auto* robot_opt = demos_cmd->add_flag("--robot", demo_on_robot,
                                        "record on the arm: the scripted demonstrator drives it through ddpgfd-safety");
  from_log_opt->excludes(robot_opt);
  demos_cmd->add_option("--key-file", robot_demos.robot.key_file, "--robot: robot-bus key file");
  demos_cmd->add_option("--actor-id", robot_demos.actor_id, "--robot: this actor's source id (safety.actor_ids)")->capture_default_str();
  demos_cmd->add_option("--scene", robot_demos.robot.scene, "--robot: who answers scene resets: twin | operator")->capture_default_str();
  CLI::App* scene_cmd = app.add_subcommand(
      "scene", "a real cell's calibration tool: publish the socket pose on SCENE_STATE and answer robot actors' "
               "scene resets (asking the operator)");
  robot_tools::SceneToolOptions scene;
  std::vector<double> scene_pose;
  scene_cmd->add_option("--socket-pose", scene_pose, "the socket: x y z (m, base frame) qw qx qy qz")->required()->expected(7);
  scene_cmd->add_option("--key-file", scene.key_file, "robot-bus key file (operator and actor keys)")->required();
  scene_cmd->add_option("--operator-id", scene.operator_id, "this tool's source id")->capture_default_str();
  scene_cmd->add_option("--rate-hz", scene.rate_hz, "SCENE_STATE rate")->capture_default_str()->check(CLI::Range(0.1, 100.0));
  scene_cmd->add_flag("--accept-resets", scene.accept_resets, "answer reset requests at once, the pose unchanged (a fixed socket)");
  scene_cmd->add_option("--seconds", scene.seconds, "stop after (0: on SIGINT/SIGTERM)")->capture_default_str()->check(CLI::NonNegativeNumber);
  CLI::App* normalizer_cmd = app.add_subcommand(
      "normalizer", "write a task's observation normaliser (20 random-action episodes) for ddpgfd-learner --normalizer");
  std::string normalizer_task = "peg", normalizer_out;
  normalizer_cmd->add_option("--task", normalizer_task, "task: slot, peg, drive, clip, cable")->capture_default_str();
  normalizer_cmd->add_option("--out", normalizer_out, "the network file to write")->required();
  // The robot bus: the operator's clear, the key file, the demonstrator as a robot actor.
  bus::BusConfig robot_bus;
  CLI::App* safety_cmd = app.add_subcommand("safety", "the safety gate: key file, operator commands");
  safety_cmd->require_subcommand(1);
  CLI::App* keys_cmd = safety_cmd->add_subcommand("keys", "write a new robot-bus key file (a random key per role, mode 0600)");
  std::string keys_out;
  keys_cmd->add_option("--out", keys_out, "the key file to create (must not exist)")->required();
  CLI::App* clear_cmd = safety_cmd->add_subcommand(
      "clear", "ask the gate to clear its fault (granted only at rest, cause gone, fault >= 1 s old; then HOLD)");
  robot_tools::ClearOptions clear;
  clear_cmd->add_option("--key-file", clear.key_file, "robot-bus key file (operator and safety keys)")->required();
  clear_cmd->add_option("--operator-id", clear.operator_id, "this operator's source id")->capture_default_str();
  clear_cmd->add_option("--timeout-s", clear.timeout_s, "how long to wait for the gate")->capture_default_str()->check(CLI::PositiveNumber);
  CLI::App* security_cmd = app.add_subcommand("security", "DDS Security for the training domain");
  security_cmd->require_subcommand(1);
  CLI::App* security_init_cmd = security_cmd->add_subcommand(
      "init", "make a credentials directory: a CA, a certificate per role (replay, learner, actor, evaluator, mirror, "
              "tools), signed governance and permissions");
  std::string security_dir;
  security::CredentialsOptions security_options;
  security_init_cmd->add_option("DIR", security_dir, "the directory to create (must not exist or be empty)")->required();
  security_init_cmd->add_option("--days", security_options.days, "validity of certificates and grants")
      ->capture_default_str()->check(CLI::Range(1, 36500));
  CLI::App* demo_cmd = app.add_subcommand(
      "robot-demo", "drive the arm through the safety gate with the scripted demonstrator (AGENT_COMMAND at --rate-hz)");
  robot_tools::DemoOptions demo;
  int64_t robot_demo_seed = 1;
  demo_cmd->add_option("--key-file", demo.key_file, "robot-bus key file (actor, safety and driver keys)")->required();
  demo_cmd->add_option("--task", demo.task, "task: peg, drive, clip, cable (the scene the driver runs)")->capture_default_str();
  demo_cmd->add_option("--seed", robot_demo_seed, "the scene's seed (the twin's twin.seed)")->capture_default_str()->check(CLI::NonNegativeNumber);
  demo_cmd->add_option("--actor-id", demo.actor_id, "this actor's source id (in the gate's safety.actor_ids)")->capture_default_str();
  demo_cmd->add_option("--rate-hz", demo.rate_hz, "command rate")->capture_default_str()->check(CLI::Range(0.1, 100.0));
  demo_cmd->add_option("--max-steps", demo.max_steps, "commands before giving up")->capture_default_str()->check(CLI::Range(1, 100000));
  CLI::App* jog_cmd = app.add_subcommand("robot-jog", "move one joint through the safety gate (AGENT_COMMAND at --rate-hz)");
  robot_tools::JogOptions jog;
  jog_cmd->add_option("--key-file", jog.key_file, "robot-bus key file (actor, safety and driver keys)")->required();
  jog_cmd->add_option("--actor-id", jog.actor_id, "this actor's source id (in the gate's safety.actor_ids)")->capture_default_str();
  jog_cmd->add_option("--joint", jog.joint, "joint 0..6")->capture_default_str()->check(CLI::Range(0, 6));
  jog_cmd->add_option("--velocity", jog.velocity, "rad/s (the gate limits it)")->capture_default_str();
  jog_cmd->add_option("--flip-s", jog.flip_s, "reverse every this many seconds (0: never)")->capture_default_str()->check(CLI::NonNegativeNumber);
  jog_cmd->add_option("--rate-hz", jog.rate_hz, "command rate")->capture_default_str()->check(CLI::Range(0.1, 100.0));
  jog_cmd->add_option("--seconds", jog.seconds, "stop after (0: on SIGINT/SIGTERM)")->capture_default_str()->check(CLI::NonNegativeNumber);
  for (CLI::App* cmd : {clear_cmd, demo_cmd, jog_cmd, scene_cmd, demos_cmd}) {
    cmd->add_option("--lcm-robot-url", robot_bus.lcm_robot_url, "LCM URL of the robot bus")->capture_default_str();
  }
  // See what was learned: `ddpgfd eval` and `ddpgfd render` (tools/eval/eval_commands.h).
  const eval::EvalCommands see_what_was_learned(app);
  const status::StatusCommand fleet_status(app);
  if (auto code = ParseCommandLine(app, registry, argc, argv, train_cmd)) return *code;
  if (auto code = see_what_was_learned.Run()) return *code;
  if (auto code = fleet_status.Run()) return *code;
  if (keys_cmd->parsed()) {
    return ExitCodeOf([&] {
      if (Status s = msgs::WriteNewKeyFile(keys_out); !s.ok()) throw StartupError(s.message());
      std::printf("wrote %s: keys for the roles driver, safety, actor, operator (mode 0600)\n", keys_out.c_str());
      return 0;
    });
  }
  if (security_init_cmd->parsed()) {
    return ExitCodeOf([&] {
      security::MakeDdsCredentials(security_dir, security_options);
      std::printf("wrote %s: ca.pem, governance.p7s, permissions.p7s and ROLE/{cert,key}.pem for", security_dir.c_str());
      for (const auto& role : bus::DdsRoles()) std::printf(" %s", std::string(role.role).c_str());
      std::printf("; ca.key signs new certificates (keep it off the other hosts)\n");
      return 0;
    });
  }
  if (clear_cmd->parsed()) {
    return ExitCodeOf([&] {
      SetupLogging("ddpgfd", "warn");
      bus::Bus bus(robot_bus);
      return robot_tools::ClearFault(bus, clear);
    });
  }
  if (jog_cmd->parsed()) {
    return ExitCodeOf([&] {
      SetupLogging("ddpgfd", "info");
      BlockTerminationSignals();
      bus::Bus bus(robot_bus);
      robot_tools::JogJoint(bus, jog);
      return 0;
    });
  }
  if (demo_cmd->parsed()) {
    return ExitCodeOf([&] {
      SetupLogging("ddpgfd", "info");
      demo.seed = static_cast<uint64_t>(robot_demo_seed);
      bus::Bus bus(robot_bus);
      const robot_tools::DemoResult r = robot_tools::RunRobotDemo(bus, demo);
      std::printf("robot demo: %s (%s) after %d commands at %.2f Hz, goal distance %.4f\n",
                  r.success ? "success" : "no success", r.reason.c_str(), r.steps, r.rate_hz, r.goal_distance);
      return r.success ? 0 : 1;
    });
  }
  if (scene_cmd->parsed()) {
    return ExitCodeOf([&] {
      SetupLogging("ddpgfd", "info");
      BlockTerminationSignals();
      std::copy(scene_pose.begin(), scene_pose.end(), scene.pose.begin());
      scene.pose = robot_tools::CheckedScenePose(scene.pose, "--socket-pose");  // before any socket opens
      (void)msgs::RoleKey(scene.key_file, "operator");
      bus::Bus bus(robot_bus);
      const int64_t resets = robot_tools::RunSceneTool(bus, scene);
      std::printf("scene: stopped after answering %ld reset(s)\n", static_cast<long>(resets));
      return 0;
    });
  }
  if (normalizer_cmd->parsed()) {
    return ExitCodeOf([&] {
      SetupLogging("ddpgfd", "info");
      train::WriteNormalizer(normalizer_out, train::TaskNormalizer(normalizer_task));
      std::printf("wrote the %s observation normaliser to %s\n", normalizer_task.c_str(), normalizer_out.c_str());
      return 0;
    });
  }
  if (demos_cmd->parsed()) {
    return ExitCodeOf([&] {
      SetupLogging("ddpgfd", "info");
      core::DemoSet set;
      std::string how = "scripted";
      if (!demo_from_log.empty()) {
        demos::RobotLogSummary summary;
        set = demos::DemosFromRobotLog(demo_from_log, demo_task, &summary);
        std::printf("%s: %ld ROBOT_STATE and %ld SCENE_STATE events (%ld others); %d scene(s): %d demonstration(s), "
                    "%d without motion, %d without success; %ld action components clipped\n",
                    demo_from_log.c_str(), static_cast<long>(summary.robot_states), static_cast<long>(summary.scene_states),
                    static_cast<long>(summary.other_events), summary.segments, summary.successes, summary.without_motion,
                    summary.without_success, static_cast<long>(summary.clipped_actions));
        how = "converted";
      } else if (demo_on_robot) {
        // SIGINT ends the process (the gate then brings the silent agent's arm to rest).
        if (robot_demos.robot.key_file.empty()) throw StartupError("--robot: --key-file is required");
        robot_demos.task = demo_task;
        robot_demos.count = demo_count;
        robot_demos.seed = static_cast<uint64_t>(demo_seed);
        bus::Bus bus(robot_bus);
        set = robot_tools::RecordRobotDemos(bus, robot_demos);
        how = "robot";
      } else {
        set = demos::RecordDemos(demo_task, demo_count, static_cast<uint64_t>(demo_seed));
      }
      msgs::WriteDemoLog(demo_out, set, demo_n_step, demo_gamma);
      int64_t steps = 0;
      for (const auto& e : set.episodes) steps += static_cast<int64_t>(e.steps.size());
      std::printf("wrote %d %s %s demonstrations (%d attempts, %.1f steps on average) to %s\n",
                  static_cast<int>(set.episodes.size()), how.c_str(), set.task.c_str(), set.attempts,
                  static_cast<double>(steps) / static_cast<double>(set.episodes.size()), demo_out.c_str());
      return 0;
    });
  }
  return ExitCodeOf([&] {
    SetupLogging("ddpgfd", log_level);
    if (no_demos) config.demos = "0";
    if (config.out.empty()) throw StartupError("--out: an output directory is required");
    config.task_defaults = train::ApplyTaskDefaults(registry, config.task);
    config.Validate();
    spdlog::info("effective config:\n{}", registry.Dump());
    distributed.evaluator = !no_evaluator;
    if (use_robot) {
      robot.enabled = true;
      use_distributed = true;
      if (train_cmd->count("--actors") == 0) distributed.actors = 0;
    }
    const auto print = [](const std::string& line) { spdlog::info("{}", line); };
    // The stack reports every second: one line rewritten in place on a
    // terminal, a logged line every 10 s otherwise.
    int64_t reports = 0;
    const bool tty = isatty(STDERR_FILENO) != 0;
    const auto live = [&](const std::string& line) {
      if (tty) {
        std::fprintf(stderr, "\r%s\033[K", line.c_str());
        std::fflush(stderr);
      } else if (reports % 10 == 0) {
        print(line);
      }
      ++reports;
    };
    const auto result =
        use_distributed ? train::TrainDistributed(config, distributed, live) : train::Train(config, print);
    if (use_distributed && tty) std::fprintf(stderr, "\n");
    std::printf("final evaluation: %.1f%% success over %d episodes (mean return %.2f), %ld updates in %.1f s\n",
                100.0 * result.final_eval.success_rate, config.final_eval_episodes, result.final_eval.mean_return,
                static_cast<long>(result.updates), result.wall_s);
    std::printf("wrote %s/curve.csv, summary.json, policy.nn, curve.png%s\n", config.out.c_str(),
                use_robot ? ", robot_curve.csv" : "");
    return 0;
  });
}
