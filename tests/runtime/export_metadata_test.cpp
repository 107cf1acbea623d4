// Tests for runtime/export_metadata: metadata as `skyear export` writes it parses; each field
// a hostile or broken archive could carry (sizes of 0 or 2^40, a sample rate that disagrees with
// the frontend, the frontend summary removed, wrong types, non-finite numbers) is refused with
// the key named; the calibration hop, absent in older exports, is read when present.
#include "runtime/export_metadata.h"

#include <gtest/gtest.h>

#include <functional>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/options.h"
#include "tests/test_util.h"

namespace skyear {
namespace {

using json = nlohmann::json;
using test::ExpectThrowNaming;

// The fields the exporter writes, for the default frontend and patch size.
json ValidMetadata() {
  const FrontendOptions f;
  const PatchGrid grid = PatchGrid::From(f, PatchOptions{});
  json m;
  m["format_version"] = kExportFormatVersion;
  m["toolkit_version"] = "0.1.0";
  m["scenario"] = "desert";
  m["mask_ratio"] = 0.75;
  m["top_k_percent"] = 10.0;
  m["score_mode"] = "complementary";
  m["score_space"] = "normalized";
  m["threshold"] = 1.25;
  m["config_hash"] = "0123456789abcdef";
  m["norm_mean"] = -40.0;
  m["norm_std"] = 12.0;
  m["patch_size"] = grid.patch;
  m["num_patches"] = grid.num_patches();
  m["clip_samples"] = f.ClipSamples();
  m["sample_rate"] = f.stft.sample_rate;
  m["frontend_yaml"] = OptionsToString(f);
  m["frontend"] = {{"sample_rate", f.stft.sample_rate}, {"n_fft", f.stft.n_fft}, {"hop_length", f.stft.hop_length},
                   {"n_mels", f.mel.n_mels}, {"n_frames", f.n_frames}};
  return m;
}

TEST(ExportMetadataTest, WhatTheExporterWritesParses) {
  const ExportMetadata m = ParseExportMetadata(ValidMetadata().dump(), "model.pt");
  EXPECT_EQ(m.scenario, "desert");
  EXPECT_EQ(m.clip_samples, FrontendOptions{}.ClipSamples());
  EXPECT_EQ(m.num_patches, PatchGrid::From(FrontendOptions{}, PatchOptions{}).num_patches());
  EXPECT_EQ(m.adaptive.mode, "none");  // absent in older exports
  EXPECT_EQ(m.score_numerics, "fp32");  // likewise
  json bf16 = ValidMetadata();
  bf16["score_numerics"] = "bf16";
  EXPECT_EQ(ParseExportMetadata(bf16.dump(), "model.pt").score_numerics, "bf16");
  EXPECT_EQ(m.calibration_hop_seconds, 0.0);  // absent in older exports: unknown
  json hop = ValidMetadata();
  hop["calibration_hop_seconds"] = 0.25;
  EXPECT_EQ(ParseExportMetadata(hop.dump(), "model.pt").calibration_hop_seconds, 0.25);
}

struct Broken {
  const char* what;
  std::function<void(json&)> edit;
  std::vector<std::string> named;
};

TEST(ExportMetadataTest, EveryHostileFieldIsRefusedByName) {
  const FrontendOptions f;
  const std::vector<Broken> cases = {
      {"sample_rate 0", [](json& m) { m["sample_rate"] = 0; }, {"key 'sample_rate'", "[1, 1000000]"}},
      {"sample_rate negative", [](json& m) { m["sample_rate"] = -16000; }, {"key 'sample_rate'"}},
      {"sample_rate disagreeing", [&](json& m) { m["sample_rate"] = f.stft.sample_rate * 2; }, {"key 'sample_rate'", "the frontend's sample rate"}},
      {"clip_samples 0", [](json& m) { m["clip_samples"] = 0; }, {"key 'clip_samples'"}},
      {"clip_samples 2^40", [](json& m) { m["clip_samples"] = int64_t{1} << 40; }, {"key 'clip_samples'"}},
      {"clip_samples off by one", [&](json& m) { m["clip_samples"] = f.ClipSamples() + 1; }, {"key 'clip_samples'", "the frontend's clip"}},
      {"num_patches 0", [](json& m) { m["num_patches"] = 0; }, {"key 'num_patches'"}},
      {"num_patches wrong", [](json& m) { m["num_patches"] = m["num_patches"].get<int>() + 1; }, {"key 'num_patches'", "patch grid"}},
      {"patch_size not dividing", [](json& m) { m["patch_size"] = 7; }, {"key 'patch_size'"}},
      {"frontend removed", [](json& m) { m.erase("frontend"); }, {"key 'frontend'", "missing or malformed"}},
      {"frontend disagreeing with frontend_yaml", [&](json& m) { m["frontend"]["sample_rate"] = f.stft.sample_rate + 1; },
       {"key 'frontend.sample_rate'", "as frontend_yaml says"}},
      {"frontend_yaml removed", [](json& m) { m.erase("frontend_yaml"); }, {"key 'frontend_yaml'"}},
      {"frontend_yaml not YAML", [](json& m) { m["frontend_yaml"] = "{[: :"; }, {"frontend_yaml"}},
      {"norm_std 0", [](json& m) { m["norm_std"] = 0.0; }, {"key 'norm_std'", "> 0"}},
      {"threshold a string", [](json& m) { m["threshold"] = "high"; }, {"key 'threshold'"}},
      {"mask_ratio 1", [](json& m) { m["mask_ratio"] = 1.0; }, {"key 'mask_ratio'"}},
      {"top_k_percent 0", [](json& m) { m["top_k_percent"] = 0.0; }, {"key 'top_k_percent'"}},
      {"score_mode unknown", [](json& m) { m["score_mode"] = "all"; }, {"key 'score_mode'"}},
      {"score_numerics unknown", [](json& m) { m["score_numerics"] = "fp16"; }, {"key 'score_numerics'", "fp32 or bf16"}},
      {"score_numerics a number", [](json& m) { m["score_numerics"] = 16; }, {"key 'score_numerics'"}},
      {"calibration_hop_seconds 0", [](json& m) { m["calibration_hop_seconds"] = 0.0; },
       {"key 'calibration_hop_seconds'", "(0, 3600]"}},
      {"calibration_hop_seconds a string", [](json& m) { m["calibration_hop_seconds"] = "half"; },
       {"key 'calibration_hop_seconds'"}},
      {"scenario empty", [](json& m) { m["scenario"] = ""; }, {"key 'scenario'"}},
      {"format_version a float", [](json& m) { m["format_version"] = 1.5; }, {"key 'format_version'"}},
      {"format_version newer", [](json& m) { m["format_version"] = kExportFormatVersion + 1; }, {"newer than this runtime"}},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.what);
    json m = ValidMetadata();
    c.edit(m);
    std::vector<std::string> named = c.named;
    named.push_back("model.pt");
    ExpectThrowNaming<InputError>([&] { ParseExportMetadata(m.dump(), "model.pt"); }, named);
  }
  ExpectThrowNaming<InputError>([] { ParseExportMetadata("[1,2]", "model.pt"); }, "expected a JSON object");
  ExpectThrowNaming<InputError>([] { ParseExportMetadata("{\"format_version\":", "model.pt"); }, "missing or malformed");
}

}  // namespace
}  // namespace skyear
