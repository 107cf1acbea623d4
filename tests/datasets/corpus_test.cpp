// Tests for datasets/corpus: manifest parsing and errors, folder scans, scenario filter,
// the split by recording.
#include "datasets/corpus.h"

#include <gtest/gtest.h>

#include <set>

#include "audio/audio_file.h"
#include "core/error.h"
#include "core/files.h"
#include "datasets/data_config.h"
#include "tests/test_util.h"

namespace skyear {
namespace {
namespace fs = std::filesystem;

void Touch(const fs::path& p) {
  fs::create_directories(p.parent_path());
  WriteAudio(p, AudioBuffer{16000, 1, std::vector<float>(160, 0.1f)});
}

std::string ManifestErrorOf(const fs::path& p) {
  try {
    LoadManifest(p);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(CorpusTest, ParsesQuotedFieldsAndResolvesPaths) {
  test::TempDir dir;
  Touch(dir / "uav" / "a.wav");
  Touch(dir / "ambience" / "desert" / "w.wav");
  WriteTextFileAtomic(dir / "m.csv",
                      "file,role,scenario,source,licence\n"
                      "uav/a.wav,uav,,\"lab, bench 3\",\"CC BY 4.0, \"\"cite\"\"\"\n"
                      "ambience/desert/w.wav,ambience,desert,x,y\n");
  const Corpus c = LoadManifest(dir / "m.csv");
  ASSERT_EQ(c.entries.size(), 2u);
  EXPECT_EQ(c.entries[0].source, "lab, bench 3");
  EXPECT_EQ(c.entries[0].licence, "CC BY 4.0, \"cite\"");
  EXPECT_EQ(c.entries[0].path, dir / "uav" / "a.wav");
  EXPECT_EQ(c.entries[1].scenario, "desert");
}

// The same manifest written by a spreadsheet on another system (BOM, CRLF, a quoted line break,
// blank lines), read under a comma-decimal locale, gives the same corpus.
TEST(CorpusTest, SpreadsheetManifestUnderACommaLocaleReadsTheSame) {
  test::TempDir dir;
  Touch(dir / "uav" / "a 1.5.wav");
  Touch(dir / "ambience" / "desert" / "w.wav");
  WriteTextFileAtomic(dir / "m.csv",
                      "\xEF\xBB\xBF" "file,role,scenario,source,licence\r\n\r\n"
                      "\"uav/a 1.5.wav\",uav,,\"lab\r\nbench 3\",CC0\r\n"
                      "ambience/desert/w.wav,ambience,desert,x,y\r\n");
  test::ScopedCommaDecimalLocale locale;
  if (!locale.available()) GTEST_SKIP() << "no comma-decimal locale (install Debian's locales for localedef)";
  const Corpus c = LoadManifest(dir / "m.csv");
  ASSERT_EQ(c.entries.size(), 2u);
  EXPECT_EQ(c.entries[0].file, "uav/a 1.5.wav");
  EXPECT_EQ(c.entries[0].source, "lab\r\nbench 3");
  EXPECT_EQ(c.entries[0].licence, "CC0");
  EXPECT_EQ(c.entries[1].scenario, "desert");
  EXPECT_EQ(c.entries[1].licence, "y");
}

TEST(CorpusTest, RowPointingNowhereNamesLineAndFile) {
  test::TempDir dir;
  Touch(dir / "uav" / "a.wav");
  WriteTextFileAtomic(dir / "m.csv", "file,role,scenario,source,licence\nuav/a.wav,uav,,s,l\nuav/missing.wav,uav,,s,l\n");
  const std::string e = ManifestErrorOf(dir / "m.csv");
  EXPECT_NE(e.find("m.csv:3: file 'uav/missing.wav' does not exist"), std::string::npos) << e;
}

TEST(CorpusTest, BadHeaderRoleAndColumnCount) {
  test::TempDir dir;
  Touch(dir / "a.wav");
  WriteTextFileAtomic(dir / "h.csv", "path,role\na.wav,uav\n");
  EXPECT_NE(ManifestErrorOf(dir / "h.csv").find("expected 'file,role,scenario,source,licence'"), std::string::npos);
  WriteTextFileAtomic(dir / "r.csv", "file,role,scenario,source,licence\na.wav,drone,,s,l\n");
  EXPECT_NE(ManifestErrorOf(dir / "r.csv").find("r.csv:2: role 'drone', expected uav|ambience|victim"), std::string::npos);
  WriteTextFileAtomic(dir / "c.csv", "file,role,scenario,source,licence\na.wav,uav\n");
  EXPECT_NE(ManifestErrorOf(dir / "c.csv").find("c.csv:2: 2 fields, expected 5"), std::string::npos);
  WriteTextFileAtomic(dir / "s.csv", "file,role,scenario,source,licence\na.wav,ambience,,s,l\n");
  EXPECT_NE(ManifestErrorOf(dir / "s.csv").find("ambience row without a scenario"), std::string::npos);
}

TEST(CorpusTest, FolderScanAndScenarioFilter) {
  test::TempDir dir;
  Touch(dir / "uav" / "bebop" / "u1.wav");
  Touch(dir / "ambience" / "desert" / "wind" / "w1.flac");
  Touch(dir / "ambience" / "forest" / "f1.wav");
  Touch(dir / "victim" / "v1.wav");
  test::WriteBytes(dir / "uav" / "readme.txt", "not audio");
  const Corpus c = ScanCorpusFolder(dir.path());
  ASSERT_EQ(c.entries.size(), 4u);
  const Corpus desert = c.ForScenario("desert");
  EXPECT_EQ(desert.OfRole(Role::kAmbience).size(), 1u);
  EXPECT_EQ(desert.OfRole(Role::kAmbience)[0].scenario, "desert");
  EXPECT_EQ(desert.OfRole(Role::kUav).size(), 1u);
  EXPECT_EQ(desert.OfRole(Role::kVictim).size(), 1u);
  EXPECT_THROW(c.ForScenario("arctic"), InputError);
}

TEST(CorpusTest, RecordingGroupsJoinNumberedSlices) {
  const std::string re = SplitOptions{}.group_regex;
  auto group = [&](const std::string& file) {
    CorpusEntry e;
    e.file = file;
    return RecordingGroup(e, re);
  };
  EXPECT_EQ(group("ambience/desert/wind/1-137296-A-160.wav"), group("ambience/desert/wind/1-137296-A-164.wav"));
  EXPECT_NE(group("ambience/desert/wind/1-137296-A-160.wav"), group("ambience/desert/wind/1-29532-A-160.wav"));
  EXPECT_EQ(group("uav/bebop/B_S2_D1_067-bebop_000_.wav"), group("uav/bebop/B_S2_D1_067-bebop_013_.wav"));
  EXPECT_EQ(group("victim/take7.wav"), "victim/take7");
}

// A nested quantifier took 18 s of backtracking on one file name; such patterns are refused.
TEST(CorpusTest, GroupRegexWithNestedRepetitionIsRefused) {
  for (const char* bad : {"((a+)+)_x", "(.*)*_([0-9]+)", "((ab*){2,})", "(x(y+))+"}) {
    SplitOptions o;
    o.group_regex = bad;
    test::ExpectThrowNaming<ConfigError>([&] { o.Validate(); }, {"corpus.split.group_regex", "exponential time"});
  }
  for (const char* good : {"(.+)_[0-9]+$", "([a-z]+)(_[0-9]+)?", "(ab){2}", "([+*]+)_x", "(\\(+)"}) {
    SplitOptions o;
    o.group_regex = good;
    EXPECT_NO_THROW(o.Validate()) << good;
  }
  SplitOptions o;
  EXPECT_NO_THROW(o.Validate()) << "the default: " << o.group_regex;
}

TEST(CorpusTest, SplitIsByRecordingSeededAndStratified) {
  std::vector<CorpusEntry> entries;
  for (int rec = 0; rec < 30; ++rec)
    for (int slice = 0; slice < 4; ++slice)
      for (Role role : {Role::kUav, Role::kAmbience}) {
        CorpusEntry e;
        e.role = role;
        e.scenario = role == Role::kAmbience ? "desert" : "";
        e.file = std::string(RoleName(role)) + "/rec" + std::to_string(rec) + "-x-" + std::to_string(slice) + ".wav";
        entries.push_back(e);
      }
  SplitOptions o;
  o.validation_fraction = 0.2;
  const CorpusSplit a = SplitByRecording(entries, o);
  const CorpusSplit b = SplitByRecording(entries, o);
  ASSERT_EQ(a.validation.size(), b.validation.size());
  for (size_t i = 0; i < a.validation.size(); ++i) EXPECT_EQ(a.validation[i].file, b.validation[i].file);
  EXPECT_EQ(a.validation.size(), 2u * 6 * 4) << "ceil(0.2 x 30) = 6 recordings per role, 4 slices each";
  std::set<std::string> train_groups, val_groups;
  for (const auto& e : a.train) train_groups.insert(RecordingGroup(e, o.group_regex));
  for (const auto& e : a.validation) val_groups.insert(RecordingGroup(e, o.group_regex));
  for (const auto& g : val_groups) EXPECT_EQ(train_groups.count(g), 0u) << g << " on both sides";
  o.seed = 1;
  const CorpusSplit c = SplitByRecording(entries, o);
  std::set<std::string> val_c;
  for (const auto& e : c.validation) val_c.insert(e.file);
  std::set<std::string> val_a;
  for (const auto& e : a.validation) val_a.insert(e.file);
  EXPECT_NE(val_a, val_c) << "another seed gives another split";
}

TEST(CorpusTest, SliceOrderIsNumeric) {
  auto less = [](const std::string& a, const std::string& b) {
    CorpusEntry x, y;
    x.file = a;
    y.file = b;
    return SliceOrderLess(x, y);
  };
  EXPECT_TRUE(less("u/rec_2.wav", "u/rec_10.wav"));
  EXPECT_FALSE(less("u/rec_10.wav", "u/rec_2.wav"));
  EXPECT_TRUE(less("u/B_S2_D1_067-bebop_004_.wav", "u/B_S2_D1_068-bebop_000_.wav"));
  EXPECT_TRUE(less("w/1-137296-A-160.wav", "w/1-137296-A-164.wav"));
  EXPECT_TRUE(less("u/x_9.wav", "u/x_010.wav")) << "leading zeros: by value";
  EXPECT_FALSE(less("u/a_1.wav", "u/a_1.wav"));
}

TEST(CorpusTest, GroupByRecordingIsTheSplitsGrouping) {
  std::vector<CorpusEntry> entries;
  auto add = [&](const std::string& file, Role role, const std::string& scenario) {
    CorpusEntry e;
    e.file = file;
    e.role = role;
    e.scenario = scenario;
    entries.push_back(e);
  };
  add("uav/r_10.wav", Role::kUav, "");
  add("uav/solo.wav", Role::kUav, "");
  add("uav/r_2.wav", Role::kUav, "");
  add("uav/r_1.wav", Role::kUav, "");
  add("uav/other/r_1.wav", Role::kUav, "");        // another folder: another recording
  add("ambience/r_1.wav", Role::kAmbience, "desert");
  add("ambience/r_2.wav", Role::kAmbience, "forest");  // same name, other stratum
  const std::string re = SplitOptions{}.group_regex;
  const auto groups = GroupByRecording(entries, re);
  ASSERT_EQ(groups.size(), 5u);
  EXPECT_EQ(groups[0].name, "uav/r");
  EXPECT_EQ(groups[0].stratum, "uav/");
  EXPECT_EQ(groups[0].members, (std::vector<size_t>{3, 2, 0})) << "slice order r_1, r_2, r_10";
  EXPECT_EQ(groups[1].members, (std::vector<size_t>{1}));
  EXPECT_EQ(groups[2].members, (std::vector<size_t>{4}));
  EXPECT_EQ(groups[3].stratum, "ambience/desert");
  EXPECT_EQ(groups[4].stratum, "ambience/forest");
  for (const auto& g : groups)
    for (size_t i : g.members) EXPECT_EQ(RecordingGroup(entries[i], re), g.name);
}

TEST(CorpusTest, JoinGroupsOptionDefaultsOnAndReadsFromConfig) {
  EXPECT_TRUE(CorpusOptions{}.join_groups);
  const fs::path config = test::SourceDir() / "configs" / "default.yaml";
  EXPECT_TRUE(LoadConfig(config).data.corpus.join_groups);
  EXPECT_FALSE(LoadConfig(config, {"corpus.join_groups=false"}).data.corpus.join_groups);
  test::ExpectThrowNaming<ConfigError>([&] { LoadConfig(config, {"corpus.join_groups=sometimes"}); },
                                       {"corpus.join_groups", "true or false"});
}

TEST(CorpusTest, DevManifestLoadsWithEveryRole) {
  const fs::path dev = test::DevDataDir();
  // About the real recordings themselves (their manifest and how many there are of each
  // role), so the synthetic corpus cannot stand in; SynthCorpusTest covers that one.
  if (dev.empty())
    GTEST_SKIP() << "../shared/data/dev/manifest.csv not present: this test checks the development recordings' "
                    "manifest itself; the other tests fall back to the synthetic corpus";
  const Corpus c = LoadManifest(dev / "manifest.csv");
  EXPECT_GT(c.OfRole(Role::kUav).size(), 100u);
  EXPECT_GT(c.ForScenario("desert").OfRole(Role::kAmbience).size(), 10u);
  EXPECT_GT(c.ForScenario("forest").OfRole(Role::kAmbience).size(), 10u);
  EXPECT_GT(c.OfRole(Role::kVictim).size(), 100u);
}

}  // namespace
}  // namespace skyear
