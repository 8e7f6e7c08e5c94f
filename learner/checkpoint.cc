#include "learner/checkpoint.h"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/atomic_file.h"
#include "common/error.h"
#include "nn/param_file.h"

namespace ddpgfd::learner {

namespace fs = std::filesystem;

namespace {

void CopyAdam(const nn::LoadedNetwork& from, nn::Adam& to, const std::string& where) {
  if (!from.has_optimizer || from.adam_m.size() != to.m().size()) throw StartupError(where + ": optimiser state missing or of another size");
  to.m() = from.adam_m;
  to.v() = from.adam_v;
  to.set_steps(from.adam_steps);
}

// Critic k and its target as the file names them: "critic" / "target_critic"
// for k = 0 (the one-critic file is unchanged), "critic2" / "target_critic2"...
std::string CriticName(int k) { return k == 0 ? "critic" : "critic" + std::to_string(k + 1); }
std::string TargetCriticName(int k) { return "target_" + CriticName(k); }

}  // namespace

void SaveCheckpoint(const std::string& dir, const DdpgfdLearner& learner, const core::ObservationNormalizer& normalizer,
                    const CheckpointCounters& counters) {
  fs::create_directories(dir);
  const std::string name = "checkpoint-" + std::to_string(counters.updates) + ".nn";
  const nn::Mlp norm = normalizer.AsNetwork();
  // The one-critic file's order, further critics after.
  std::vector<nn::NamedNetwork> networks{{"normalizer", &norm, nullptr},
                                         {"actor", &learner.actor(), &learner.actor_optimizer()},
                                         {"critic", &learner.critic(), &learner.critic_optimizer()},
                                         {"target_actor", &learner.target_actor(), nullptr},
                                         {"target_critic", &learner.target_critic(), nullptr}};
  for (int k = 1; k < learner.critic_count(); ++k) {
    networks.push_back({CriticName(k), &learner.critic(k), &learner.critic_optimizer(k)});
    networks.push_back({TargetCriticName(k), &learner.target_critic(k), nullptr});
  }
  nn::SaveNetworks(dir + "/" + name, networks);
  const nlohmann::json latest = {{"file", name},
                                 {"updates", counters.updates},
                                 {"policy_version", counters.policy_version},
                                 {"pretrained", counters.pretrained}};
  WriteFileAtomically(dir + "/latest.json", latest.dump(2) + "\n");
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string f = entry.path().filename().string();
    if (f.rfind("checkpoint-", 0) == 0 && f != name) fs::remove(entry.path());
  }
}

std::optional<CheckpointCounters> LoadCheckpoint(const std::string& dir, DdpgfdLearner& learner,
                                                 core::ObservationNormalizer& normalizer) {
  const std::string latest_path = dir + "/latest.json";
  if (!fs::exists(latest_path)) return std::nullopt;
  CheckpointCounters c;
  std::string file;
  try {
    std::ifstream in(latest_path);
    const auto latest = nlohmann::json::parse(in);
    file = latest.at("file").get<std::string>();
    c.updates = latest.at("updates").get<int64_t>();
    c.policy_version = latest.at("policy_version").get<int64_t>();
    c.pretrained = latest.at("pretrained").get<bool>();
  } catch (const std::exception& e) {
    throw StartupError(latest_path + ": " + e.what());
  }
  const std::string path = dir + "/" + file;
  std::vector<nn::LoadedNetwork> loaded;
  try {
    loaded = nn::LoadNetworks(path);
  } catch (const std::exception& e) {
    throw StartupError(std::string("checkpoint: ") + e.what());
  }
  auto find = [&](const std::string& name) -> const nn::LoadedNetwork& {
    for (const auto& n : loaded) {
      if (n.name == name) return n;
    }
    throw StartupError(path + ": no network '" + name + "'");
  };
  auto take = [&](const std::string& name, nn::Mlp& into) {
    const auto& n = find(name);
    if (!(n.network.spec() == into.spec())) throw StartupError(path + ": '" + name + "' has another shape than this learner's");
    into.params() = n.network.params();
  };
  take("actor", learner.mutable_actor());
  take("target_actor", learner.mutable_target_actor());
  CopyAdam(find("actor"), learner.mutable_actor_optimizer(), path + ": actor");
  for (int k = 0; k < learner.critic_count(); ++k) {
    take(CriticName(k), learner.mutable_critic(k));
    take(TargetCriticName(k), learner.mutable_target_critic(k));
    CopyAdam(find(CriticName(k)), learner.mutable_critic_optimizer(k), path + ": " + CriticName(k));
  }
  auto loaded_normalizer = core::ObservationNormalizer::FromNetwork(find("normalizer").network);
  if (!loaded_normalizer.ok()) throw StartupError(path + ": " + loaded_normalizer.status().message());
  normalizer = std::move(loaded_normalizer).value();
  learner.set_updates(c.updates);
  return c;
}

VersionReservation::VersionReservation(const std::string& dir) : path_(dir.empty() ? "" : dir + "/versions") {
  if (!path_.empty() && fs::exists(path_)) {
    std::ifstream in(path_);
    in >> reserved_;
    if (!in) throw StartupError(path_ + ": not a version reservation");
    // INT64_MAX would wrap the next reservation negative: versions would go back.
    if (reserved_ < 0 || reserved_ > kMaxVersion) {
      throw StartupError(path_ + ": reserved version " + std::to_string(reserved_) + " is outside [0, 2^62]");
    }
    next_ = reserved_;
  }
}

int64_t VersionReservation::Next() {
  if (next_ >= kMaxVersion) throw std::runtime_error("weights versions exhausted (2^62)");
  if (next_ >= reserved_ && !path_.empty()) {
    reserved_ = next_ + 1000;
    fs::create_directories(fs::path(path_).parent_path());
    WriteFileAtomically(path_, std::to_string(reserved_) + "\n");
  }
  return next_++;
}

}  // namespace ddpgfd::learner
