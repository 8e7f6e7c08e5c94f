// channel_message_bytes DIR: for every channel of the channel table
// (bus::ChannelTable::Default(), in table order), writes one LCM-encoded
// message of the channel's type, with the hand-chosen values below, to
// DIR/<CHANNEL>.bin, and prints one line per channel:
//   CHANNEL TYPE BUS FILE
// for the lcm-spy check (tests/tools/lcm_spy_types_test.sh). A DDS channel's
// bytes are the same: a DDS envelope carries one LCM-encoded message
// (lcmtypes/envelope.idl) and the mirror (common/bus/mirror.cc) republishes
// that payload unchanged onto the LCM training URL, under the channel's name,
// which is what lcm-spy receives.
// Exits 1 naming a channel whose fingerprint is none of the project's message
// types; a new message type without a Fill() overload here does not compile.
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <string>
#include <tuple>
#include <vector>

#include "common/bus/channels.h"
#include "lcmtypes/message_list.h"

namespace {

using namespace ddpgfd_msgs;

// Training data (DDS, mirrored onto the LCM training URL).
transition_t Transition(int64_t step, bool is_demo) {
  transition_t t{};
  t.obs_dim = 3;
  t.act_dim = 2;
  t.episode_step = step;
  t.s = {0.5f, -0.25f, 1.0f};
  t.a = {0.125f, -0.5f};
  t.r = 10.0f;
  t.shaped_r = 0.875f;
  t.s_next = {0.5f, -0.25f, 0.75f};
  t.done = true;
  t.n = 1;
  t.n_step_return = 10.0f;
  t.s_n = t.s_next;
  t.gamma_n = 0.99f;
  t.n_step_done = true;
  t.is_demo = is_demo;
  t.n_step = 10;
  t.gamma = 0.99f;
  t.policy_version = is_demo ? -1 : 12;
  return t;
}

void Fill(transition_batch_t& m, const std::string&) {
  m.utime = 1'765'000'000'000'101;
  m.seq = 17;
  m.actor_id = 2;
  m.stream_id = 9001;
  m.first_unacked_seq = 15;
  m.episode_id = 33;
  m.first_step = 16;
  m.never_wait = false;
  m.transitions = {Transition(16, false), Transition(17, false)};
  m.transitions[1].a[1] = -0.75f;
  m.num_transitions = static_cast<int32_t>(m.transitions.size());
}

void Fill(transition_ack_t& m, const std::string&) {
  m.utime = 1'765'000'000'000'102;
  m.seq = 4;
  m.actor_id = 2;
  m.stream_id = 9001;
  m.acked_seq = 16;
  m.server_id = 77;
}

void Fill(sample_request_t& m, const std::string&) {
  m.utime = 1'765'000'000'000'103;
  m.seq = 5;
  m.learner_id = 1;
  m.request_id = 300;
  m.batch_size = 256;
  m.num_batches = 4;
  m.beta = 1.0f;
  m.learner_step = 4000;
  m.demos_only = true;
}

void Fill(sample_response_t& m, const std::string&) {
  m.utime = 1'765'000'000'000'104;
  m.seq = 6;
  m.request_id = 300;
  m.status = sample_response_t::STATUS_OK;
  m.replay_size = 12000;
  m.num_demos = 2000;
  m.obs_dim = 3;
  m.act_dim = 2;
  sample_item_t item{};
  item.key.slot = 4711;
  item.key.generation = 3;
  item.probability = 0.015625;
  item.is_weight = 0.75f;
  item.transition = Transition(4, true);
  m.items = {item};
  m.num_items = static_cast<int32_t>(m.items.size());
}

void Fill(priority_update_t& m, const std::string&) {
  m.utime = 1'765'000'000'000'105;
  m.seq = 7;
  m.learner_id = 1;
  m.learner_step = 4000;
  m.request_id = 300;
  m.keys.resize(2);
  m.keys[0].slot = 4711;
  m.keys[0].generation = 3;
  m.keys[1].slot = 4712;
  m.keys[1].generation = 5;
  m.priorities = {1.5f, 0.25f};
  m.num_items = static_cast<int32_t>(m.keys.size());
}

void Fill(policy_weights_t& m, const std::string&) {
  m.utime = 1'765'000'000'000'106;
  m.seq = 8;
  m.version = 12;
  m.learner_step = 4000;
  m.obs_dim = 3;
  m.act_dim = 2;
  m.obs_mean = {0.0f, 0.5f, 1.0f};
  m.obs_inv_std = {1.0f, 2.0f, 4.0f};
  m.obs_clip = 5.0f;
  m.num_layers = 1;
  m.layer_inputs = {3};
  m.layer_outputs = {2};
  m.layer_activation = {policy_weights_t::ACT_TANH};
  m.values = {0.5f, -0.5f, 0.25f, -0.25f, 1.0f, -1.0f, 0.0f, -0.125f};  // 2 x 3 weights, 2 biases
  m.num_values = static_cast<int32_t>(m.values.size());
}

// Telemetry (LCM training URL).
void Fill(episode_report_t& m, const std::string&) {
  m.utime = 1'765'000'000'000'107;
  m.seq = 9;
  m.actor_id = 1;
  m.episode_id = 33;
  m.is_eval = false;
  m.task = "slot";
  m.reward = "sparse";
  m.policy_version = 12;
  m.steps = 17;
  m.sparse_return = 10.0f;
  m.shaped_return = 9.5f;
  m.final_shaped = 1.0f;
  m.success = true;
  m.steps_to_success = 17;
  m.wall_s = 3.25f;
}

void Fill(learner_stats_t& m, const std::string&) {
  m.utime = 1'765'000'000'000'108;
  m.seq = 10;
  m.learner_id = 1;
  m.learner_step = 4000;
  m.pretraining = false;
  m.policy_version = 12;
  m.updates_per_s = 812.5f;
  m.critic_loss = 0.375f;
  m.actor_loss = -2.5f;
  m.mean_q = 2.5f;
  m.mean_abs_td = 0.0625f;
  m.demo_fraction = 0.25f;
  m.requests_in_flight = 2;
}

void Fill(replay_stats_t& m, const std::string&) {
  m.utime = 1'765'000'000'000'109;
  m.seq = 11;
  m.size = 12000;
  m.num_demos = 2000;
  m.capacity = 100000;
  m.inserted_total = 10000;
  m.sampled_total = 409600;
  m.replay_ratio = 40.0f;
  m.inserts_blocked = true;
  m.samples_blocked = false;
  m.max_priority = 3.5f;
  m.first_sample_latency_ms = -1.0f;
}

void Fill(actor_stats_t& m, const std::string&) {
  m.utime = 1'765'000'000'000'110;
  m.seq = 12;
  m.actor_id = 1;
  m.is_eval = false;
  m.env_steps_total = 5000;
  m.episodes_total = 300;
  m.transitions_sent = 4998;
  m.policy_version = 12;
  m.steps_per_s = 5.5f;
  m.waiting = true;
  m.unacked_batches = 3;
}

// Robot loop and scene (LCM robot URL).
void Fill(robot_state_t& m, const std::string&) {
  m.utime = 1'765'000'000'123'456;
  m.seq = 42;
  m.mode = robot_state_t::MODE_HOLD;
  m.q[6] = 3.3161;
  m.f_ext[2] = -40.5;
}

void Fill(robot_command_t& m, const std::string&) {
  m.utime = 1'765'000'000'000'007;
  m.state_seq = 41;
  m.mode = robot_state_t::MODE_VELOCITY;
  m.qd[1] = -0.25;
}

void Fill(agent_command_t& m, const std::string&) {
  m.utime = 1'765'000'000'000'008;
  m.source_id = 3;
  m.policy_version = 77;
  m.qd[6] = 0.125;
}

void Fill(safety_status_t& m, const std::string&) {
  m.utime = 1'765'000'000'654'321;
  m.state = safety_status_t::STATE_FAULT;
  m.fault_code = 2;
  m.ticks = 123'456;
  m.wakeup_p99_us = 226.5f;
  m.velocity_limited[3] = true;
}

void Fill(safety_control_t& m, const std::string&) {
  m.utime = 1'765'000'000'000'111;
  m.seq = 2;
  m.source_id = 9;
  m.session_id = 1'765'000'000'000'000;
  m.gate_session_id = 1'765'000'000'654'321;
  m.command = safety_control_t::COMMAND_CLEAR_FAULT;
}

void Fill(scene_state_t& m, const std::string&) {
  m.utime = 1'765'000'000'000'009;
  m.source = scene_state_t::SOURCE_CALIBRATION;
  m.reset_id = 5;
  m.socket_pos[0] = 0.675;
  m.socket_quat[0] = 1.0;
}

void Fill(scene_reset_t& m, const std::string&) {
  m.utime = 1'765'000'000'000'010;
  m.reset_id = 6;
  m.seed = 123;
}

// The bus benchmark: one type, a channel per bus; the channel picks seq and bytes.
void Fill(bench_payload_t& m, const std::string& channel) {
  m.utime = 1'765'000'000'000'112;
  m.seq = channel == "BENCH_LCM" ? 1 : 2;
  m.send_mono_ns = 5'000'000'000;
  m.data = {0x01, 0x02, 0x03, static_cast<uint8_t>(channel == "BENCH_LCM" ? 0x7f : 0x80)};
  m.num_bytes = static_cast<int32_t>(m.data.size());
}

template <typename T>
std::vector<char> Encode(const std::string& channel) {
  T m{};
  Fill(m, channel);
  std::vector<char> bytes(static_cast<size_t>(m.getEncodedSize()));
  if (m.encode(bytes.data(), 0, static_cast<int>(bytes.size())) != static_cast<int>(bytes.size())) return {};
  return bytes;
}

// The encoded message of the project's type with this fingerprint; empty if none is.
std::vector<char> EncodeByFingerprint(int64_t fingerprint, const std::string& channel) {
  std::vector<char> bytes;
  std::apply(
      [&](auto... tag) {
        ((decltype(tag)::getHash() == fingerprint ? (void)(bytes = Encode<decltype(tag)>(channel)) : (void)0), ...);
      },
      ddpgfd::lcmtypes::AllMessageTypes{});
  return bytes;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: channel_message_bytes DIR\n");
    return 2;
  }
  const std::string dir = argv[1];
  const auto table = ddpgfd::bus::ChannelTable::Default();
  int failures = 0;
  for (const auto& spec : table.specs()) {
    const std::vector<char> bytes = EncodeByFingerprint(spec.fingerprint, spec.name);
    if (bytes.empty()) {
      std::fprintf(stderr, "channel_message_bytes: %s: type %s (fingerprint %016llx) is none of the project's message types\n",
                   spec.name.c_str(), spec.type_name.c_str(), static_cast<unsigned long long>(spec.fingerprint));
      failures++;
      continue;
    }
    const std::string file = dir + "/" + spec.name + ".bin";
    std::ofstream out(file, std::ios::binary);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!out.good()) {
      std::fprintf(stderr, "channel_message_bytes: cannot write %s\n", file.c_str());
      return 1;
    }
    std::printf("%s %s %s %s\n", spec.name.c_str(), spec.type_name.c_str(), ddpgfd::bus::ToString(spec.bus),
                file.c_str());
  }
  return failures == 0 ? 0 : 1;
}
