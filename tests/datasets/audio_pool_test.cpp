// Tests for datasets/audio_pool: numbered slices of one recording joined in slice order into
// one pooled recording, levelled once (corpus.join_groups), on a tiny corpus written here; the
// behaviour without joining pinned against the draw algorithm as it was before; and, on the
// dev corpus, what joining does to recording counts and to recording switches in 12 s draws.
#include "datasets/audio_pool.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <map>
#include <set>

#include "audio/audio_file.h"
#include "audio/level.h"
#include "audio/resample.h"
#include "core/error.h"
#include "tests/test_util.h"

namespace skyear {
namespace {
namespace fs = std::filesystem;

constexpr int kRate = 16000;
constexpr double kFullScale = 120.0;

// A 440 Hz tone whose phase runs on across slices (sample `first` of the whole recording on),
// at `amplitude`, plus a small ramp so that no two samples of the recording are alike.
std::vector<float> ToneSlice(int64_t first, int64_t n, double amplitude, int rate = kRate) {
  std::vector<float> x(n);
  for (int64_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(first + i) / rate;
    x[i] = static_cast<float>(amplitude * std::sin(2 * M_PI * 440.0 * t) + 1e-6 * static_cast<double>(first + i));
  }
  return x;
}

CorpusEntry Entry(const fs::path& root, const std::string& file) {
  CorpusEntry e;
  e.file = file;
  e.path = root / file;
  e.role = Role::kUav;
  e.source = "test";
  return e;
}

// uav/rec_1, rec_2, rec_10 (one recording, a gap in its numbering, slices of different
// loudness) and uav/solo (a file of its own), listed out of order.
class AudioPoolTest : public ::testing::Test {
 protected:
  void SetUp() override {
    struct Slice {
      std::string name;
      double amplitude;
      int64_t n;
    };
    int64_t at = 0;
    for (const Slice& s : {Slice{"rec_1", 0.1, 4000}, Slice{"rec_2", 0.4, 5000}, Slice{"rec_10", 0.2, 5000}}) {
      const auto& [name, amplitude, n] = s;
      WriteAudio(dir_ / ("uav/" + name + ".wav"), AudioBuffer{kRate, 1, ToneSlice(at, n, amplitude)});
      at += n;
    }
    WriteAudio(dir_ / "uav/solo.wav", AudioBuffer{kRate, 1, ToneSlice(0, 6000, 0.05)});
    for (const std::string f : {"uav/rec_10.wav", "uav/rec_1.wav", "uav/solo.wav", "uav/rec_2.wav"})
      entries_.push_back(Entry(dir_.path(), f));
  }

  static std::vector<float> FileSamples(const CorpusEntry& e) { return ReadAudio(e.path).samples; }

  std::vector<float> JoinedSlices() const {
    std::vector<float> all;
    for (const std::string f : {"uav/rec_1.wav", "uav/rec_2.wav", "uav/rec_10.wav"}) {
      const auto x = FileSamples(Entry(dir_.path(), f));
      all.insert(all.end(), x.begin(), x.end());
    }
    return all;
  }

  test::TempDir dir_;
  std::vector<CorpusEntry> entries_;
  CorpusOptions options_;  // join_groups: true by default
};

TEST_F(AudioPoolTest, JoinsSlicesOfARecordingInNumericOrder) {
  ASSERT_TRUE(options_.join_groups) << "joining is the default";
  const AudioPool pool(entries_, kRate, options_, 2);
  ASSERT_EQ(pool.size(), 2u) << "one joined recording and the standalone file";
  EXPECT_EQ(pool.files(), 4u);
  const PooledRecording& rec = pool.recording(0);  // its first file (rec_10) comes first in the entries
  ASSERT_EQ(rec.members.size(), 3u);
  EXPECT_EQ(rec.members[0].file, "uav/rec_1.wav");
  EXPECT_EQ(rec.members[1].file, "uav/rec_2.wav");
  EXPECT_EQ(rec.members[2].file, "uav/rec_10.wav") << "numeric, not lexicographic order: 2 before 10";
  EXPECT_EQ(rec.entry.file, "uav/rec_1.wav");
  EXPECT_EQ(rec.entry.path, dir_ / "uav/rec_1.wav");
  EXPECT_EQ(rec.member_starts, (std::vector<int64_t>{0, 4000, 9000}));
  EXPECT_EQ(pool.recording(1).entry.file, "uav/solo.wav");
  EXPECT_EQ(pool.recording(1).members.size(), 1u);
  EXPECT_EQ(pool.total_samples(), 4000 + 5000 + 5000 + 6000);
}

TEST_F(AudioPoolTest, JoinedRecordingIsTheConcatenationOfItsSlicesLevelledAsAWhole) {
  const AudioPool pool(entries_, kRate, options_);
  const std::vector<float> expected = JoinedSlices();
  EXPECT_EQ(pool.recording(0).samples, expected) << "exact samples, equal rates";
  EXPECT_EQ(pool.recording(0).active_dbfs,
            ActiveLevelDbfs(expected.data(), expected.size(), kRate, options_.active_level));
  EXPECT_EQ(pool.recording(1).samples, FileSamples(entries_[2]));
}

TEST_F(AudioPoolTest, DrawAcrossASliceBoundaryHasOneGainAndNoCrossfade) {
  const AudioPool pool(entries_, kRate, options_);
  const PooledRecording& rec = pool.recording(0);
  const float gain = static_cast<float>(pool.GainOf(0, 75.0, kFullScale));
  const int64_t length = 3000;  // 0.19 s
  int across = 0;
  for (uint64_t seed = 0; seed < 400; ++seed) {
    Rng rng(seed);
    std::vector<SegmentPiece> pieces;
    const auto x = pool.DrawSegment(rng, length, 75.0, kFullScale, &pieces);
    ASSERT_FALSE(pieces.empty());
    const SegmentPiece& p = pieces[0];
    if (p.recording != 0 || p.length < length) continue;  // starts elsewhere or runs out
    if (rec.MemberAt(p.offset) == rec.MemberAt(p.offset + length - 1)) continue;
    ++across;
    ASSERT_EQ(pieces.size(), 1u);
    EXPECT_EQ(p.fade, 0);
    EXPECT_FLOAT_EQ(static_cast<float>(p.gain), gain);
    for (int64_t i = 0; i < length; ++i)
      ASSERT_EQ(x[i], gain * rec.samples[p.offset + i]) << "seed " << seed << " sample " << i;
  }
  EXPECT_GT(across, 10) << "draws that cross a slice boundary inside the joined recording";

  // Without joining the same boundary is a switch of recording: a crossfade or a new gain.
  CorpusOptions apart = options_;
  apart.join_groups = false;
  const AudioPool files(entries_, kRate, apart);
  std::set<double> gains;
  for (size_t i = 0; i < files.size(); ++i) gains.insert(files.GainOf(i, 75.0, kFullScale));
  EXPECT_EQ(gains.size(), 4u) << "slices of different loudness, each levelled on its own";
}

TEST_F(AudioPoolTest, ProvenanceListsEveryMemberFile) {
  const AudioPool pool(entries_, kRate, options_);
  std::set<std::string> files;
  for (size_t i = 0; i < pool.size(); ++i) {
    const PooledRecording& r = pool.recording(i);
    ASSERT_EQ(r.members.size(), r.member_starts.size());
    EXPECT_EQ(r.members.front().file, r.entry.file);
    for (size_t m = 0; m < r.members.size(); ++m) {
      files.insert(r.members[m].file);
      EXPECT_EQ(r.MemberAt(r.member_starts[m]), m);
      if (m > 0) {
        EXPECT_EQ(r.MemberAt(r.member_starts[m] - 1), m - 1);
      }
    }
  }
  std::set<std::string> listed;
  for (const auto& e : entries_) listed.insert(e.file);
  EXPECT_EQ(files, listed);
}

// DrawSegment as it was before recordings were joined (commit 80ebc31), over per-file samples
// and active levels: the reference join_groups=false must reproduce bit for bit.
std::vector<float> DrawSegmentBefore(const std::vector<std::vector<float>>& recs, const std::vector<double>& dbfs,
                                     int64_t crossfade, Rng& rng, int64_t length, double target, double full_scale) {
  std::vector<int64_t> cumulative;
  int64_t total = 0;
  for (const auto& r : recs) cumulative.push_back(total += static_cast<int64_t>(r.size()));
  auto draw_recording = [&](int64_t exclude) -> size_t {
    if (exclude < 0 || recs.size() < 2) return rng.Below(recs.size());
    const size_t pick = rng.Below(recs.size() - 1);
    return pick >= static_cast<size_t>(exclude) ? pick + 1 : pick;
  };
  std::vector<float> out(length, 0.0f);
  const int64_t global = static_cast<int64_t>(rng.Below(static_cast<uint64_t>(total)));
  size_t rec = std::upper_bound(cumulative.begin(), cumulative.end(), global) - cumulative.begin();
  int64_t offset = global - (rec == 0 ? 0 : cumulative[rec - 1]);
  int64_t pos = 0;
  while (pos < length) {
    const auto& r = recs[rec];
    const float gain = static_cast<float>(GainToLevel(dbfs[rec], target, full_scale));
    const int64_t n = static_cast<int64_t>(r.size());
    const int64_t avail = n - offset;
    const int64_t fade = (pos == 0 || avail <= 2 * crossfade) ? 0 : std::min(crossfade, pos);
    const int64_t begin = pos - fade;
    const int64_t take = std::min<int64_t>(avail, length - begin);
    for (int64_t i = 0; i < take; ++i) {
      const float v = gain * r[offset + i];
      if (i < fade) {
        const double a = (i + 0.5) / fade;
        out[begin + i] = static_cast<float>(out[begin + i] * std::cos(a * M_PI / 2) + v * std::sin(a * M_PI / 2));
      } else {
        out[begin + i] = v;
      }
    }
    pos = begin + take;
    if (pos < length) {
      rec = draw_recording(recs.size() > 1 ? static_cast<int64_t>(rec) : -1);
      offset = 0;
    }
  }
  return out;
}

TEST_F(AudioPoolTest, WithoutJoiningEveryFileIsARecordingAndDrawsAreAsBefore) {
  CorpusOptions o = options_;
  o.join_groups = false;
  const AudioPool pool(entries_, kRate, o, 3);
  ASSERT_EQ(pool.size(), entries_.size());
  std::vector<std::vector<float>> recs;
  std::vector<double> dbfs;
  for (size_t i = 0; i < entries_.size(); ++i) {
    const PooledRecording& r = pool.recording(i);
    EXPECT_EQ(r.entry.file, entries_[i].file) << "entry order";
    ASSERT_EQ(r.members.size(), 1u);
    EXPECT_EQ(r.members[0].file, entries_[i].file);
    recs.push_back(FileSamples(entries_[i]));
    dbfs.push_back(ActiveLevelDbfs(recs.back().data(), recs.back().size(), kRate, o.active_level));
    EXPECT_EQ(r.samples, recs.back());
    EXPECT_EQ(r.active_dbfs, dbfs.back()) << "levelled on its own";
  }
  const int64_t crossfade = std::lround(o.crossfade_seconds * kRate);
  for (uint64_t seed = 0; seed < 50; ++seed) {
    for (int64_t length : {int64_t{1000}, int64_t{12000}, int64_t{50000}}) {
      Rng a(seed), b(seed);
      ASSERT_EQ(pool.DrawSegment(a, length, 70.0, kFullScale),
                DrawSegmentBefore(recs, dbfs, crossfade, b, length, 70.0, kFullScale))
          << "seed " << seed << " length " << length;
      EXPECT_EQ(a.Next(), b.Next()) << "the same random numbers used";
    }
  }
}

TEST_F(AudioPoolTest, SameSeedSameDrawWhateverTheThreads) {
  const AudioPool one(entries_, kRate, options_, 1), four(entries_, kRate, options_, 4);
  for (uint64_t seed = 0; seed < 20; ++seed) {
    Rng a(seed), b(seed);
    EXPECT_EQ(one.DrawSegment(a, 30000, 60.0, kFullScale), four.DrawSegment(b, 30000, 60.0, kFullScale));
  }
  Rng a(1), b(2);
  EXPECT_NE(one.DrawSegment(a, 30000, 60.0, kFullScale), one.DrawSegment(b, 30000, 60.0, kFullScale));
}

TEST(AudioPoolJoinTest, SlicesAtOtherRatesAreResampledThenJoined) {
  test::TempDir dir;
  WriteAudio(dir / "uav/mix_1.wav", AudioBuffer{kRate, 1, ToneSlice(0, 4000, 0.1)});
  WriteAudio(dir / "uav/mix_2.wav", AudioBuffer{8000, 1, ToneSlice(2000, 2000, 0.1, 8000)});
  WriteAudio(dir / "uav/mix_3.wav", AudioBuffer{kRate, 2, std::vector<float>(2 * 3000, 0.25f)});
  std::vector<CorpusEntry> entries;
  for (const std::string f : {"uav/mix_1.wav", "uav/mix_2.wav", "uav/mix_3.wav"})
    entries.push_back(Entry(dir.path(), f));
  const AudioPool pool(entries, kRate, CorpusOptions{});
  ASSERT_EQ(pool.size(), 1u);
  std::vector<float> expected;
  for (const auto& e : entries) {
    const AudioBuffer a = ReadAudio(e.path);
    const auto x = Resample(DownmixToMono(a), 1, a.sample_rate, kRate);
    expected.insert(expected.end(), x.begin(), x.end());
  }
  EXPECT_EQ(pool.recording(0).samples, expected);
  EXPECT_EQ(pool.recording(0).member_starts, (std::vector<int64_t>{0, 4000, 8000}));
}

TEST(AudioPoolJoinTest, SilentSliceIsLeftOutAndTheRestJoined) {
  test::TempDir dir;
  WriteAudio(dir / "uav/s_1.wav", AudioBuffer{kRate, 1, ToneSlice(0, 4000, 0.1)});
  WriteAudio(dir / "uav/s_2.wav", AudioBuffer{kRate, 1, std::vector<float>(4000, 0.0f)});
  WriteAudio(dir / "uav/s_3.wav", AudioBuffer{kRate, 1, ToneSlice(8000, 4000, 0.1)});
  WriteAudio(dir / "uav/quiet_1.wav", AudioBuffer{kRate, 1, std::vector<float>(4000, 0.0f)});
  std::vector<CorpusEntry> entries;
  for (const std::string f : {"uav/s_1.wav", "uav/s_2.wav", "uav/s_3.wav", "uav/quiet_1.wav"})
    entries.push_back(Entry(dir.path(), f));
  const AudioPool pool(entries, kRate, CorpusOptions{});
  ASSERT_EQ(pool.size(), 1u) << "the all-silent recording is left out";
  ASSERT_EQ(pool.recording(0).members.size(), 2u);
  EXPECT_EQ(pool.recording(0).members[1].file, "uav/s_3.wav");
  EXPECT_EQ(pool.total_samples(), 8000);
}

// On the dev corpus: recordings before and after joining, and how often a 12 s draw changes
// recording (what docs/data_pipeline.md quotes).
TEST(AudioPoolDevTest, JoinedGroupsMakeFewerLongerRecordingsAndFewerSwitches) {
  const fs::path dev = test::DevDataDir();
  if (dev.empty()) GTEST_SKIP() << "../shared/data/dev not present";
  const Corpus corpus = LoadManifest(dev / "manifest.csv");
  const std::map<std::string, std::vector<CorpusEntry>> sets = {
      {"bebop UAV", corpus.OfRole(Role::kUav)},
      {"desert wind", corpus.ForScenario("desert").OfRole(Role::kAmbience)},
      {"forest ambience", corpus.ForScenario("forest").OfRole(Role::kAmbience)}};
  const int64_t length = 12 * kRate;
  const int draws = 500;
  for (const auto& [name, entries] : sets) {
    double switches[2] = {0, 0}, unswitched[2] = {0, 0};
    size_t sizes[2] = {0, 0};
    double mean_s[2] = {0, 0};
    for (int joined = 0; joined < 2; ++joined) {
      CorpusOptions o;
      o.join_groups = joined == 1;
      const AudioPool pool(entries, kRate, o);
      sizes[joined] = pool.size();
      mean_s[joined] = pool.total_seconds() / pool.size();
      for (int d = 0; d < draws; ++d) {
        Rng rng(DeriveSeed(7, {static_cast<uint64_t>(d)}));
        std::vector<SegmentPiece> pieces;
        pool.DrawSegment(rng, length, 60.0, kFullScale, &pieces);
        switches[joined] += static_cast<double>(pieces.size() - 1);
        unswitched[joined] += pieces.size() == 1 ? 1 : 0;
      }
      // Silent files (ESC-50's zero padding fills some last slices) are left out either way.
      if (joined) {
        EXPECT_EQ(pool.files(), sizes[0]) << "every file of the pool without joining";
        EXPECT_LE(pool.size(), GroupByRecording(entries, o.split.group_regex).size());
      }
    }
    std::cout << name << ": " << entries.size() << " files; recordings " << sizes[0] << " -> " << sizes[1]
              << ", mean length " << mean_s[0] << " s -> " << mean_s[1] << " s; switches per 12 s draw "
              << switches[0] / draws << " -> " << switches[1] / draws << ", draws without a switch "
              << unswitched[0] / draws << " -> " << unswitched[1] / draws << "\n";
    EXPECT_GE(sizes[0], entries.size() - 3);
    EXPECT_LT(sizes[1], sizes[0]);
    EXPECT_LT(switches[1], switches[0] / 3);
  }
}

}  // namespace
}  // namespace skyear
