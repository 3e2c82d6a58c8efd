hoi_add_library(core DEPS Eigen3::Eigen fmt::fmt spdlog::spdlog nlohmann_json::nlohmann_json Threads::Threads libzip::zip)
