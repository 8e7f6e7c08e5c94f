// bench/run bus: throughput and one-way latency (p50/p99) of 400 B, 100 kB and
// 320 kB messages across two processes on LCM multicast and Cyclone DDS (and,
// as a reference, in-process). The receiver is this program again (--role
// receive) in a child process. The last line of stdout is one JSON object.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <mutex>
#include <thread>

#include "common/bus/bus.h"
#include "common/logging.h"
#include "common/time.h"
#include "common/process/child_process.h"

using namespace ddpgfd;
using Payload = ddpgfd_msgs::bench_payload_t;

namespace {

struct Sample {
  int64_t seq;
  int64_t send_ns;
  int64_t recv_ns;
};

bus::BusConfig ConfigFor(const std::string& transport) {
  bus::BusConfig config;
  if (transport == "in_process") config.transport = bus::TransportKind::kInProcess;
  return config;
}

const bus::Channel<Payload>& ChannelFor(const std::string& transport) {
  return transport == "lcm" ? bus::kBenchLcm : bus::kBenchDds;
}

// Collects what arrives; the latency phase is seq < latency_count.
class Recorder {
 public:
  std::function<void(const Payload&)> Handler() {
    return [this](const Payload& m) {
      const int64_t now = MonotonicNs();
      std::lock_guard lock(mutex_);
      samples_.push_back({m.seq, m.send_mono_ns, now});
    };
  }
  // Waits until `total` arrived or nothing arrived for idle_ms.
  std::vector<Sample> WaitAll(size_t total, int64_t idle_ms) {
    size_t last_count = 0;
    int64_t last_change = MonotonicNs();
    while (true) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
      std::lock_guard lock(mutex_);
      if (samples_.size() >= total) return samples_;
      if (samples_.size() != last_count) {
        last_count = samples_.size();
        last_change = MonotonicNs();
      } else if (MonotonicNs() - last_change > idle_ms * 1'000'000) {
        return samples_;
      }
    }
  }

 private:
  std::mutex mutex_;
  std::vector<Sample> samples_;
};

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<size_t>(q * static_cast<double>(v.size() - 1))];
}

nlohmann::json Summarise(const std::vector<Sample>& samples, int64_t latency_count, int64_t throughput_count,
                         int32_t bytes) {
  std::vector<double> latency_us;
  int64_t first = 0, last = 0, throughput_received = 0;
  for (const auto& s : samples) {
    if (s.seq < latency_count) {
      latency_us.push_back(static_cast<double>(s.recv_ns - s.send_ns) * 1e-3);
    } else {
      if (throughput_received == 0) first = s.recv_ns;
      last = s.recv_ns;
      ++throughput_received;
    }
  }
  const double span_s = static_cast<double>(last - first) * 1e-9;
  const double msgs_per_s = span_s > 0 ? static_cast<double>(throughput_received - 1) / span_s : 0.0;
  return {{"bytes", bytes},
          {"latency_sent", latency_count},
          {"latency_received", static_cast<int64_t>(latency_us.size())},
          {"p50_us", Percentile(latency_us, 0.50)},
          {"p99_us", Percentile(latency_us, 0.99)},
          {"throughput_sent", throughput_count},
          {"throughput_received", throughput_received},
          {"delivered_fraction", static_cast<double>(throughput_received) / static_cast<double>(throughput_count)},
          {"msgs_per_s", msgs_per_s},
          {"mb_per_s", msgs_per_s * bytes * 1e-6}};
}

void Send(bus::Publisher<Payload>& publisher, int32_t bytes, int64_t latency_count, int64_t throughput_count,
          int64_t latency_interval_us) {
  Payload m{};
  m.num_bytes = bytes;
  m.data.assign(static_cast<size_t>(bytes), 0x5a);
  int64_t seq = 0;
  for (; seq < latency_count; ++seq) {  // paced: latency without queueing
    m.seq = seq;
    m.utime = NowUtime();
    m.send_mono_ns = MonotonicNs();
    publisher.PublishBestEffort(m);
    std::this_thread::sleep_for(std::chrono::microseconds(latency_interval_us));
  }
  for (; seq < latency_count + throughput_count; ++seq) {  // as fast as the bus takes them
    m.seq = seq;
    m.send_mono_ns = MonotonicNs();
    Status s = publisher.Publish(m);
    while (s.code() == Status::Code::kTimeout) s = publisher.Publish(m);  // backpressure
  }
}

int Receive(const std::string& transport, int64_t total) {
  bus::Bus bus(ConfigFor(transport));
  Recorder recorder;
  auto subscription = bus.Subscribe(ChannelFor(transport), recorder.Handler());
  std::printf("ready\n");
  std::fflush(stdout);
  const auto samples = recorder.WaitAll(static_cast<size_t>(total), 3000);
  // Raw samples go back to the parent as compact lines: seq send recv.
  for (const auto& s : samples) std::printf("s %ld %ld %ld\n", s.seq, s.send_ns, s.recv_ns);
  std::printf("end %zu\n", samples.size());
  std::fflush(stdout);
  return 0;
}

nlohmann::json RunCase(const std::string& self, const std::string& transport, int32_t bytes, int64_t latency_count,
                       int64_t throughput_count) {
  const int64_t interval_us = bytes > 10000 ? 3000 : 1000;
  if (transport == "in_process") {
    bus::Bus bus(ConfigFor(transport));
    Recorder recorder;
    auto subscription = bus.Subscribe(ChannelFor(transport), recorder.Handler());
    auto publisher = bus.MakePublisher(ChannelFor(transport));
    Send(publisher, bytes, latency_count, throughput_count, interval_us);
    return Summarise(recorder.WaitAll(static_cast<size_t>(latency_count + throughput_count), 1000), latency_count,
                     throughput_count, bytes);
  }
  ChildProcess receiver({self, "--role", "receive", "--transport", transport, "--total",
                                  std::to_string(latency_count + throughput_count)});
  if (!receiver.WaitForLine("ready", 20000)) throw std::runtime_error("receiver did not start");
  bus::Bus bus(ConfigFor(transport));
  auto publisher = bus.MakePublisher(ChannelFor(transport));
  if (!publisher.WaitForSubscribers(1, 20000)) throw std::runtime_error("receiver not matched");
  Send(publisher, bytes, latency_count, throughput_count, interval_us);
  std::vector<Sample> samples;
  while (auto line = receiver.ReadLine(60000)) {
    if (line->rfind("end", 0) == 0) break;
    Sample s{};
    if (std::sscanf(line->c_str(), "s %ld %ld %ld", &s.seq, &s.send_ns, &s.recv_ns) == 3) samples.push_back(s);
  }
  receiver.Wait(10000);
  return Summarise(samples, latency_count, throughput_count, bytes);
}

std::string CpuModel() {
  FILE* f = std::fopen("/proc/cpuinfo", "r");
  if (f == nullptr) return "unknown";
  char line[512];
  std::string model = "unknown";
  while (std::fgets(line, sizeof(line), f) != nullptr) {
    std::string s(line);
    if (s.rfind("model name", 0) == 0) {
      model = s.substr(s.find(':') + 2);
      model.erase(model.find_last_not_of("\n ") + 1);
      break;
    }
  }
  std::fclose(f);
  return model;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Bus benchmark: throughput and latency across processes on LCM and Cyclone DDS"};
  std::string role = "run", transport;
  int64_t total = 0;
  std::vector<std::string> transports{"in_process", "lcm", "dds"};
  double scale = 1.0;
  app.add_option("--role", role, "run | receive (internal)");
  app.add_option("--transport", transport, "receiver's transport (internal)");
  app.add_option("--total", total, "messages the receiver expects (internal)");
  app.add_option("--transports", transports, "transports to measure");
  app.add_option("--scale", scale, "multiply message counts (0.1 for a quick look)")->check(CLI::Range(0.01, 100.0));
  CLI11_PARSE(app, argc, argv);
  SetupLogging("bench-bus", "warn");
  if (role == "receive") return Receive(transport, total);

  const std::string self = std::string("/proc/") + std::to_string(getpid()) + "/exe";
  char resolved[4096];
  const ssize_t n = readlink(self.c_str(), resolved, sizeof(resolved) - 1);
  const std::string exe = n > 0 ? std::string(resolved, static_cast<size_t>(n)) : std::string(argv[0]);

  struct Size {
    int32_t bytes;
    int64_t latency, throughput;
  };
  const Size sizes[] = {{400, 500, 50000}, {100'000, 200, 3000}, {320'000, 200, 1000}};
  nlohmann::json results = nlohmann::json::array();
  std::fprintf(stderr, "%-10s %8s %10s %10s %10s %10s %10s\n", "transport", "bytes", "msg/s", "MB/s", "p50 us",
               "p99 us", "delivered");
  for (const auto& t : transports) {
    for (const auto& size : sizes) {
      auto r = RunCase(exe, t, size.bytes, std::max<int64_t>(20, static_cast<int64_t>(static_cast<double>(size.latency) * scale)),
                       std::max<int64_t>(50, static_cast<int64_t>(static_cast<double>(size.throughput) * scale)));
      r["transport"] = t;
      std::fprintf(stderr, "%-10s %8d %10.0f %10.1f %10.1f %10.1f %10.3f\n", t.c_str(), size.bytes,
                   r["msgs_per_s"].get<double>(), r["mb_per_s"].get<double>(), r["p50_us"].get<double>(),
                   r["p99_us"].get<double>(), r["delivered_fraction"].get<double>());
      results.push_back(r);
    }
  }
  const auto now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  char date[32];
  std::strftime(date, sizeof(date), "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  const nlohmann::json summary = {{"bench", "bus"},
                                  {"date", date},
                                  {"machine", {{"cpu", CpuModel()}, {"cores", std::thread::hardware_concurrency()}}},
                                  {"results", results}};
  std::printf("%s\n", summary.dump().c_str());
  return 0;
}
