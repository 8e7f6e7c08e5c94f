#include "common/logging.h"

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <memory>

#include "common/error.h"

namespace ddpgfd {

void SetupLogging(const std::string& process_name, const std::string& level) {
  const auto parsed = spdlog::level::from_str(level);
  // from_str maps unknown names to "off"; only a literal "off" means off.
  if (parsed == spdlog::level::off && level != "off") {
    throw StartupError("log-level: unknown level '" + level +
                       "' (trace, debug, info, warn, error, critical, off)");
  }
  // Not registered by name, so a test may set logging up more than once.
  auto sink = std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
  auto logger = std::make_shared<spdlog::logger>(process_name, std::move(sink));
  logger->set_pattern("%Y-%m-%dT%H:%M:%S.%e %^%l%$ [%n %P] %v");
  logger->set_level(parsed);
  spdlog::set_default_logger(std::move(logger));
}

}  // namespace ddpgfd
