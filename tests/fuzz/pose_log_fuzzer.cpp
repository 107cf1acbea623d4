// Fuzzes the pose log reader (runtime/pose_log) and interpolation at the log's ends and middle.
#include <cmath>

#include "core/error.h"
#include "runtime/pose_log.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  skyear::fuzz::QuietEnvironment();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    const skyear::PoseLog log = skyear::PoseLog::Load(skyear::fuzz::WriteInput("poses.csv", data, size));
    for (double f : {0.0, 0.37, 1.0}) {
      const skyear::Pose p = log.At(log.t_first() + f * (log.t_last() - log.t_first()));
      if (!std::isfinite(p.position.x()) || !std::isfinite(p.yaw)) __builtin_trap();  // a loaded log is finite
    }
    log.CoversAudio(log.t_last());
  } catch (const skyear::Error&) {
  }
  return 0;
}
