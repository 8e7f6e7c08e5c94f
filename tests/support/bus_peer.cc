// bus_peer: the other process of the multi-process bus tests.
//   bus_peer lcm-send --count N [--every K --pause-us U]   N bench payloads on BENCH_LCM, seq 0..N-1
//   bus_peer dds-write --writer-id K --count N             N transition batches on TRANSITIONS
//   bus_peer dds-weights --values N --version V            one policy_weights_t, then waits for SIGTERM
//   bus_peer dds-listen --channel C --seconds S            counts payloads on DDS channel C for S seconds
//   bus_peer dds-forge --channel C --seconds S --marker M  writes 64 bytes of M on C every 20 ms for S seconds
// Prints "ready", then "done N" (or "written <hash>", or "received N" and
// " M:K" per marker byte M seen K times) on stdout.
// --dds-security DIR --dds-role ROLE (before the subcommand): with DDS Security
// as that role. A bus that refuses (DDS Security permissions) prints
// "error <message>" and exits 2.
#include <CLI/CLI.hpp>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <map>
#include <mutex>
#include <thread>

#include "common/bus/bus.h"
#include "common/error.h"
#include "common/time.h"
#include "tests/support/payload_hash.h"
#include "common/process/signal_wait.h"

using namespace ddpgfd;

namespace {

void Say(const std::string& line) {
  std::printf("%s\n", line.c_str());
  std::fflush(stdout);
}

bus::BusConfig g_bus_config;  // the DDS Security flags

int LcmSend(int64_t count, int64_t every, int64_t pause_us) {
  bus::Bus bus{g_bus_config};
  auto publisher = bus.MakePublisher(bus::kBenchLcm);
  Say("ready");
  ddpgfd_msgs::bench_payload_t msg{};
  msg.num_bytes = 64;
  msg.data.assign(64, 0xab);
  for (int64_t i = 0; i < count; ++i) {
    msg.seq = i;
    msg.utime = NowUtime();
    if (!publisher.Publish(msg).ok()) return 1;
    // Paced in bursts: LCM is best-effort UDP, and the test is about delivery,
    // not about outrunning the receive buffer.
    if (every > 0 && (i + 1) % every == 0) std::this_thread::sleep_for(std::chrono::microseconds(pause_us));
  }
  Say("done " + std::to_string(count));
  return 0;
}

int DdsWrite(int32_t writer_id, int64_t count) {
  bus::Bus bus{g_bus_config};
  auto publisher = bus.MakePublisher(bus::kTransitions);
  Say("ready");
  if (!publisher.WaitForSubscribers(1, 20000)) {
    Say("error no reader");
    return 1;
  }
  ddpgfd_msgs::transition_batch_t batch{};
  batch.actor_id = writer_id;
  batch.num_transitions = 1;
  batch.transitions.resize(1);
  auto& t = batch.transitions[0];
  t.obs_dim = 4;
  t.act_dim = 2;
  t.s.assign(4, 0.5f);
  t.a.assign(2, -0.25f);
  t.s_next.assign(4, 0.75f);
  t.s_n.assign(4, 1.0f);
  t.gamma_n = 0.97f;
  int64_t timeouts = 0;
  for (int64_t i = 0; i < count; ++i) {
    batch.seq = i;
    batch.utime = NowUtime();
    t.episode_step = i;
    Status s = publisher.Publish(batch);
    // A timeout is backpressure: the same message is offered again, never skipped.
    while (s.code() == Status::Code::kTimeout) {
      ++timeouts;
      s = publisher.Publish(batch);
    }
    if (!s.ok()) {
      Say("error " + s.message());
      return 1;
    }
  }
  Say("done " + std::to_string(count) + " timeouts " + std::to_string(timeouts));
  return 0;
}

int DdsWeights(int32_t values, int64_t version) {
  bus::Bus bus{g_bus_config};
  auto publisher = bus.MakePublisher(bus::kPolicyWeights);
  ddpgfd_msgs::policy_weights_t w{};
  w.utime = NowUtime();
  w.version = version;
  w.obs_dim = 42;
  w.act_dim = 7;
  w.obs_mean.assign(42, 0.0f);
  w.obs_inv_std.assign(42, 1.0f);
  w.obs_clip = 5.0f;
  w.num_layers = 1;
  w.layer_inputs = {42};
  w.layer_outputs = {7};
  w.layer_activation = {ddpgfd_msgs::policy_weights_t::ACT_TANH};
  w.num_values = values;
  w.values.resize(static_cast<size_t>(values));
  for (int32_t i = 0; i < values; ++i) w.values[static_cast<size_t>(i)] = static_cast<float>(i % 977) * 1e-3f;
  if (!publisher.Publish(w).ok()) return 1;
  Say("written " + std::to_string(testing::EncodedHash(w)) + " " + std::to_string(w.getEncodedSize()));
  WaitForTerminationSignal();  // transient-local data lives in this writer
  return 0;
}

int DdsListen(const std::string& channel, double seconds) {
  bus::Bus bus{g_bus_config};
  std::mutex mutex;
  int64_t received = 0;
  std::map<int, int64_t> by_marker;
  const bus::Subscription sub = bus.SubscribeRaw(channel, [&](std::span<const uint8_t> payload) {
    std::lock_guard lock(mutex);
    ++received;
    if (!payload.empty()) ++by_marker[payload[0]];
  });
  Say("ready");
  std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
  std::lock_guard lock(mutex);
  std::string line = "received " + std::to_string(received);
  for (const auto& [marker, count] : by_marker) line += " " + std::to_string(marker) + ":" + std::to_string(count);
  Say(line);
  return 0;
}

int DdsForge(const std::string& channel, double seconds, int marker) {
  bus::Bus bus{g_bus_config};
  const std::unique_ptr<bus::RawWriter> writer = bus.CreateRawWriter(bus.channels().Get(channel));
  Say("ready");
  const std::vector<uint8_t> payload(64, static_cast<uint8_t>(marker));
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  int64_t written = 0;
  while (std::chrono::steady_clock::now() < end) {
    if (writer->Write(payload).ok()) ++written;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  Say("done " + std::to_string(written));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bus test peer"};
  app.require_subcommand(1);
  int64_t count = 0, every = 0, pause_us = 0, version = 1;
  int32_t writer_id = 0, values = 0;
  auto* lcm_send = app.add_subcommand("lcm-send");
  lcm_send->add_option("--count", count)->required();
  lcm_send->add_option("--every", every);
  lcm_send->add_option("--pause-us", pause_us);
  auto* dds_write = app.add_subcommand("dds-write");
  dds_write->add_option("--writer-id", writer_id)->required();
  dds_write->add_option("--count", count)->required();
  auto* dds_weights = app.add_subcommand("dds-weights");
  dds_weights->add_option("--values", values)->required();
  dds_weights->add_option("--version", version);
  std::string channel;
  double seconds = 1.0;
  int marker = 0x5a;
  auto* dds_listen = app.add_subcommand("dds-listen");
  auto* dds_forge = app.add_subcommand("dds-forge");
  for (auto* cmd : {dds_listen, dds_forge}) {
    cmd->add_option("--channel", channel)->required();
    cmd->add_option("--seconds", seconds)->required();
  }
  dds_forge->add_option("--marker", marker)->check(CLI::Range(0, 255));
  app.add_option("--dds-security", g_bus_config.dds_security);
  app.add_option("--dds-role", g_bus_config.dds_role);
  CLI11_PARSE(app, argc, argv);
  try {
    if (lcm_send->parsed()) return LcmSend(count, every, pause_us);
    if (dds_write->parsed()) return DdsWrite(writer_id, count);
    if (dds_listen->parsed()) return DdsListen(channel, seconds);
    if (dds_forge->parsed()) return DdsForge(channel, seconds, marker);
    return DdsWeights(values, version);
  } catch (const StartupError& e) {
    Say(std::string("error ") + e.what());
    return 2;
  }
}
