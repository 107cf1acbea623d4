// Tests for datasets/feature_store: round trip, h5py readability, hostile files.
#include "datasets/feature_store.h"

#include <gtest/gtest.h>

#include <numeric>

#include "core/error.h"
#include "core/rng.h"
#include "tests/test_util.h"

namespace skyear {
namespace {
namespace fs = std::filesystem;

FeatureStore MakeStore(int64_t clips) {
  FeatureStore s;
  s.frontend.mel.n_mels = 16;
  s.frontend.n_frames = 8;
  s.frontend.mel.mel_scale = "slaney";
  s.clips = clips;
  Rng rng(1);
  NormStats stats;
  for (int64_t i = 0; i < clips * 16 * 8; ++i) s.logmel.push_back(static_cast<float>(-30 + 5 * rng.Normal()));
  stats.Add(s.logmel.data(), s.logmel.size());
  s.norm_mean = stats.mean();
  s.norm_std = stats.std();
  for (int64_t i = 0; i < clips; ++i) s.clip_index.push_back(100 + i);
  s.provenance_json = "{\"seed\": 3}";
  return s;
}

TEST(FeatureStoreTest, RoundTripKeepsValuesAttributesAndStatistics) {
  test::TempDir dir;
  const FeatureStore s = MakeStore(5);
  EXPECT_NEAR(s.norm_mean, -30, 0.5);
  EXPECT_NEAR(s.norm_std, 5, 0.3);
  WriteFeatureStore(dir / "f.h5", s);
  const FeatureStore r = ReadFeatureStore(dir / "f.h5");
  EXPECT_EQ(r.clips, 5);
  EXPECT_EQ(r.logmel, s.logmel);
  EXPECT_EQ(r.clip_index, s.clip_index);
  EXPECT_EQ(r.frontend.mel.mel_scale, "slaney");
  EXPECT_EQ(r.frontend.mel.n_mels, 16);
  EXPECT_EQ(r.frontend.stft.hop_length, 160);
  EXPECT_DOUBLE_EQ(r.frontend.mel.f_max, 8000.0);
  EXPECT_DOUBLE_EQ(r.norm_mean, s.norm_mean);
  EXPECT_EQ(r.provenance_json, s.provenance_json);
}

TEST(FeatureStoreTest, ReadableByH5py) {
  const std::string python = test::PythonWith({"h5py", "numpy"});
  if (python.empty()) GTEST_SKIP() << "python3-h5py not installed";
  test::TempDir dir;
  const FeatureStore s = MakeStore(3);
  WriteFeatureStore(dir / "f.h5", s);
  const std::string script =
      "import h5py, json, numpy as np; f = h5py.File('" + (dir / "f.h5").string() + "', 'r'); d = f['logmel']; "
      "a = d.attrs; assert d.shape == (3, 16, 8) and d.dtype == np.float32; "
      "assert a['mel_scale'] == 'slaney' and a['pad_mode'] == 'reflect' and a['n_fft'] == 512; "
      "assert json.loads(a['provenance'])['seed'] == 3; "
      "assert list(f['clip_index'][:]) == [100, 101, 102]; "
      "print('%.6f %.6f' % (float(d[1, 2, 3]), float(a['norm_std'])))";
  const auto r = test::RunCommand(python + " -c \"" + script + "\"");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  char expected[64];
  std::snprintf(expected, sizeof expected, "%.6f %.6f\n", s.logmel[1 * 128 + 2 * 8 + 3], s.norm_std);
  EXPECT_EQ(r.output, expected);
}

TEST(FeatureStoreTest, HostileFilesAreRejectedWithTheirName) {
  test::TempDir dir;
  test::WriteBytes(dir / "text.h5", "not hdf5 at all");
  try {
    ReadFeatureStore(dir / "text.h5");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("text.h5: not an HDF5 file"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ReadFeatureStore(dir / "missing.h5"), InputError);
}

TEST(FeatureStoreTest, InconsistentStoreIsNotWrittenAtAll) {
  test::TempDir dir;
  FeatureStore s = MakeStore(2);
  s.logmel.pop_back();
  EXPECT_THROW(WriteFeatureStore(dir / "bad.h5", s), OutputError);
  EXPECT_TRUE(fs::is_empty(dir.path()));
}

}  // namespace
}  // namespace skyear
