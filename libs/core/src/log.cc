#include "hoi/core/log.h"

#include <spdlog/sinks/stdout_color_sinks.h>

#include <string>

namespace hoi {

void InitLogging(std::string_view level) {
  auto logger = spdlog::get("hoi");
  if (!logger) {
    logger = spdlog::stderr_color_mt("hoi");
    logger->set_pattern("[%H:%M:%S.%e] [%^%l%$] %v");
    spdlog::set_default_logger(logger);
  }
  spdlog::set_level(spdlog::level::from_str(std::string(level)));
}

}  // namespace hoi
