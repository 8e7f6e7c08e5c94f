// Config through one registry: defaults, a TOML file, flags over the file, and
// start-up failures that name the offending key.
#include <gtest/gtest.h>

#include <fstream>

#include "common/bus/bus_config.h"
#include "common/bus/mirror.h"
#include "common/config/config_registry.h"
#include "common/error.h"

namespace ddpgfd {
namespace {

class ConfigTest : public ::testing::Test {
 protected:
  std::string WriteFile(const std::string& text) {
    const std::string path = ::testing::TempDir() + "/ddpgfd_config_" +
                             ::testing::UnitTest::GetInstance()->current_test_info()->name() + ".toml";
    std::ofstream(path) << text;
    return path;
  }

  // Parses argv like a process does; returns the exit code ParseCommandLine chose.
  std::optional<int> Parse(std::vector<std::string> args) {
    args.insert(args.begin(), "test");
    std::vector<const char*> argv;
    for (const auto& a : args) argv.push_back(a.c_str());
    CLI::App app{"test"};
    return ParseCommandLine(app, registry_, static_cast<int>(argv.size()), argv.data());
  }

  // The StartupError message of loading `text`, or "" if it loaded.
  std::string LoadError(const std::string& text) {
    config_ = bus::BusConfig{};  // the registry keeps pointing at these fields
    mirror_ = bus::MirrorConfig{};
    try {
      registry_.LoadFile(WriteFile(text));
      config_.Validate();
      mirror_.Validate(config_.channels);
    } catch (const StartupError& e) {
      return e.what();
    }
    return "";
  }

  void SetUp() override {
    bus::RegisterBusConfig(registry_, config_);
    bus::RegisterMirrorConfig(registry_, mirror_);
  }

  ConfigRegistry registry_;
  bus::BusConfig config_;
  bus::MirrorConfig mirror_;
};

TEST_F(ConfigTest, DefaultsAreValid) {
  EXPECT_NO_THROW(config_.Validate());
  EXPECT_NO_THROW(mirror_.Validate(config_.channels));
  EXPECT_NE(config_.lcm_robot_url.find("ttl=0"), std::string::npos);
  EXPECT_NE(config_.lcm_training_url.find("ttl=0"), std::string::npos);
}

TEST_F(ConfigTest, FileSetsFieldsAndChannelOverrides) {
  EXPECT_EQ(LoadError(R"(
[bus]
dds_domain_id = 7
lcm_training_url = "udpm://239.255.76.99:7700?ttl=1"
[channels.EPISODE_REPORT]
depth = 9
[channels.POLICY_WEIGHTS]
max_blocking_ms = 250
[mirror]
channels = ["POLICY_WEIGHTS"]
max_rate_hz = 2.5
)"),
            "");
  EXPECT_EQ(config_.dds_domain_id, 7);
  EXPECT_EQ(config_.lcm_training_url, "udpm://239.255.76.99:7700?ttl=1");
  EXPECT_EQ(config_.channels.Get("EPISODE_REPORT").qos.depth, 9);
  EXPECT_EQ(config_.channels.Get("POLICY_WEIGHTS").qos.max_blocking_ms, 250);
  EXPECT_EQ(mirror_.channels, std::vector<std::string>{"POLICY_WEIGHTS"});
  EXPECT_DOUBLE_EQ(mirror_.max_rate_hz, 2.5);
  EXPECT_NE(registry_.Dump().find("bus.dds_domain_id = 7"), std::string::npos);
}

TEST_F(ConfigTest, UnknownKeyFailsNamingIt) {
  EXPECT_NE(LoadError("[bus]\nlcm_robot_ur = \"udpm://239.1.1.1:1\"\n").find("unknown key 'bus.lcm_robot_ur'"),
            std::string::npos);
  EXPECT_NE(LoadError("colour = 3\n").find("unknown key 'colour'"), std::string::npos);
  EXPECT_NE(LoadError("[channels.NOPE]\ndepth = 3\n").find("channels.NOPE.depth: unknown channel 'NOPE'"),
            std::string::npos);
  EXPECT_NE(LoadError("[channels.TRANSITIONS]\nspeed = 3\n").find("channels.TRANSITIONS.speed: unknown field"),
            std::string::npos);
}

TEST_F(ConfigTest, OutOfRangeValueFailsNamingIt) {
  EXPECT_NE(LoadError("[bus]\ndds_domain_id = 500\n").find("bus.dds_domain_id: 500 is not in [0, 230]"),
            std::string::npos);
  EXPECT_NE(LoadError("[channels.TRANSITIONS]\ndepth = 0\n").find("channels.TRANSITIONS.depth: 0 is not in"),
            std::string::npos);
  EXPECT_NE(LoadError("[mirror]\nmax_rate_hz = -1.0\n").find("mirror.max_rate_hz"), std::string::npos);
}

TEST_F(ConfigTest, WrongTypesAndBadValuesFailNamingTheKey) {
  EXPECT_NE(LoadError("[bus]\ndds_domain_id = \"seven\"\n").find("bus.dds_domain_id: expected an integer"),
            std::string::npos);
  EXPECT_NE(LoadError("[bus]\ntransport = \"carrier_pigeon\"\n").find("bus.transport: 'carrier_pigeon' is not one of network | in_process"),
            std::string::npos);
  EXPECT_NE(LoadError("[bus]\nlcm_robot_url = \"http://x\"\n").find("bus.lcm_robot_url"), std::string::npos);
  EXPECT_NE(LoadError("[channels.ROBOT_STATE]\ndurability = \"transient_local\"\n")
                .find("channels.ROBOT_STATE.durability: transient_local needs bus = \"dds\""),
            std::string::npos);
  EXPECT_NE(LoadError("[mirror]\nchannels = [\"ROBOT_STATE\"]\n").find("mirror.channels: ROBOT_STATE is already on LCM"),
            std::string::npos);
  EXPECT_NE(LoadError("[bus\n").find("config file"), std::string::npos);
}

TEST_F(ConfigTest, FlagsOverrideTheFile) {
  const std::string path = WriteFile("[bus]\ndds_domain_id = 3\nlcm_robot_url = \"udpm://239.255.1.1:7000?ttl=0\"\n");
  EXPECT_EQ(Parse({"--config", path, "--bus.dds_domain_id", "4", "--channels", "TRANSITIONS.depth=17"}), std::nullopt);
  EXPECT_EQ(config_.dds_domain_id, 4);                                    // flag wins
  EXPECT_EQ(config_.lcm_robot_url, "udpm://239.255.1.1:7000?ttl=0");      // file kept
  EXPECT_EQ(config_.channels.Get("TRANSITIONS").qos.depth, 17);
}

TEST_F(ConfigTest, SeveralFilesLoadInOrderAndTheLaterWins) {
  // A host's shared file, then a role's file (deploy/systemd): the role's
  // keys override the shared ones, keys only in the shared file stay.
  const std::string shared = ::testing::TempDir() + "/ddpgfd_config_shared.toml";
  const std::string role = ::testing::TempDir() + "/ddpgfd_config_role.toml";
  std::ofstream(shared) << "[bus]\ndds_domain_id = 3\nlcm_robot_url = \"udpm://239.255.1.1:7000?ttl=0\"\n";
  std::ofstream(role) << "[bus]\ndds_domain_id = 5\n";
  EXPECT_EQ(Parse({"--config", shared, "--config", role}), std::nullopt);
  EXPECT_EQ(config_.dds_domain_id, 5);
  EXPECT_EQ(config_.lcm_robot_url, "udpm://239.255.1.1:7000?ttl=0");
  // The other order: the shared file's value is the last word.
  EXPECT_EQ(Parse({"--config", role, "--config", shared}), std::nullopt);
  EXPECT_EQ(config_.dds_domain_id, 3);
  // And a flag over both.
  EXPECT_EQ(Parse({"--config", shared, "--config", role, "--bus.dds_domain_id", "8"}), std::nullopt);
  EXPECT_EQ(config_.dds_domain_id, 8);
  // A missing second file stops the process like a missing first one.
  EXPECT_EQ(Parse({"--config", shared, "--config", ::testing::TempDir() + "/no_such.toml"}), 2);
}

TEST_F(ConfigTest, DefaultsThatDependOnOtherSettingsYieldToTheUser) {
  // `ddpgfd train --task peg` applies peg's defaults only to keys the user
  // did not give, by a flag or a file -- even one given at its in-class value.
  const int32_t in_class = config_.dds_domain_id;
  const std::string path = WriteFile("[bus]\nlcm_robot_url = \"udpm://239.255.1.1:7000?ttl=0\"\n");
  EXPECT_EQ(Parse({"--config", path, "--bus.dds_domain_id", std::to_string(in_class)}), std::nullopt);
  EXPECT_TRUE(registry_.IsSetByUser("bus.dds_domain_id"));  // a flag, at the default's own value
  EXPECT_TRUE(registry_.IsSetByUser("bus.lcm_robot_url"));  // from the file
  EXPECT_FALSE(registry_.IsSetByUser("bus.lcm_training_url"));
  EXPECT_FALSE(registry_.ApplyDefault("bus.dds_domain_id", int64_t{in_class + 7}));
  EXPECT_EQ(config_.dds_domain_id, in_class);
  EXPECT_FALSE(registry_.ApplyDefault("bus.lcm_robot_url", std::string("udpm://239.255.9.9:7000?ttl=0")));
  EXPECT_EQ(config_.lcm_robot_url, "udpm://239.255.1.1:7000?ttl=0");
  EXPECT_TRUE(registry_.ApplyDefault("bus.lcm_training_url", std::string("udpm://239.255.9.9:7001?ttl=0")));
  EXPECT_EQ(config_.lcm_training_url, "udpm://239.255.9.9:7001?ttl=0");
  EXPECT_FALSE(registry_.IsSetByUser("bus.lcm_training_url"));  // a default is still a default
  // An undeclared key, or a value of the wrong type, is an error naming it.
  EXPECT_THROW(registry_.ApplyDefault("bus.no_such_key", int64_t{1}), StartupError);
  try {
    registry_.ApplyDefault("bus.dds_config", int64_t{3});
    ADD_FAILURE() << "a number for a URL was taken";
  } catch (const StartupError& e) {
    EXPECT_NE(std::string(e.what()).find("bus.dds_config"), std::string::npos) << e.what();
  }
}

TEST_F(ConfigTest, AFlagGivenTwiceTakesTheLastValue) {
  // Scripts pass their defaults and let users append overrides.
  EXPECT_EQ(Parse({"--bus.dds_domain_id", "4", "--bus.dds_domain_id", "9"}), std::nullopt);
  EXPECT_EQ(config_.dds_domain_id, 9);
}

TEST_F(ConfigTest, BadFlagsStopWithExitCode2) {
  EXPECT_EQ(Parse({"--bus.dds_domain_id", "many"}), 2);
  EXPECT_EQ(Parse({"--no-such-flag"}), 2);
  EXPECT_EQ(Parse({"--config", "/nonexistent/ddpgfd.toml"}), 2);
  EXPECT_EQ(Parse({"--channels", "TRANSITIONS.depth=-3"}), 2);
}

TEST_F(ConfigTest, HelpExitsZero) { EXPECT_EQ(Parse({"--help"}), 0); }

}  // namespace
}  // namespace ddpgfd
