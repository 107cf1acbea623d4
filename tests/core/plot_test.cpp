// Tests for core/plot: a PNG appears whole (valid signature) or not at all.
#include "core/plot.h"

#include <gtest/gtest.h>

#include <fstream>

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

}  // namespace
}  // namespace skyear
