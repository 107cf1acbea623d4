// Rendering a planned flight (see flight_render.h).
#include "sim/flight_render.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

#include "audio/level.h"
#include "audio/resample.h"
#include "core/error.h"
#include "core/logging.h"
#include "core/rng.h"
#include "datasets/audio_pool.h"
#include "datasets/test_audio.h"

namespace skyear {
namespace {
using nlohmann::json;

std::vector<float> Channel0(const AudioBuffer& b) { return ExtractChannel(b, 0); }

}  // namespace

RenderedFlight RenderFlight(const LoadedFlight& lf, const Corpus& corpus, const FlightPlan& plan, uint64_t seed,
                            bool separate_victim, int threads) {
  const FlightConfig& fc = lf.flight;
  const ArrayConfig& array = lf.array;
  const ScenarioConfig& scenario = lf.scenario;
  const int fs = array.sample_rate;
  const int src_rate = lf.base.data.frontend.stft.sample_rate;
  const double full_scale = array.full_scale_db_spl;
  const int64_t frames = plan.trajectory.total_samples();
  const int M = array.num_mics();
  const auto& active = lf.base.data.corpus.active_level;

  const Corpus scoped = corpus.ForScenario(scenario.name);
  spdlog::info("simulate-flight: loading corpus {} for scenario {} at {} Hz", corpus.origin, scenario.name, src_rate);
  const AudioPool uav(scoped.OfRole(Role::kUav), src_rate, lf.base.data.corpus, threads);
  const AudioPool ambience(scoped.OfRole(Role::kAmbience), src_rate, lf.base.data.corpus, threads);
  const AudioPool victims(scoped.OfRole(Role::kVictim), src_rate, lf.base.data.corpus, threads);
  if (uav.empty() || ambience.empty())
    throw InputError(corpus.origin + ": no usable UAV or ambience recordings for scenario " + scenario.name);
  if (victims.size() < 2)
    throw InputError(corpus.origin + ": a victim call needs clips from 2 different victim recordings, the corpus has " +
                     std::to_string(victims.size()));

  RenderedFlight r;
  r.recordings = {{"uav", uav.size()},
                  {"ambience", ambience.size()},
                  {"victim", victims.size()},
                  {"uav_seconds", uav.total_seconds()},
                  {"ambience_seconds", ambience.total_seconds()},
                  {"victim_seconds", victims.total_seconds()}};
  const FractionalDelayInterpolator interpolator(fc.render.interpolation);
  const int H = fc.render.interpolation.half_width;
  const std::vector<int> mics = AllMics(array), mic0 = {0};
  const std::vector<Vec3> rotors = fc.rotor_positions();

  // Rotor and plane-wave signals must cover every delay across the airframe.
  double aperture_m = 0.0;
  for (const auto& m : array.mics) {
    const Vec3 mic(m[0], m[1], m[2]);
    aperture_m = std::max(aperture_m, mic.norm());
    for (const auto& rotor : rotors) aperture_m = std::max(aperture_m, (rotor - mic).norm());
  }
  const int64_t margin = static_cast<int64_t>(std::ceil(aperture_m / array.speed_of_sound * fs)) + H + 2;
  auto noise_source = [&](const AudioPool& pool, uint64_t source_seed, double level_db_spl) {
    Rng rng(source_seed);
    const int64_t wanted = frames + 2 * margin;
    const int64_t at_source_rate = static_cast<int64_t>(std::ceil(static_cast<double>(wanted) * src_rate / fs)) + 1;
    SourceSignal s;
    s.samples = Resample(pool.DrawSegment(rng, at_source_rate, level_db_spl, full_scale), 1, src_rate, fs);
    s.origin = margin;
    return s;
  };

  const int waves = fc.ambience.plane_waves;
  const int64_t calls_estimate = static_cast<int64_t>(
      plan.trajectory.duration_s() / (fc.victim.call_seconds() + fc.victim.pause_s[0]) + 2);
  Progress progress("simulate-flight", waves + static_cast<int64_t>(rotors.size()) + calls_estimate + 1);
  int64_t done = 0;
  r.mix = AudioBuffer{fs, M, std::vector<float>(static_cast<size_t>(frames) * M, 0.0f)};

  // Ambience first, so that mic 0 can be measured alone before the rotors are added.
  const uint64_t directions_seed = DeriveSeed(seed, {HashString("flight-ambience-directions")});
  r.ambience_directions = RandomDirections(directions_seed, waves);
  r.ambience_wave_level_db_spl = scenario.levels.ambience_db_spl - 10.0 * std::log10(static_cast<double>(waves));
  r.seeds["ambience_directions"] = directions_seed;
  r.seeds["ambience"] = json::array();
  for (int w = 0; w < waves; ++w) {
    const uint64_t s = DeriveSeed(seed, {HashString("flight-ambience"), static_cast<uint64_t>(w)});
    r.seeds["ambience"].push_back(s);
    AddBodyPlaneWave(array, r.ambience_directions[w], noise_source(ambience, s, r.ambience_wave_level_db_spl),
                     interpolator, mics, &r.mix, threads);
    progress.Update(++done);
  }
  {
    const std::vector<float> amb0 = Channel0(r.mix);
    r.ambience_active_db_spl = DbfsToDbSpl(ActiveLevelDbfs(amb0.data(), amb0.size(), fs, active), full_scale);
    r.ambience_rms_db_spl = DbfsToDbSpl(RmsDbfs(amb0.data(), amb0.size()), full_scale);
  }

  r.rotor_level_db_spl = RotorLevelAt1mDbSpl(array, rotors, scenario.levels.uav_db_spl);
  r.seeds["rotors"] = json::array();
  {
    AudioBuffer uav0{fs, 1, std::vector<float>(frames, 0.0f)};
    for (size_t k = 0; k < rotors.size(); ++k) {
      const uint64_t s = DeriveSeed(seed, {HashString("flight-rotor"), static_cast<uint64_t>(k)});
      r.seeds["rotors"].push_back(s);
      const SourceSignal signal = noise_source(uav, s, r.rotor_level_db_spl);
      AddBodyPointSource(array, rotors[k], signal, interpolator, mics, &r.mix, threads);
      AddBodyPointSource(array, rotors[k], signal, interpolator, mic0, &uav0, threads);
      progress.Update(++done);
    }
    r.uav_active_db_spl = DbfsToDbSpl(ActiveLevelDbfs(uav0.samples.data(), frames, fs, active), full_scale);
    r.uav_rms_db_spl = DbfsToDbSpl(RmsDbfs(uav0.samples.data(), frames), full_scale);
  }
  r.noise_mic0 = Channel0(r.mix);

  // The victim's emission track: every call that can be heard during the recording.
  const Vec3 source = fc.victim_position();
  const double longest_delay_s = (plan.trajectory.MaxDistanceTo(source) + aperture_m) / array.speed_of_sound;
  const double track_start_s = std::min(-longest_delay_s, fc.victim.first_call_s);
  const uint64_t calls_seed = DeriveSeed(seed, {HashString("flight-victim-calls")});
  r.seeds["victim_calls"] = calls_seed;
  r.calls = ScheduleVictimCalls(fc.victim, plan.trajectory.duration_s(), fs, calls_seed);
  SourceSignal track;
  track.origin = static_cast<int64_t>(std::ceil(-track_start_s * fs)) + H + 2;
  track.samples.assign(static_cast<size_t>(track.origin + frames + H + 2), 0.0f);
  TestAudioOptions protocol = lf.base.data.test_audio;  // the single-channel protocol's clip picking
  protocol.duration_seconds = fc.victim.call_seconds();
  protocol.victim_clips = fc.victim.clips_per_call;
  protocol.victim_clip_seconds = fc.victim.clip_seconds;
  protocol.level_jitter_db = 0.0;
  const TestAudioGenerator calls(uav, ambience, victims, scenario, full_scale, protocol);
  r.seeds["victim_call_clips"] = json::array();
  for (const VictimCall& call : r.calls) {
    const uint64_t s = DeriveSeed(seed, {HashString("flight-victim-call"), static_cast<uint64_t>(call.index)});
    r.seeds["victim_call_clips"].push_back(s);
    // At the reference distance the protocol's attenuation is 1: the call at the victim level.
    const TestAudio t = calls.Make(s, scenario.propagation.reference_distance_m, true);
    r.call_files.push_back(t.victim_files);
    const std::vector<float> at_array_rate = Resample(t.victim, 1, src_rate, fs);
    const int64_t at = track.origin + std::llround(call.start_s * fs);
    for (size_t i = 0; i < at_array_rate.size(); ++i) {
      const int64_t k = at + static_cast<int64_t>(i);
      if (k >= 0 && k < static_cast<int64_t>(track.samples.size())) track.samples[k] += at_array_rate[i];
    }
    progress.Update(std::min(++done, waves + static_cast<int64_t>(rotors.size()) + calls_estimate));
  }
  if (separate_victim) {
    r.victim = AudioBuffer{fs, M, std::vector<float>(static_cast<size_t>(frames) * M, 0.0f)};
    AddWorldPointSource(plan.trajectory, array, source, scenario.propagation, track, interpolator, mics, &r.victim, threads);
  } else {
    AddWorldPointSource(plan.trajectory, array, source, scenario.propagation, track, interpolator, mics, &r.mix, threads);
  }
  AudioBuffer victim0{fs, 1, std::vector<float>(frames, 0.0f)};
  AddWorldPointSource(plan.trajectory, array, source, scenario.propagation, track, interpolator, mic0, &victim0, threads);
  r.victim_mic0 = std::move(victim0.samples);
  progress.Finish();
  return r;
}

}  // namespace skyear
