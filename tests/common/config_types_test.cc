// Config value kinds parsed once at start-up: enumerations and lists of
// layer widths, from a TOML file and from flags; DeriveSeed's streams.
#include <gtest/gtest.h>

#include <fstream>
#include <set>

#include "common/config/config_registry.h"
#include "common/error.h"
#include "common/seed.h"
#include "common/status.h"

namespace ddpgfd {
namespace {

enum class Colour { kRed, kGreen };
const std::vector<std::pair<std::string_view, Colour>> kColours{{"red", Colour::kRed}, {"green", Colour::kGreen}};

struct Fields {
  Colour colour = Colour::kRed;
  std::vector<int32_t> widths{64, 64};
  std::vector<double> box{0.0, 0.0, 0.0};
};

void Register(ConfigRegistry& r, Fields& f) {
  r.AddEnum("colour", &f.colour, kColours, "a colour");
  r.Add("widths", &f.widths, "layer widths");
  r.Add("box", &f.box, "a box corner");
}

std::string WriteFile(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "/ddpgfd_config_types_" + name + ".toml";
  std::ofstream(path) << text;
  return path;
}

void ApplyFlags(ConfigRegistry& r, std::vector<const char*> argv) {
  CLI::App app;
  r.AddToCli(app);
  argv.insert(argv.begin(), "test");
  app.parse(static_cast<int>(argv.size()), argv.data());
  r.ApplyParsedCli();
}

TEST(ConfigTypes, EnumsAndWidthsFromAFile) {
  Fields f;
  ConfigRegistry r;
  Register(r, f);
  r.LoadFile(WriteFile("good", "colour = \"green\"\nwidths = [256, 128, 32]\n"));
  EXPECT_EQ(f.colour, Colour::kGreen);
  EXPECT_EQ(f.widths, (std::vector<int32_t>{256, 128, 32}));
  EXPECT_NE(r.Dump().find("colour = \"green\""), std::string::npos) << r.Dump();
  EXPECT_NE(r.Dump().find("widths = [256, 128, 32]"), std::string::npos) << r.Dump();
}

TEST(ConfigTypes, EnumsAndWidthsFromFlags) {
  Fields f;
  ConfigRegistry r;
  Register(r, f);
  ApplyFlags(r, {"--colour", "green", "--widths", "8", "4"});
  EXPECT_EQ(f.colour, Colour::kGreen);
  EXPECT_EQ(f.widths, (std::vector<int32_t>{8, 4}));
}

TEST(ConfigTypes, ListsOfNumbersFromAFileAndFlags) {
  Fields f;
  ConfigRegistry r;
  Register(r, f);
  r.LoadFile(WriteFile("box", "box = [0.25, -0.5, 1]\n"));
  EXPECT_EQ(f.box, (std::vector<double>{0.25, -0.5, 1.0}));
  ApplyFlags(r, {"--box", "1.5", "2", "-3e-2"});
  EXPECT_EQ(f.box, (std::vector<double>{1.5, 2.0, -0.03}));
  Fields g;
  ConfigRegistry bad;
  Register(bad, g);
  EXPECT_THROW(bad.LoadFile(WriteFile("bad_box", "box = [0.25, \"far\"]\n")), StartupError);
}

TEST(ConfigTypes, BadValuesNameTheKeyAndTheChoices) {
  {
    Fields f;
    ConfigRegistry r;
    Register(r, f);
    try {
      r.LoadFile(WriteFile("bad_enum", "colour = \"blue\"\n"));
      FAIL();
    } catch (const StartupError& e) {
      EXPECT_NE(std::string(e.what()).find("colour: 'blue' is not one of red | green"), std::string::npos) << e.what();
    }
  }
  {
    Fields f;
    ConfigRegistry r;
    Register(r, f);
    EXPECT_THROW(r.LoadFile(WriteFile("bad_width", "widths = [64, \"wide\"]\n")), StartupError);
    EXPECT_THROW(r.LoadFile(WriteFile("huge_width", "widths = [64, 5000000000]\n")), StartupError);
  }
  {
    Fields f;
    ConfigRegistry r;
    Register(r, f);
    try {
      ApplyFlags(r, {"--colour", "blue"});
      FAIL();
    } catch (const StartupError& e) {
      EXPECT_NE(std::string(e.what()).find("--colour: 'blue' is not one of red | green"), std::string::npos) << e.what();
    }
  }
}

TEST(DeriveSeed, SplitMix64MatchesTheReference) {
  // The first output of SplitMix64 from state 0 (Steele, Lea, Flood 2014; the
  // value every reference implementation prints).
  EXPECT_EQ(SplitMix64(0), 0xe220a8397b1dcdafull);
}

TEST(DeriveSeed, StreamsAreDistinctAndReproducible) {
  EXPECT_EQ(DeriveSeed(7, "episodes", 3), DeriveSeed(7, "episodes", 3));
  std::set<uint64_t> seen;
  for (uint64_t base : {0ull, 1ull, 2ull}) {
    for (const char* purpose : {"episodes", "eval-episodes", "action-noise", "replay-sampler"}) {
      for (uint64_t index = 0; index < 16; ++index) seen.insert(DeriveSeed(base, purpose, index));
    }
  }
  EXPECT_EQ(seen.size(), 3u * 4u * 16u);  // no two (base, purpose, index) share a seed
}

TEST(StatusOr, HoldsAValueOrWhyNot) {
  const StatusOr<int> good(5);
  ASSERT_TRUE(good.ok());
  EXPECT_EQ(*good, 5);
  const StatusOr<int> bad(Status::Invalid("no value"));
  EXPECT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().message(), "no value");
  const StatusOr<int> from_ok(Status::Ok());  // a misuse: still not ok
  EXPECT_FALSE(from_ok.ok());
  EXPECT_EQ(Status::Invalid("x").WithContext("item 3: ").message(), "item 3: x");
}

}  // namespace
}  // namespace ddpgfd
