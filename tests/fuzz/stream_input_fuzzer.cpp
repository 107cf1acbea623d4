// Fuzzes what skyear-onboard reads from live streams: pose CSV lines through a pipe
// (runtime/pose_stream, appended to a streamed PoseLog with a gap limit) and raw PCM through
// a pipe (runtime/audio_source). The first byte picks the stream and the PCM layout. A
// streamed log must stay strictly increasing and finite whatever rows arrive; a PCM source
// must give whole frames only and drop less than one frame.
#include <unistd.h>

#include <cmath>
#include <string>
#include <vector>

#include "core/error.h"
#include "runtime/audio_source.h"
#include "runtime/pose_stream.h"
#include "tests/fuzz/fuzz_util.h"

namespace {

// A pipe holding `bytes` with its writer closed (inputs are far below the pipe's 64 KiB).
int PipeWith(const uint8_t* data, size_t size) {
  int fds[2];
  if (::pipe(fds) != 0) __builtin_trap();
  if (size > 0 && ::write(fds[1], data, size) != static_cast<ssize_t>(size)) __builtin_trap();
  ::close(fds[1]);
  return fds[0];
}

void Poses(const uint8_t* data, size_t size) {
  const int fd = PipeWith(data, size);
  const std::string path = "/dev/fd/" + std::to_string(fd);
  try {
    skyear::PoseStream stream(path);
    skyear::PoseLog log = skyear::PoseLog::Streamed(path);
    log.set_max_gap_seconds(0.5);
    stream.WaitUntilCovered(&log, 1e9, 0.0);
    const auto& rows = log.poses();
    for (size_t i = 0; i < rows.size(); ++i) {
      if (!std::isfinite(rows[i].t) || !std::isfinite(rows[i].position.x())) __builtin_trap();
      if (i > 0 && !(rows[i].t > rows[i - 1].t)) __builtin_trap();
    }
    if (log.size() >= 2) {
      for (double f : {0.0, 0.5, 1.0}) {
        const double t = log.t_first() + f * (log.t_last() - log.t_first());
        if (log.Covers(t) && !std::isfinite(log.At(t).position.y())) __builtin_trap();
      }
      log.DropBefore(log.t_last());
      if (log.size() < 2) __builtin_trap();
    }
  } catch (const skyear::Error&) {
  }
  ::close(fd);
}

void Pcm(uint8_t layout, const uint8_t* data, size_t size) {
  const int fd = PipeWith(data, size);
  const int channels = 1 + layout % 8;
  const bool f32 = (layout / 8) % 2;
  auto source = skyear::OpenRawPcm(fd, "stdin", 16000, channels, f32 ? skyear::PcmFormat::kF32Le : skyear::PcmFormat::kS16Le);
  const size_t frame_bytes = static_cast<size_t>(channels) * (f32 ? 4 : 2);
  std::vector<float> out;
  size_t frames = 0;
  for (int64_t chunk = 1 + layout % 5; const int64_t got = source->Read(chunk, &out); chunk = 1 + (chunk * 7) % 13) {
    if (got > chunk || out.size() != static_cast<size_t>(got) * channels) __builtin_trap();
    frames += static_cast<size_t>(got);
  }
  if (frames != size / frame_bytes || static_cast<size_t>(source->truncated_bytes()) != size % frame_bytes) __builtin_trap();
  ::close(fd);
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  skyear::fuzz::QuietEnvironment();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  if (data[0] % 2 == 0) Poses(data + 1, size - 1);
  else Pcm(data[0] / 2, data + 1, size - 1);
  return 0;
}
