// Tests for core/plot: a PNG appears whole (valid signature) or not at all, and no file name
// or title reaches a shell or gnuplot's command substitution.
#include "core/plot.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <fstream>

#include "core/error.h"
#include "tests/test_util.h"

namespace skyear {
namespace {
namespace fs = std::filesystem;

TEST(PlotTest, WritesAPngWithTwoPanels) {
  if (!PlottingAvailable()) GTEST_SKIP() << "gnuplot not installed";
  test::TempDir dir;
  Figure f;
  f.title = "loss";
  f.panels.push_back({"train", "epoch", "loss", true, {{"train", {1, 2, 3}, {1.0, 0.5, 0.25}}, {"val", {1, 2, 3}, {1.1, 0.6, 0.3}}}});
  f.panels.push_back({"lr", "epoch", "lr", false, {{"lr", {1, 2, 3}, {1e-4, 2e-4, 1e-4}, "lines"}}});
  WritePlotPng(dir / "a.png", f);
  std::ifstream in(dir / "a.png", std::ios::binary);
  char sig[8] = {};
  in.read(sig, 8);
  EXPECT_EQ(std::string(sig + 1, 3), "PNG");
  EXPECT_GT(fs::file_size(dir / "a.png"), 2000u);
  size_t entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir.path())) ++entries;
  EXPECT_EQ(entries, 1u) << "no temporary files left behind";
}

bool IsCompletePng(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return bytes.size() > 20 && bytes.compare(1, 3, "PNG") == 0 && bytes.compare(bytes.size() - 8, 4, "IEND") == 0;
}

// Every payload here ran a command under the old `std::system("gnuplot \"...\"")` with
// double-quoted gnuplot strings: `$(...)` and backticks in the shell line, backticks inside the
// script. Each would create a marker file; none may appear, and the PNG must land under its
// hostile name.
TEST(PlotTest, FileNamesAndTitlesNeverRunCommands) {
  if (!PlottingAvailable()) GTEST_SKIP() << "gnuplot not installed";
  test::TempDir dir;
  const fs::path cwd = fs::current_path();
  fs::current_path(dir.path());  // relative `touch` payloads would land here
  const fs::path folder = dir / "run $(touch m1) `touch m2` \"q\" 'a' x;touch m3\nnewline";
  const fs::path png = folder / "plot $(touch m4).png";
  Figure f;
  f.title = "title `touch " + (dir / "m5").string() + "` $(touch m6) 'q' \"d\" @x {y}";
  f.panels.push_back({"panel `touch m7`", "x\n`touch m8`", "y 'single' \"double\"", false,
                      {{"series `touch m9` '", {1, 2, 3}, {1, 4, 9}}}});
  f.panels.push_back({"second", "x", "y", false, {{"s", {1, 2}, {2, 1}, "lines"}}});
  EXPECT_NO_THROW(WritePlotPng(png, f));
  fs::current_path(cwd);
  EXPECT_TRUE(IsCompletePng(png));
  for (int i = 1; i <= 9; ++i) {
    const std::string marker = "m" + std::to_string(i);
    EXPECT_FALSE(fs::exists(dir / marker)) << marker << ": a payload ran";
    EXPECT_FALSE(fs::exists(folder / marker)) << marker << ": a payload ran";
  }
}

TEST(PlotTest, AHeatMapIsDrawnFromInlineData) {
  if (!PlottingAvailable()) GTEST_SKIP() << "gnuplot not installed";
  test::TempDir dir;
  Figure f;
  PlotPanel p{"map", "t", "f", false, {}};
  p.image = {2, 3, {0, 1, 2, 3, 4, 5}, 0, 1, 0, 1};
  f.panels.push_back(p);
  WritePlotPng(dir / "map.png", f);
  EXPECT_TRUE(IsCompletePng(dir / "map.png"));
}

// gnuplot failing (a style it rejects) leaves no file under the final name; WritePlotOrWarn
// turns the same failure into `false` for callers whose results stand without the figure.
TEST(PlotTest, AFailedPlotLeavesNothingAndWritePlotOrWarnSaysSo) {
  if (!PlottingAvailable()) GTEST_SKIP() << "gnuplot not installed";
  test::TempDir dir;
  Figure f;
  f.panels.push_back({"bad", "x", "y", false, {{"s", {1, 2}, {1, 2}, "nosuchstyle"}}});
  EXPECT_THROW(WritePlotPng(dir / "bad.png", f), OutputError);
  EXPECT_FALSE(WritePlotOrWarn(dir / "bad.png", f));
  EXPECT_TRUE(fs::is_empty(dir.path())) << "no PNG and no temporary file";
}

// A style is code, not data: anything that could end the plot command is refused.
TEST(PlotTest, AStyleThatCouldInjectIsRefused) {
  test::TempDir dir;
  Figure f;
  f.panels.push_back({"p", "x", "y", false, {{"s", {1}, {1}, "lines; system('touch m')"}}});
  EXPECT_THROW(WritePlotPng(dir / "s.png", f), OutputError);
  EXPECT_FALSE(fs::exists(dir / "s.png"));
}

}  // namespace
}  // namespace skyear
