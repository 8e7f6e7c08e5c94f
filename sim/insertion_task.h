#pragma once

#include <array>
#include <string>
#include <vector>

namespace ddpgfd::sim {

// What distinguishes one insertion task: its model files, the sites the
// rewards measure, and the reward constants. The numbers are documented in
// docs/SIMULATION.md; the site positions live in the MJCF.
struct InsertionTaskSpec {
  std::string name;       // peg | drive | clip | cable
  std::string model_file; // top-level MJCF in sim/models
  std::string plug_file;  // served to sawyer.xml as plug.xml
  std::string plug_body;  // whose pose the observation reports
  // Tip site i on the plug belongs to goal site i and opening site i on the socket.
  std::vector<std::string> tips, goals, openings;
  std::vector<double> w_goal, w_open;  // W_g, W_o: one weight per site pair
  double sparse_eps = 0.01;            // epsilon of the sparse reward (weighted metres)
  // Shaped: r = min(1, max(0, -alpha log(beta (c_o + c_g)))).
  double shaped_alpha = 0.25;
  double shaped_beta = 2.0;
  // Socket pose randomisation at reset: uniform offsets around the model's pose.
  double socket_range_xy = 0.02;   // +- metres in x and y
  double socket_range_yaw = 0.0;   // +- radians about z
  // Arm start: the home pose plus Gaussian joint noise.
  std::array<double, 7> home_q{0, -1.18, 0, 2.18, 0, 0.57, 3.3161};
  double home_noise = 0.02;        // rad
  // How the scripted demonstrator moves (sim/insertion_demonstrator.h), each
  // value drawn per episode. The defaults are a fair operator; drive's are
  // poor, as the paper's drive demonstrations were: slow, hesitant, imprecise.
  struct DemoStyle {
    double speed_min = 0.8, speed_max = 1.2;  // scales every segment's duration (> 1 is slower)
    double wobble_max = 0.0015;               // m: lateral sine on the way in
    double overshoot_probability = 0.25;      // first passes the approach point by 15 mm
    int hesitations = 0;                      // stops of one step on the way to the socket
    double miss_min = 0.0, miss_max = 0.0;    // m: arrives this far off the axis, then corrects
  } demo;
};

// The paper's shaped reward from the weighted distance sums of a state
// (docs/SIMULATION.md): goal = sum W_g |g_i - x_i|, opening_to_goal =
// sum W_o |g_i - o_i|, to_opening = sum W_o |o_i - x_i|. Two phases: above the
// opening c = c_o + c_g is the distance to the opening plus the depth; inside,
// the distance to the goal. r = min(1, max(0, -alpha log(beta c))).
double ShapedReward(const InsertionTaskSpec& spec, double goal, double opening_to_goal, double to_opening);

// The four tasks; throws StartupError naming --task for an unknown one.
const InsertionTaskSpec& GetInsertionTask(const std::string& name);
bool IsInsertionTask(const std::string& name);

}  // namespace ddpgfd::sim
