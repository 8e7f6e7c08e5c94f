// DDS Security on the training domain (issue 13, item 1), with Cyclone's own
// plugins and credentials made by `ddpgfd security init`'s code: separate
// processes (tests/support/bus_peer) in this test's network namespace.
// Each refusal is checked beside a control that shows the same writer
// reaching a reader that may hear it, so a case cannot pass by silence alone.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include "common/bus/bus_config.h"
#include "common/bus/dds_security.h"
#include "common/error.h"
#include "common/process/child_process.h"
#include "tests/support/helper_path.h"
#include "tools/security/dds_credentials.h"

namespace ddpgfd::bus {
namespace {

namespace fs = std::filesystem;

class DdsSecurity : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = new fs::path(fs::temp_directory_path() / ("ddpgfd-security-test-" + std::to_string(getpid())));
    fs::remove_all(*root_);
    security::MakeDdsCredentials((*root_ / "project").string());
    // A second CA: certificates that look right but that the project never signed.
    security::MakeDdsCredentials((*root_ / "stranger").string());
  }
  static void TearDownTestSuite() {
    fs::remove_all(*root_);
    delete root_;
  }
  static std::string Dir(const char* which) { return (*root_ / which).string(); }

  // bus_peer SUBCOMMAND on CHANNEL for SECONDS, as ROLE of credentials DIR ("" : no security).
  // A forger writes payloads filled with `marker`, so a listener tells writers apart.
  static std::unique_ptr<ChildProcess> Peer(const std::string& subcommand, const std::string& channel, double seconds,
                                            const std::string& dir, const std::string& role, int marker = 1) {
    std::vector<std::string> argv{testing::HelperPath("bus_peer")};
    if (!dir.empty()) argv.insert(argv.end(), {"--dds-security", dir, "--dds-role", role});
    argv.insert(argv.end(), {subcommand, "--channel", channel, "--seconds", std::to_string(seconds)});
    if (subcommand == "dds-forge") argv.insert(argv.end(), {"--marker", std::to_string(marker)});
    return std::make_unique<ChildProcess>(argv);
  }
  // What a listener heard, by marker (key -1: the total; empty: it printed nothing).
  static std::map<int, int64_t> Heard(ChildProcess& listener) {
    std::map<int, int64_t> out;
    const auto line = listener.WaitForLine("received ", 30000);
    EXPECT_EQ(listener.Wait(10000), 0);
    if (!line) return out;
    std::istringstream in(line->substr(9));
    in >> out[-1];
    for (std::string item; in >> item;) out[std::stoi(item.substr(0, item.find(':')))] = std::stoll(item.substr(item.find(':') + 1));
    return out;
  }
  static int64_t Received(ChildProcess& listener) {
    const auto heard = Heard(listener);
    return heard.count(-1) ? heard.at(-1) : -1;
  }
  // How many payloads a forger wrote ("done N").
  static int64_t Written(ChildProcess& forger) {
    const auto line = forger.WaitForLine("done ", 20000);
    EXPECT_EQ(forger.Wait(10000), 0);
    return line ? std::stoll(line->substr(5)) : -1;
  }
  static void ExpectReady(ChildProcess& peer) { ASSERT_TRUE(peer.WaitForLine("ready", 20000).has_value()); }

  static fs::path* root_;
};
fs::path* DdsSecurity::root_ = nullptr;

TEST_F(DdsSecurity, TheOwnerReachesAnActorAndAnUnauthenticatedWriterReachesNoOne) {
  const std::string project = Dir("project");
  constexpr int kStranger = 7, kOwner = 9;
  for (const char* topic : {"POLICY_WEIGHTS", "TRANSITION_ACK"}) {
    auto secured = Peer("dds-listen", topic, 6, project, "actor");
    auto open = Peer("dds-listen", topic, 6, "", "");
    ExpectReady(*secured);
    ExpectReady(*open);
    // A stranger with no certificate, and the role that may write the topic, at once.
    auto stranger = Peer("dds-forge", topic, 2, "", "", kStranger);
    auto owner = Peer("dds-forge", topic, 2, project, std::string(topic) == "POLICY_WEIGHTS" ? "learner" : "replay", kOwner);
    const int64_t stranger_wrote = Written(*stranger), owner_wrote = Written(*owner);
    auto by_actor = Heard(*secured), openly = Heard(*open);
    // ~100 writes each; discovery (and the actor's handshake) takes a moment.
    EXPECT_GE(stranger_wrote, 50) << topic;
    EXPECT_GE(owner_wrote, 50) << topic;
    EXPECT_GE(openly[kStranger], 20) << topic << ": the unauthenticated writer did write";
    EXPECT_EQ(openly[kOwner], 0) << topic << ": an open reader hears no secured writer";
    EXPECT_GE(by_actor[kOwner], 20) << topic << ": the owner's samples reach the actor";
    EXPECT_EQ(by_actor[kStranger], 0) << topic << ": none of the stranger's samples reach the actor";
  }
}

TEST_F(DdsSecurity, ARoleMayPublishOnlyItsTopics) {
  const std::string project = Dir("project");
  // The issue's table: only the learner publishes weights, sample requests and
  // priorities; only actors publish transitions; only the replay server acks and answers.
  const std::map<std::string, std::set<std::string>> owners{
      {"POLICY_WEIGHTS", {"learner"}}, {"SAMPLE_REQUEST", {"learner"}}, {"PRIORITY_UPDATE", {"learner"}},
      {"TRANSITIONS", {"actor"}},      {"TRANSITION_ACK", {"replay"}},  {"SAMPLE_RESPONSE", {"replay"}}};
  for (const auto& [topic, roles] : owners) {
    for (const char* role : {"replay", "learner", "actor", "evaluator", "mirror", "tools"}) {
      auto writer = Peer("dds-forge", topic, 0.1, project, role);
      const auto first = writer->ReadLine(20000);
      const auto status = writer->Wait(20000);
      if (roles.count(role)) {
        EXPECT_EQ(first.value_or(""), "ready") << role << " " << topic;
        EXPECT_EQ(status, 0) << role << " " << topic;
      } else {
        EXPECT_EQ(first.value_or(""), "error DDS Security: role " + std::string(role) + " may not publish " + topic +
                                          " (permissions.p7s)");
        EXPECT_EQ(status, 2) << role << " " << topic;
      }
    }
  }
}

TEST_F(DdsSecurity, ARoleMayReadOnlyWhatItNeeds) {
  const std::string project = Dir("project");
  auto actor = Peer("dds-listen", "SAMPLE_RESPONSE", 0.1, project, "actor");
  EXPECT_EQ(actor->ReadLine(20000).value_or(""),
            "error DDS Security: role actor may not subscribe to SAMPLE_RESPONSE (permissions.p7s)");
  EXPECT_EQ(actor->Wait(20000), 2);
  auto evaluator = Peer("dds-listen", "TRANSITIONS", 0.1, project, "evaluator");
  EXPECT_EQ(evaluator->ReadLine(20000).value_or(""),
            "error DDS Security: role evaluator may not subscribe to TRANSITIONS (permissions.p7s)");
  EXPECT_EQ(evaluator->Wait(20000), 2);
}

// The mirror with its own certificate and its default channels (the
// training topics its grant lets it read) serves and stops cleanly; it once
// also subscribed BENCH_DDS, was refused, and aborted (exit 134).
TEST_F(DdsSecurity, TheMirrorWithItsDefaultChannelsRunsUnderSecurity) {
  ChildProcess mirror({std::string(DDPGFD_BINARY_DIR) + "/tools/ddpgfd-mirror", "--bus.dds_security", Dir("project")},
                      (*root_ / "mirror.log").string());
  std::this_thread::sleep_for(std::chrono::seconds(3));
  ASSERT_FALSE(mirror.Wait(0).has_value()) << "the mirror ended at start-up";
  mirror.Signal(SIGTERM);
  EXPECT_EQ(mirror.Wait(20000), 0);
}

TEST_F(DdsSecurity, CertificatesFromAnotherCaAreRefused) {
  auto project_actor = Peer("dds-listen", "POLICY_WEIGHTS", 5, Dir("project"), "actor");
  auto stranger_actor = Peer("dds-listen", "POLICY_WEIGHTS", 5, Dir("stranger"), "actor");
  ExpectReady(*project_actor);
  ExpectReady(*stranger_actor);
  // A "learner" whose certificate and permissions another CA signed.
  auto forger = Peer("dds-forge", "POLICY_WEIGHTS", 2.5, Dir("stranger"), "learner");
  EXPECT_GE(Written(*forger), 50);
  EXPECT_GE(Received(*stranger_actor), 20) << "the forger's own domain hears it";
  EXPECT_EQ(Received(*project_actor), 0) << "the project's actor never does";
}

TEST_F(DdsSecurity, AnUnauthenticatedReaderHearsNothing) {
  auto eavesdropper = Peer("dds-listen", "TRANSITIONS", 4, "", "");
  auto replay = Peer("dds-listen", "TRANSITIONS", 4, Dir("project"), "replay");
  ExpectReady(*eavesdropper);
  ExpectReady(*replay);
  auto actor = Peer("dds-forge", "TRANSITIONS", 2, Dir("project"), "actor");
  EXPECT_GE(Written(*actor), 50);
  EXPECT_GE(Received(*replay), 20);
  EXPECT_EQ(Received(*eavesdropper), 0);
}

TEST_F(DdsSecurity, BadCredentialsFailWithOneLineNamingTheCause) {
  const std::string plugins = DefaultDdsSecurityPluginDir();
  auto message = [&](const std::string& dir, const std::string& role) -> std::string {
    try {
      (void)DdsSecurityConfig(dir, role, plugins);
    } catch (const StartupError& e) {
      return e.what();
    }
    return "";
  };
  const fs::path copy = *root_ / "copy";
  fs::copy(Dir("project"), copy, fs::copy_options::recursive);
  EXPECT_EQ(message(copy.string(), "learner"), "");
  EXPECT_EQ(message(copy.string(), "pilot"),
            "bus.dds_role: 'pilot' is not a role (replay, learner, actor, evaluator, mirror, tools)");
  EXPECT_EQ(message((*root_ / "none").string(), "learner"),
            "bus.dds_security: " + (*root_ / "none").string() +
                " is not a directory (make one with `ddpgfd security init DIR`)");
  ::chmod((copy / "learner/key.pem").c_str(), 0644);
  EXPECT_EQ(message(copy.string(), "learner"),
            "bus.dds_security: " + (copy / "learner/key.pem").string() + " is readable by others (chmod 600 it)");
  fs::remove(copy / "permissions.p7s");
  EXPECT_EQ(message(copy.string(), "actor"), "bus.dds_security: the signed permissions document " +
                                                 (copy / "permissions.p7s").string() +
                                                 " is missing (make one with `ddpgfd security init DIR`)");
  // Credentials are never overwritten.
  try {
    security::MakeDdsCredentials(Dir("project"));
    ADD_FAILURE() << "overwrote credentials";
  } catch (const StartupError& e) {
    EXPECT_NE(std::string(e.what()).find("exists and is not an empty directory"), std::string::npos) << e.what();
  }
}

// Security is on by default beyond this host: a process whose Cyclone
// configuration reaches other hosts needs credentials (or an explicit "off").
TEST_F(DdsSecurity, WithoutCredentialsOnlyAHostLocalConfigurationIsAccepted) {
  EXPECT_TRUE(IsHostLocalDdsConfig(HostLocalDdsConfig()));
  EXPECT_TRUE(IsHostLocalDdsConfig("file://" + std::string(DDPGFD_SOURCE_DIR) + "/deploy/cyclonedds/loopback.xml"));
  EXPECT_TRUE(IsHostLocalDdsConfig(HostLocalDdsConfig() + ",<CycloneDDS><Domain Id=\"any\"/></CycloneDDS>"));
  EXPECT_FALSE(IsHostLocalDdsConfig(""));  // Cyclone's defaults: every interface, multicast
  EXPECT_FALSE(IsHostLocalDdsConfig("file:///no/such/file.xml"));
  const std::string eth0 = R"(<CycloneDDS><Domain Id="any"><General><Interfaces><NetworkInterface name="eth0"/>)"
                           R"(</Interfaces><AllowMulticast>false</AllowMulticast></General></Domain></CycloneDDS>)";
  EXPECT_FALSE(IsHostLocalDdsConfig(eth0));
  EXPECT_FALSE(IsHostLocalDdsConfig(HostLocalDdsConfig() + "," + eth0));  // lo and eth0
  std::string multicast = HostLocalDdsConfig();
  multicast.replace(multicast.find("<AllowMulticast>false"), 21, "<AllowMulticast>true");
  EXPECT_FALSE(IsHostLocalDdsConfig(multicast));

  BusConfig c;
  c.dds_config = eth0;
  try {
    (void)EffectiveDdsConfig(c);
    ADD_FAILURE() << "a configuration beyond this host was taken without credentials";
  } catch (const StartupError& e) {
    EXPECT_NE(std::string(e.what()).find("ddpgfd security init DIR"), std::string::npos) << e.what();
  }
  c.dds_security = "off";
  EXPECT_EQ(EffectiveDdsConfig(c), eth0);
  c.dds_security = Dir("project");
  c.dds_role = "learner";
  EXPECT_NE(EffectiveDdsConfig(c).find("learner/cert.pem"), std::string::npos);
  c.dds_security = "";
  c.dds_config = HostLocalDdsConfig();
  EXPECT_EQ(EffectiveDdsConfig(c), HostLocalDdsConfig());
}

TEST_F(DdsSecurity, PrivateKeysAreTheOwnersOnly) {
  struct stat st {};
  for (const char* file : {"ca.key", "learner/key.pem", "actor/key.pem", "replay/key.pem"}) {
    ASSERT_EQ(::stat((*root_ / "project" / file).c_str(), &st), 0) << file;
    EXPECT_EQ(st.st_mode & 0777, 0600u) << file;
  }
  ASSERT_EQ(::stat((*root_ / "project").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0700u);
}

}  // namespace
}  // namespace ddpgfd::bus
