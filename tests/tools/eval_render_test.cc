// `ddpgfd eval` and `ddpgfd render` as a user runs them (the built binary).
// Expectations come from elsewhere than the commands' own output: the peg
// policy scored 94% over its run's 50 final episodes (docs/RESULTS.md "Sim to
// twin"), an arm that never moves cannot insert, a trainer's summary.json
// holds its final evaluation, and the frame count follows from the episode's
// length, the physics timestep and the frame rate.
#include <gif_lib.h>
#include <gtest/gtest.h>
#include <png.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "common/process/child_process.h"
#include "core/observation_normalizer.h"
#include "nn/mlp.h"
#include "nn/param_file.h"
#include "sim/insertion_env.h"
#include "tests/support/test_files.h"

namespace ddpgfd {
namespace {

namespace fs = std::filesystem;
using Args = std::vector<std::string>;

const std::string kDdpgfd = std::string(DDPGFD_BINARY_DIR) + "/tools/ddpgfd";
const std::string kPegPolicy = std::string(DDPGFD_SOURCE_DIR) + "/tests/data/peg_sim_policy.nn";

class EvalRender : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("ddpgfd-eval-render-" + std::to_string(getpid()) + "-" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }

  // Runs the command (stdout and stderr into one file); its exit code and output.
  std::pair<int, std::string> Run(const Args& argv, int64_t timeout_ms = 120'000) {
    const std::string log = Path("run-" + std::to_string(runs_++) + ".log");
    ChildProcess child(argv, log);
    const auto status = child.Wait(timeout_ms);
    return {status.value_or(-1), testing::Slurp(log)};
  }
  nlohmann::json EvalJson(const Args& extra) {
    Args argv{kDdpgfd, "eval", "--json"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    const auto [code, out] = Run(argv);
    EXPECT_EQ(code, 0) << out;
    const nlohmann::json j = nlohmann::json::parse(out, nullptr, false);
    EXPECT_TRUE(j.is_object()) << out;
    return j;
  }
  // A policy file whose actor outputs 0 for every observation: the arm never moves.
  std::string ZeroPolicy(int obs_dim, int act_dim, const std::string& name) {
    const nn::Mlp normalizer = core::ObservationNormalizer::Identity(obs_dim).AsNetwork();
    nn::Mlp actor(nn::MlpSpec{{obs_dim, 64, 64, act_dim}, nn::Activation::kTanh}, 1);
    actor.params().setZero();
    nn::SaveNetworks(Path(name), {{"normalizer", &normalizer, nullptr}, {"actor", &actor, nullptr}});
    return Path(name);
  }
  void ExpectExit2(const Args& argv, const std::string& needle) {
    const auto [code, out] = Run(argv);
    EXPECT_EQ(code, 2) << out;
    EXPECT_NE(out.find(needle), std::string::npos) << "no line naming '" << needle << "':\n" << out;
    EXPECT_LE(std::count(out.begin(), out.end(), '\n'), 1) << "more than one line:\n" << out;
  }

  fs::path dir_;
  int runs_ = 0;
};

TEST_F(EvalRender, PegPolicyInsertsInMostEpisodes) {
  // 94% over its run's 50 episodes: at least 7 of 10 here.
  const nlohmann::json j = EvalJson({"--policy", kPegPolicy, "--task", "peg", "--episodes", "10", "--seed", "1"});
  EXPECT_EQ(j["episodes"], 10);
  EXPECT_GE(j["successes"].get<int>(), 7) << j.dump();
  EXPECT_DOUBLE_EQ(j["success_rate"].get<double>(), j["successes"].get<double>() / 10.0);
  // A success ends the episode before the 30-step (5 s) limit.
  EXPECT_GT(j["mean_success_steps"].get<double>(), 0.0);
  EXPECT_LT(j["mean_success_steps"].get<double>(), 30.0);
  EXPECT_GT(j["mean_final_shaped"].get<double>(), 0.5);
  EXPECT_LE(j["mean_final_shaped"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(j["mean_return"].get<double>(), 10.0 * j["success_rate"].get<double>());  // sparse: +10 per success
  // Without --json: one line with the same numbers.
  const auto [code, out] = Run({kDdpgfd, "eval", "--policy", kPegPolicy, "--episodes", "10", "--seed", "1"});
  EXPECT_EQ(code, 0);
  char expected[64];
  std::snprintf(expected, sizeof(expected), "(%d of 10 episodes, seed 1)", j["successes"].get<int>());
  EXPECT_NE(out.find(expected), std::string::npos) << out;
}

TEST_F(EvalRender, ZeroPolicyNeverInserts) {
  const nlohmann::json j = EvalJson({"--policy", ZeroPolicy(35, 7, "zero.nn"), "--task", "peg", "--episodes", "5"});
  EXPECT_EQ(j["successes"], 0);
  EXPECT_EQ(j["mean_success_steps"], 0.0);
  EXPECT_LT(j["mean_final_shaped"].get<double>(), 0.5);  // the plug stays up at the start pose
}

// The rows of an --episodes-csv file, split at commas (header dropped).
std::vector<std::vector<std::string>> CsvRows(const std::string& path, std::string* header) {
  std::ifstream in(path);
  std::vector<std::vector<std::string>> rows;
  std::string line;
  std::getline(in, *header);
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    size_t start = 0;
    for (size_t comma; (comma = line.find(',', start)) != std::string::npos; start = comma + 1) {
      cells.push_back(line.substr(start, comma - start));
    }
    cells.push_back(line.substr(start));
    rows.push_back(cells);
  }
  return rows;
}

TEST_F(EvalRender, EpisodesCsvSaysHowAndWhereEachEpisodeEnded) {
  const nlohmann::json j = EvalJson({"--policy", kPegPolicy, "--task", "peg", "--episodes", "10", "--seed", "1",
                                     "--episodes-csv", Path("episodes.csv")});
  std::string header;
  const auto rows = CsvRows(Path("episodes.csv"), &header);
  EXPECT_EQ(header, "episode,seed,success,steps,final_shaped,goal_distance_mm,offset_x_mm,offset_y_mm,offset_z_mm");
  ASSERT_EQ(rows.size(), 10u);
  int successes = 0;
  double shaped = 0;
  for (size_t i = 0; i < rows.size(); ++i) {
    const auto& r = rows[i];
    ASSERT_EQ(r.size(), 9u) << i;
    EXPECT_EQ(std::stoi(r[0]), static_cast<int>(i));
    EXPECT_EQ(std::stoull(r[1]) - std::stoull(rows[0][1]), i);  // consecutive episode seeds
    const bool success = r[2] == "1";
    const int steps = std::stoi(r[3]);
    const double goal_mm = std::stod(r[5]);
    const double offset_mm = std::hypot(std::stod(r[6]), std::stod(r[7]), std::stod(r[8]));
    successes += success ? 1 : 0;
    shaped += std::stod(r[4]);
    if (success) {
      // Peg's goal: sum over its 2 sites of |g - x| < eps = 10 mm, so the mean
      // tip-to-goal vector is shorter than 5 mm; success ends the episode early.
      EXPECT_LT(goal_mm, 10.0) << i;
      EXPECT_LE(offset_mm, 5.0 + 1e-3) << i;
      EXPECT_LT(steps, 30) << i;
    } else {
      EXPECT_GE(goal_mm, 10.0) << i;
      EXPECT_EQ(steps, 30) << i;  // ran to the 5 s limit
    }
  }
  EXPECT_EQ(successes, j["successes"].get<int>());
  EXPECT_NEAR(shaped / 10.0, j["mean_final_shaped"].get<double>(), 1e-5);

  // An arm that never moves ends every episode where it started: well above
  // the socket (start c ~ 0.38 m over peg's 2 sites: ~19 cm each).
  EvalJson({"--policy", ZeroPolicy(35, 7, "zero.nn"), "--task", "peg", "--episodes", "3", "--episodes-csv",
            Path("zero.csv")});
  const auto zero = CsvRows(Path("zero.csv"), &header);
  ASSERT_EQ(zero.size(), 3u);
  for (const auto& r : zero) {
    EXPECT_EQ(r[2], "0");
    EXPECT_EQ(r[3], "30");
    EXPECT_GT(std::stod(r[8]), 100.0);  // mm above the goal along the socket's axis
  }
}

TEST_F(EvalRender, RepeatsTheTrainersFinalEvaluation) {
  // Behaviour cloning on the built-in slot task, stopped early: a policy that
  // inserts in some episodes (40% with this seed), made in a second. eval
  // --seed S --episodes N is `ddpgfd train --seed S`'s final evaluation.
  const auto [code, out] = Run({kDdpgfd, "train", "--task", "slot", "--algo", "bc", "--pretrain-updates", "30",
                                "--env-steps", "1", "--updates-per-step", "1", "--seed", "3", "--final-eval-episodes",
                                "20", "--out", Path("run")});
  ASSERT_EQ(code, 0) << out;
  std::ifstream in(Path("run/summary.json"));
  const nlohmann::json summary = nlohmann::json::parse(in);
  const nlohmann::json j =
      EvalJson({"--policy", Path("run/policy.nn"), "--task", "slot", "--episodes", "20", "--seed", "3"});
  EXPECT_GT(summary["final_eval_success"].get<double>(), 0.0);  // a policy in between: the counts say something
  EXPECT_LT(summary["final_eval_success"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(j["success_rate"].get<double>(), summary["final_eval_success"].get<double>());
  EXPECT_NEAR(j["mean_return"].get<double>(), summary["final_eval_mean_return"].get<double>(), 1e-4);
  EXPECT_NEAR(j["mean_final_shaped"].get<double>(), summary["final_eval_mean_shaped"].get<double>(), 1e-4);
  EXPECT_NEAR(j["mean_success_steps"].get<double>(), summary["steps_per_success"].get<double>(), 1e-9);
  // The slot task has no socket: its episodes CSV leaves the goal and offset columns empty.
  EvalJson({"--policy", Path("run/policy.nn"), "--task", "slot", "--episodes", "2", "--episodes-csv", Path("slot.csv")});
  std::string header;
  const auto rows = CsvRows(Path("slot.csv"), &header);
  ASSERT_EQ(rows.size(), 2u);
  for (const auto& r : rows) {
    ASSERT_EQ(r.size(), 9u);
    for (size_t k = 5; k < 9; ++k) EXPECT_EQ(r[k], "") << k;
  }
}

TEST_F(EvalRender, TraceHasARowPerStepEndingWhereTheEpisodesCsvSays) {
  EvalJson({"--policy", kPegPolicy, "--task", "peg", "--episodes", "4", "--seed", "1", "--episodes-csv",
            Path("ends.csv"), "--trace", Path("trace.csv")});
  std::string header;
  const auto ends = CsvRows(Path("ends.csv"), &header);
  const auto trace = CsvRows(Path("trace.csv"), &header);
  // Peg's one joint of its own, its spin about its axis, after the offsets.
  // The file holds the critic ddpgfd train kept: Q(s, a) and dQ/da last.
  EXPECT_EQ(header,
            "episode,step,a0,a1,a2,a3,a4,a5,a6,shaped,success,goal_distance_mm,offset_x_mm,offset_y_mm,offset_z_mm,"
            "plug_spin,q,dq_da0,dq_da1,dq_da2,dq_da3,dq_da4,dq_da5,dq_da6");
  ASSERT_EQ(ends.size(), 4u);
  size_t row = 0;
  int inserted = 0;
  for (size_t e = 0; e < ends.size(); ++e) {
    const int steps = std::stoi(ends[e][3]);
    for (int t = 0; t < steps; ++t, ++row) {
      ASSERT_LT(row, trace.size());
      const auto& r = trace[row];
      ASSERT_EQ(r.size(), 24u) << row;
      // The sparse reward pays +10 for the step that inserts and ends the
      // episode there (docs/SIMULATION.md): a critic that learned peg values
      // that step's action near 10.
      if (t == steps - 1 && ends[e][2] == "1") {
        ++inserted;
        EXPECT_NEAR(std::stod(r[16]), 10.0, 2.0) << row;
      }
      EXPECT_EQ(std::stoi(r[0]), static_cast<int>(e));
      EXPECT_EQ(std::stoi(r[1]), t);
      for (size_t k = 2; k < 9; ++k) EXPECT_LE(std::abs(std::stod(r[k])), 1.0) << row;  // the actor's tanh
      const bool last = t == steps - 1;
      // Success ends the episode: only its last step can say 1.
      EXPECT_EQ(r[10], last ? ends[e][2] : "0") << row;
      if (last) {  // the episode's end, as the episodes CSV reports it
        EXPECT_NEAR(std::stod(r[9]), std::stod(ends[e][4]), 1e-5);
        for (size_t k = 0; k < 4; ++k) EXPECT_EQ(r[11 + k], ends[e][5 + k]) << row;
      }
    }
  }
  EXPECT_EQ(row, trace.size());  // nothing after the last episode's last step
  EXPECT_GE(inserted, 2);  // the policy inserts 94% of the time (above)

  // Clip's prongs are named after the offsets. An arm that never moves holds
  // the clip in free air: every action 0, the prongs at their springs' rest
  // (clip_plug.xml: springref -0.1 and +0.1 rad), 30 steps per episode.
  EvalJson({"--policy", ZeroPolicy(35, 7, "zero.nn"), "--task", "clip", "--episodes", "2", "--trace",
            Path("clip.csv")});
  const auto clip = CsvRows(Path("clip.csv"), &header);
  EXPECT_EQ(header.substr(header.size() - 16), ",prong_p,prong_n");
  ASSERT_EQ(clip.size(), 60u);
  for (const auto& r : clip) {
    ASSERT_EQ(r.size(), 17u);
    for (size_t k = 2; k < 9; ++k) EXPECT_EQ(std::stod(r[k]), 0.0);
    EXPECT_NEAR(std::stod(r[15]), -0.1, 0.01);
    EXPECT_NEAR(std::stod(r[16]), 0.1, 0.01);
  }
}

TEST_F(EvalRender, TraceQAndItsActionGradientAreTheCriticsAtTheStepsAction) {
  // Peg's actor beside a hand-made critic, non-linear in the action and blind
  // to the observation:
  //   Q = 0.2 + 0.3 relu(a0 + 0.5 a1) - 0.7 relu(-a1 + 2 a6 + 0.1)
  //   dQ/da = 0.3 [h0 > 0] (1, 0.5, 0, 0, 0, 0, 0) - 0.7 [h1 > 0] (0, -1, 0, 0, 0, 0, 2)
  // worked out here from the trace's own action columns.
  std::vector<nn::LoadedNetwork> peg = nn::LoadNetworks(kPegPolicy);
  nn::Mlp critic(nn::MlpSpec{{42, 2, 1}}, 1);
  critic.params().setZero();
  auto& p = critic.params();
  p[35] = 1.0f, p[36] = 0.5f;                  // W1 row 0, action columns
  p[42 + 36] = -1.0f, p[42 + 41] = 2.0f;       // W1 row 1
  p[84] = 0.0f, p[85] = 0.1f;                  // b1
  p[86] = 0.3f, p[87] = -0.7f, p[88] = 0.2f;  // W2, b2
  const nn::Mlp& normalizer = peg[0].name == "normalizer" ? peg[0].network : peg[1].network;
  const nn::Mlp& actor = peg[0].name == "actor" ? peg[0].network : peg[1].network;
  nn::SaveNetworks(Path("hand-critic.nn"),
                   {{"normalizer", &normalizer, nullptr}, {"actor", &actor, nullptr}, {"critic", &critic, nullptr}});
  EvalJson({"--policy", Path("hand-critic.nn"), "--task", "peg", "--episodes", "2", "--trace", Path("q.csv")});
  std::string header;
  const auto rows = CsvRows(Path("q.csv"), &header);
  ASSERT_GE(rows.size(), 2u);
  int checked = 0;
  for (const auto& r : rows) {
    ASSERT_EQ(r.size(), 24u);
    double a[7];
    for (int i = 0; i < 7; ++i) a[i] = std::stod(r[2 + static_cast<size_t>(i)]);
    const double h0 = a[0] + 0.5 * a[1], h1 = -a[1] + 2 * a[6] + 0.1;
    if (std::abs(h0) < 1e-3 || std::abs(h1) < 1e-3) continue;  // at a kink the 4-decimal action decides
    const double q = 0.2 + 0.3 * std::max(h0, 0.0) - 0.7 * std::max(h1, 0.0);
    EXPECT_NEAR(std::stod(r[16]), q, 1e-3);
    const double g0 = h0 > 0 ? 0.3 : 0.0, g1 = h1 > 0 ? -0.7 : 0.0;
    const double grad[7] = {g0, 0.5 * g0 - g1, 0, 0, 0, 0, 2 * g1};
    for (size_t i = 0; i < 7; ++i) EXPECT_NEAR(std::stod(r[17 + i]), grad[i], 1e-5) << i;
    ++checked;
  }
  EXPECT_GE(checked, static_cast<int>(rows.size()) / 2);
  // A critic made for another task's sizes is refused.
  nn::Mlp wrong(nn::MlpSpec{{40, 2, 1}}, 1);
  nn::SaveNetworks(Path("wrong-critic.nn"),
                   {{"normalizer", &normalizer, nullptr}, {"actor", &actor, nullptr}, {"critic", &wrong, nullptr}});
  ExpectExit2({kDdpgfd, "eval", "--policy", Path("wrong-critic.nn"), "--task", "peg", "--trace", Path("t.csv")},
              "its critic does not fit the task");
}

TEST_F(EvalRender, EvalBadInputIsOneLineAndExit2) {
  ExpectExit2({kDdpgfd, "eval", "--policy", Path("missing.nn"), "--task", "peg"}, Path("missing.nn"));
  ExpectExit2({kDdpgfd, "eval", "--policy", kPegPolicy, "--task", "slot"}, "do not fit the task");
  ExpectExit2({kDdpgfd, "eval", "--policy", ZeroPolicy(2, 2, "slot-sized.nn"), "--task", "peg"}, "do not fit the task");
  ExpectExit2({kDdpgfd, "eval", "--policy", kPegPolicy, "--task", "nosuch"}, "unknown task 'nosuch'");
  std::ofstream(Path("junk.nn")) << "not a network file\n";
  ExpectExit2({kDdpgfd, "eval", "--policy", Path("junk.nn")}, "not a ddpgfd network file");
  ExpectExit2({kDdpgfd, "eval", "--policy", kPegPolicy, "--episodes", "0"}, "--episodes");
  ExpectExit2({kDdpgfd, "eval", "--policy", kPegPolicy, "--episodes-csv", Path("no/such/dir/e.csv")},
              "--episodes-csv");
  ExpectExit2({kDdpgfd, "eval", "--policy", kPegPolicy, "--trace", Path("no/such/dir/t.csv")}, "--trace");
  ExpectExit2({kDdpgfd, "eval", "--policy", kPegPolicy, "--robot", "--trace", Path("t.csv")},
              "--trace: only in simulation");
  ExpectExit2({kDdpgfd, "eval", "--policy", kPegPolicy, "--robot", "--episodes-csv", Path("e.csv")},
              "--episodes-csv: only in simulation");
  ExpectExit2({kDdpgfd, "eval", "--policy", kPegPolicy, "--robot"}, "--robot.key_file");
  ExpectExit2({kDdpgfd, "eval", "--policy", kPegPolicy, "--robot", "--robot.key_file", Path("no.keys")}, Path("no.keys"));
}

struct Png {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;
};

Png ReadPng(const std::string& path) {
  Png p;
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  if (png_image_begin_read_from_file(&image, path.c_str()) == 0) return p;
  image.format = PNG_FORMAT_RGB;
  p.rgb.resize(PNG_IMAGE_SIZE(image));
  if (png_image_finish_read(&image, nullptr, p.rgb.data(), 0, nullptr) == 0) return {};
  p.width = static_cast<int>(image.width);
  p.height = static_cast<int>(image.height);
  return p;
}

double LumaStdDev(const Png& p) {
  double sum = 0, sum2 = 0;
  const size_t n = p.rgb.size() / 3;
  for (size_t i = 0; i < n; ++i) {
    const double y = 0.299 * p.rgb[3 * i] + 0.587 * p.rgb[3 * i + 1] + 0.114 * p.rgb[3 * i + 2];
    sum += y;
    sum2 += y * y;
  }
  const double mean = sum / static_cast<double>(n);
  return std::sqrt(std::max(0.0, sum2 / static_cast<double>(n) - mean * mean));
}

double MeanAbsDiff(const Png& a, const Png& b) {
  double d = 0;
  for (size_t i = 0; i < a.rgb.size(); ++i) d += std::abs(static_cast<int>(a.rgb[i]) - static_cast<int>(b.rgb[i]));
  return d / static_cast<double>(a.rgb.size());
}

TEST_F(EvalRender, RenderWritesFramesAndAGifOfTheInsertion) {
  const std::string out = Path("render");
  const auto [code, text] = Run({kDdpgfd, "render", "--policy", kPegPolicy, "--task", "peg", "--out", out, "--episodes",
                                 "1", "--width", "160", "--height", "120", "--fps", "25", "--seed", "1"});
  ASSERT_EQ(code, 0) << text;
  std::ifstream in(out + "/render.json");
  const nlohmann::json r = nlohmann::json::parse(in);
  ASSERT_EQ(r["episodes"].size(), 1u);
  const nlohmann::json& e = r["episodes"][0];
  // The same episode as eval's first with the same seed.
  const nlohmann::json first = EvalJson({"--policy", kPegPolicy, "--task", "peg", "--episodes", "1", "--seed", "1"});
  EXPECT_EQ(e["success"].get<bool>(), first["successes"].get<int>() == 1);
  const int steps = e["steps"].get<int>();
  ASSERT_GT(steps, 0);
  ASSERT_LE(steps, 30);
  // Frames: one every 1/25 s of simulated time from the reset, plus the final
  // state when the episode does not end on a frame time.
  sim::InsertionEnv env(sim::GetInsertionTask("peg"));
  const double episode_s = steps * env.physics_per_control() * env.model()->opt.timestep;
  const int on_grid = static_cast<int>(std::floor(episode_s / 0.04 + 1e-6)) + 1;
  const int expected_frames = on_grid + (episode_s - (on_grid - 1) * 0.04 > 1e-6 ? 1 : 0);
  EXPECT_EQ(e["frames"].get<int>(), expected_frames);
  int pngs = 0;
  for (const auto& f : fs::directory_iterator(out + "/episode_000")) pngs += f.path().extension() == ".png" ? 1 : 0;
  EXPECT_EQ(pngs, expected_frames);
  const Png first_frame = ReadPng(out + "/episode_000/frame_0000.png");
  char last_name[64];
  std::snprintf(last_name, sizeof(last_name), "/episode_000/frame_%04d.png", expected_frames - 1);
  const Png last_frame = ReadPng(out + last_name);
  ASSERT_EQ(first_frame.width, 160);
  ASSERT_EQ(first_frame.height, 120);
  ASSERT_EQ(last_frame.width, 160);
  ASSERT_EQ(last_frame.height, 120);
  // Not blank: a lit scene (the table, the arm) has contrast; and the arm moves.
  EXPECT_GT(LumaStdDev(first_frame), 20.0);
  EXPECT_GT(MeanAbsDiff(first_frame, last_frame), 2.0);
  // The GIF: the same frames, 4/100 s each (25 fps), the last one held.
  int error = 0;
  GifFileType* gif = DGifOpenFileName((out + "/episode_000.gif").c_str(), &error);
  ASSERT_NE(gif, nullptr) << GifErrorString(error);
  ASSERT_EQ(DGifSlurp(gif), GIF_OK);
  EXPECT_EQ(gif->SWidth, 160);
  EXPECT_EQ(gif->SHeight, 120);
  EXPECT_EQ(gif->ImageCount, expected_frames);
  for (int i = 0; i < gif->ImageCount; ++i) {
    GraphicsControlBlock gcb{};
    ASSERT_EQ(DGifSavedExtensionToGCB(gif, i, &gcb), GIF_OK);
    EXPECT_EQ(gcb.DelayTime, i + 1 == gif->ImageCount ? 100 : 4) << "frame " << i;
  }
  DGifCloseFile(gif, &error);
  EXPECT_NE(text.find(out + "/episode_000.gif"), std::string::npos) << "the output names the GIF:\n" << text;
}

TEST_F(EvalRender, RenderFailsClearlyWithoutAnOpenGLContext) {
  // No EGL vendor library: libglvnd finds no implementation.
  ExpectExit2({"/usr/bin/env", "__EGL_VENDOR_LIBRARY_FILENAMES=" + Path("none.json"), kDdpgfd, "render", "--policy",
               kPegPolicy, "--task", "peg", "--out", Path("render")},
              "no OpenGL context");
  EXPECT_FALSE(fs::exists(Path("render"))) << "nothing is written without a context";
  ExpectExit2({kDdpgfd, "render", "--policy", kPegPolicy, "--task", "slot", "--out", Path("render")}, "no MuJoCo scene");
  ExpectExit2({kDdpgfd, "render", "--policy", Path("missing.nn"), "--task", "peg", "--out", Path("render")},
              Path("missing.nn"));
  ExpectExit2({kDdpgfd, "render", "--policy", kPegPolicy, "--task", "peg", "--out", Path("render"), "--width", "8"},
              "--width");
}

}  // namespace
}  // namespace ddpgfd
