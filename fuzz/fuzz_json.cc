// JSON parameter and camera readers: hoi::ParseJson (depth limit), SMPL-X parameters
// (body::ParamsFromJson, CamTranslation), cameras from parameters, from calibration.json /
// extrinsic.json and from the store's camera JSON. Any input gives a value or a hoi::Error.
#include <cstdint>
#include <string_view>

#include "fuzz_util.h"
#include "hoi/body/smplx_model.h"
#include "hoi/camera/pinhole_camera.h"
#include "hoi/core/error.h"
#include "hoi/core/file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  nlohmann::json j;
  try {
    j = hoi::ParseJson(text, "fuzz.json");
  } catch (const hoi::Error&) {
    return 0;
  }
  const auto attempt = [](auto&& f) {
    try {
      f();
    } catch (const hoi::Error&) {
    }
  };
  attempt([&] { hoi::body::ParamsFromJson(j, "fuzz.json"); });
  attempt([&] { hoi::body::CamTranslation(j, "fuzz.json"); });
  attempt([&] { hoi::camera::CameraFromSmplxParameters(j, 64, 48, "fuzz.json"); });
  attempt([&] { hoi::camera::CameraFromJson(j); });
  const auto file = hoi::fuzz::InputFile(data, size, "calibration.json");
  attempt([&] { hoi::camera::CameraFromCalibration(file, file, 64, 48); });
  return 0;
}
