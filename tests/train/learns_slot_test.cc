// Fixed seed, well under 60 s: DDPGfD from 10 demonstrations solves the
// built-in slot task (>= 90% of 50 evaluation episodes) and DDPG without
// demonstrations, same budget, stays far below.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "common/error.h"
#include "nn/param_file.h"
#include "msgs/demo_log.h"
#include "tools/demos/demo_recorder.h"
#include "tools/train/in_process_trainer.h"

namespace ddpgfd::train {
namespace {

TrainConfig Budget() {
  TrainConfig c;
  c.seed = 1;
  c.env_steps = 1000;
  c.eval_every = 500;
  c.eval_episodes = 10;
  c.final_eval_episodes = 50;
  return c;
}

TEST(LearnsSlot, DdpgfdSucceedsAndDdpgDoesNot) {
  TrainConfig fd = Budget();
  fd.demos = "10";
  const TrainResult with_demos = Train(fd);
  TrainConfig ddpg = Budget();
  ddpg.demos = "0";
  const TrainResult without = Train(ddpg);
  std::cout << "DDPGfD " << with_demos.final_eval.success_rate << " in " << with_demos.wall_s << " s, DDPG "
            << without.final_eval.success_rate << " in " << without.wall_s << " s\n";
  EXPECT_GE(with_demos.demo_success, 0.9);
  EXPECT_GE(with_demos.final_eval.success_rate, 0.9);
  EXPECT_LE(without.final_eval.success_rate, with_demos.final_eval.success_rate - 0.5);
  EXPECT_EQ(with_demos.env_steps, 1000);
  EXPECT_EQ(with_demos.updates, fd.pretrain_updates + 1000 * fd.updates_per_step);
}

// DDPG without demonstrations never finds the slot on seed 1 (the test
// above); with the demonstrator taking over a third of the training episodes
// its finishes become demonstrations and the agent learns from them.
TEST(LearnsSlot, TakeoversTeachDdpgWithoutRecordedDemonstrations) {
  TrainConfig c = Budget();
  c.demos = "0";
  const TrainResult without = Train(c);
  c.takeover = 0.3;
  std::vector<std::string> lines;
  const TrainResult with = Train(c, [&](const std::string& line) { lines.push_back(line); });
  std::cout << "DDPG " << without.final_eval.success_rate << ", with takeovers " << with.final_eval.success_rate
            << "; takeovers " << with.takeovers.takeovers << ", in " << with.takeovers.successes << ", steps "
            << with.takeovers.steps << ", as demonstrations " << with.takeovers.demo_steps << "\n";
  EXPECT_EQ(without.takeovers.takeovers, 0);
  EXPECT_EQ(without.takeovers.steps, 0);
  EXPECT_GE(with.final_eval.success_rate, 0.9);
  EXPECT_GE(with.final_eval.success_rate, without.final_eval.success_rate + 0.5);
  // 1000 steps of <= 30-step agent episodes are >= 33 episodes (more: the
  // agent succeeds, a takeover's part may run longer); 0.3 of them, 5 sigma
  // of a binomial below: at least 3 takeovers; at most one per 1 + 1 steps.
  EXPECT_GE(with.takeovers.takeovers, 3);
  EXPECT_LE(with.takeovers.takeovers, 500);
  // The slot demonstrator succeeds in >= 90% of its recorded attempts (the
  // test above); from the agent's states it is no worse than from the start.
  EXPECT_GE(with.takeovers.successes, with.takeovers.takeovers * 8 / 10);
  // Each finish is stored whole as a demonstration, a part is >= 1 step, and
  // the demonstrator's parts are where its steps went.
  EXPECT_GE(with.takeovers.demo_steps, with.takeovers.successes);
  EXPECT_LE(with.takeovers.demo_steps, with.takeovers.steps);
  EXPECT_LE(with.takeovers.steps, c.env_steps);
  ASSERT_FALSE(lines.empty());
  EXPECT_NE(lines.back().find("takeovers " + std::to_string(with.takeovers.takeovers) + " ("), std::string::npos)
      << lines.back();
}

TEST(LearnsSlot, BehaviourCloningBaselineRunsOnTheSameDemos) {
  TrainConfig bc = Budget();
  bc.algo = Algo::kBc;
  bc.env_steps = 100;
  const TrainResult r = Train(bc);
  EXPECT_EQ(r.env_steps, 0);  // BC never acts while it learns
  EXPECT_EQ(r.updates, bc.pretrain_updates + 100 * bc.updates_per_step);
  EXPECT_GE(r.final_eval.success_rate, 0.5);
}

TEST(LearnsSlot, WritesCurveSummaryPolicyAndPng) {
  TrainConfig c = Budget();
  c.env_steps = 100;
  c.eval_every = 50;
  c.noise_correlation = 0.5;  // recorded with the rest of the settings
  c.learner.reset_every = 1000000;  // recorded too (this run's ~4,000 updates reach none)
  c.learner.resets = 3;
  c.takeover = 0.5;  // and what the takeovers did
  c.out = ::testing::TempDir() + "/ddpgfd_train_out";
  std::filesystem::remove_all(c.out);
  const TrainResult result = Train(c);
  std::ifstream csv(c.out + "/curve.csv");
  std::string line;
  std::vector<std::string> lines;
  while (std::getline(csv, line)) lines.push_back(line);
  ASSERT_EQ(lines.size(), 4u);  // header + steps 0, 50, 100
  EXPECT_EQ(lines[0], "env_step,success_rate,mean_return,mean_shaped,wall_s");
  EXPECT_EQ(lines[3].substr(0, 4), "100,");
  ASSERT_TRUE(std::filesystem::exists(c.out + "/summary.json"));
  const nlohmann::json summary = nlohmann::json::parse(std::ifstream(c.out + "/summary.json"));
  // Each point's wall time: after the previous one's, within the run's; the
  // first point at >= 90% (read from the file) is the summary's *_to_90.
  double last_wall = 0;
  nlohmann::json steps_to_90 = nullptr, wall_to_90 = nullptr;
  for (size_t i = 1; i < lines.size(); ++i) {
    std::istringstream row(lines[i]);
    std::string step, success, ret, shaped, wall;
    std::getline(row, step, ',');
    std::getline(row, success, ',');
    std::getline(row, ret, ',');
    std::getline(row, shaped, ',');
    std::getline(row, wall, ',');
    EXPECT_GT(std::stod(wall), last_wall) << lines[i];
    last_wall = std::stod(wall);
    if (steps_to_90.is_null() && std::stod(success) >= 0.9) {
      steps_to_90 = std::stoll(step);
      wall_to_90 = std::stod(wall);
    }
  }
  EXPECT_LE(last_wall, summary["wall_s"].get<double>());
  EXPECT_EQ(summary["env_steps_to_90"], steps_to_90);
  if (!wall_to_90.is_null()) EXPECT_NEAR(summary["wall_s_to_90"].get<double>(), wall_to_90.get<double>(), 1e-3);
  else EXPECT_TRUE(summary["wall_s_to_90"].is_null());
  EXPECT_EQ(summary["config"]["noise_correlation"].get<double>(), 0.5);
  EXPECT_EQ(summary["config"]["reset_every"].get<int64_t>(), 1000000);
  EXPECT_EQ(summary["config"]["resets"].get<int>(), 3);
  EXPECT_EQ(summary["config"]["takeover"].get<double>(), 0.5);
  EXPECT_GE(result.takeovers.takeovers, 1);  // 100 steps are >= 3 episodes, each taken over with 1/2
  EXPECT_EQ(summary["takeovers"]["episodes"].get<int64_t>(), result.takeovers.takeovers);
  EXPECT_EQ(summary["takeovers"]["successes"].get<int64_t>(), result.takeovers.successes);
  EXPECT_EQ(summary["takeovers"]["steps"].get<int64_t>(), result.takeovers.steps);
  EXPECT_EQ(summary["takeovers"]["demo_steps"].get<int64_t>(), result.takeovers.demo_steps);
  EXPECT_GT(std::filesystem::file_size(c.out + "/policy.nn"), 1000u);
  EXPECT_GT(std::filesystem::file_size(c.out + "/curve.png"), 1000u);
}

TEST(LearnsSlot, TrainingFromADemonstrationLogEqualsRecordingInProcess) {
  // The same demonstrations through an LCM log (rebuilt n-step fields, the
  // run's reward) train exactly as when recorded in the process.
  const std::string log = ::testing::TempDir() + "/ddpgfd_slot_demos.lcmlog";
  TrainConfig in_process = Budget();
  in_process.env_steps = 300;
  in_process.eval_every = 100;
  in_process.demos = "10";
  // What Train records for seed 1, stored with other n-step settings.
  msgs::WriteDemoLog(log, demos::RecordDemos("slot", 10, 1), 3, 0.5f);
  TrainConfig from_log = in_process;
  from_log.demos = log;
  const TrainResult a = Train(in_process);
  const TrainResult b = Train(from_log);
  EXPECT_EQ(b.demos, 10);
  EXPECT_EQ(a.demo_mean_steps, b.demo_mean_steps);
  ASSERT_EQ(a.curve.size(), b.curve.size());
  for (size_t i = 0; i < a.curve.size(); ++i) {
    EXPECT_EQ(a.curve[i].success_rate, b.curve[i].success_rate);
    EXPECT_EQ(a.curve[i].mean_return, b.curve[i].mean_return);
  }
  EXPECT_EQ(a.final_eval.mean_shaped, b.final_eval.mean_shaped);
  // A log of another task is refused by name.
  TrainConfig wrong = in_process;
  wrong.task = "peg";
  wrong.demos = log;
  try {
    Train(wrong);
    FAIL();
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("not 'peg'"), std::string::npos) << e.what();
  }
  // A log of the task whose observations have another size (recorded by a
  // build whose task observed more) is refused, naming both sizes.
  core::DemoSet longer = demos::RecordDemos("slot", 3, 1);
  for (auto& episode : longer.episodes) {
    for (auto& step : episode.steps) step.s.push_back(0.0f);
    episode.final_obs.push_back(0.0f);
  }
  const std::string longer_log = ::testing::TempDir() + "/ddpgfd_slot_demos_3.lcmlog";
  msgs::WriteDemoLog(longer_log, longer, 3, 0.5f);
  TrainConfig mismatched = in_process;
  mismatched.demos = longer_log;
  try {
    Train(mismatched);
    FAIL();
  } catch (const StartupError& e) {
    EXPECT_NE(std::string(e.what()).find("observations of 3 values"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("'slot' observes 2"), std::string::npos) << e.what();
  }
}

TEST(LearnsSlot, EvaluationsDoNotDisturbTraining) {
  // Curve points every 20 or every 120 steps: the same training, so the same
  // policy, bit for bit (evaluations run in their own environment).
  TrainConfig often = Budget();
  often.env_steps = 120;
  often.eval_every = 20;
  often.eval_episodes = 2;
  often.final_eval_episodes = 2;
  often.out = ::testing::TempDir() + "/ddpgfd_eval_often";
  TrainConfig rarely = often;
  rarely.eval_every = 120;
  rarely.out = ::testing::TempDir() + "/ddpgfd_eval_rarely";
  const TrainResult a = Train(often);
  const TrainResult b = Train(rarely);
  EXPECT_EQ(a.curve.size(), 7u);
  EXPECT_EQ(b.curve.size(), 2u);
  auto bytes = [](const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  const std::string policy_a = bytes(often.out + "/policy.nn");
  EXPECT_GT(policy_a.size(), 1000u);
  EXPECT_TRUE(policy_a == bytes(rarely.out + "/policy.nn"));
}

TEST(LearnsSlot, PolicyFileCarriesTheObservationNormalizer) {
  TrainConfig c = Budget();
  c.env_steps = 50;
  c.eval_every = 50;
  c.hidden = {32, 16};
  c.out = ::testing::TempDir() + "/ddpgfd_train_norm";
  Train(c);
  const auto networks = nn::LoadNetworks(c.out + "/policy.nn");
  ASSERT_EQ(networks.size(), 3u);
  EXPECT_EQ(networks[0].name, "normalizer");
  EXPECT_EQ(networks[0].network.spec().sizes, (std::vector<int>{2, 2}));
  EXPECT_EQ(networks[1].name, "actor");
  EXPECT_EQ(networks[1].network.spec().sizes, (std::vector<int>{2, 32, 16, 2}));
}

TEST(LearnsSlot, DemoFractionFixesTheDemonstrationsShareOfEveryBatch) {
  // --replay.demo_fraction 0.75: 48 of every 64 items are demonstrations
  // (the progress line's "demos" is the latest batch's share), where one
  // prioritized draw lets the share follow the regions' masses.
  TrainConfig c = Budget();
  c.env_steps = 400;
  c.eval_every = 200;
  c.eval_episodes = 1;
  c.final_eval_episodes = 1;
  c.replay.demo_fraction = 0.75;
  std::vector<std::string> lines;
  Train(c, [&](const std::string& line) { lines.push_back(line); });
  ASSERT_EQ(lines.size(), 3u);  // steps 0, 200, 400
  for (size_t i = 1; i < lines.size(); ++i) EXPECT_NE(lines[i].find("demos 0.75 "), std::string::npos) << lines[i];
}

TEST(LearnsSlot, BadConfigNamesTheFlag) {
  {
    // Enumerations are parsed once, from the flag: an unknown name is refused there.
    TrainConfig c = Budget();
    ConfigRegistry registry;
    RegisterTrainConfig(registry, c);
    CLI::App app;
    registry.AddToCli(app);
    const char* argv[] = {"ddpgfd", "--reward", "dense"};
    app.parse(3, argv);
    try {
      registry.ApplyParsedCli();
      FAIL();
    } catch (const StartupError& e) {
      EXPECT_NE(std::string(e.what()).find("--reward"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("sparse | shaped"), std::string::npos) << e.what();
    }
  }
  for (const auto& [field, expect] : std::vector<std::pair<std::string, std::string>>{
           {"demos", "--demos"}, {"hidden", "--hidden"}, {"demo_fraction", "--replay.demo_fraction: must be in [0, 1)"},
           {"demo_fraction without demos", "--replay.demo_fraction needs demonstrations"},
           {"takeover", "--takeover: must be in [0, 1]"}, {"takeover with bc", "--takeover: --algo bc never acts"}}) {
    TrainConfig bad = Budget();
    if (field == "demos") bad.demos = "/no/such/demos.lcmlog";
    if (field == "hidden") bad.hidden = {64, 0};
    if (field == "demo_fraction") bad.replay.demo_fraction = 1.0;
    if (field == "demo_fraction without demos") bad.replay.demo_fraction = 0.5, bad.demos = "0";
    if (field == "takeover") bad.takeover = -0.1;
    if (field == "takeover with bc") bad.takeover = 0.5, bad.algo = Algo::kBc;
    try {
      Train(bad);
      ADD_FAILURE() << field;
    } catch (const std::exception& e) {
      EXPECT_NE(std::string(e.what()).find(expect), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace ddpgfd::train
