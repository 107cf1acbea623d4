// PNG plots for results a person would rather look at (loss curves, accuracy vs masking
// ratio, flyover figures), drawn by gnuplot's pngcairo terminal (Debian gnuplot-nox). The
// data and script are written to a temporary folder; the PNG is renamed into place when
// complete.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace skyear {

struct PlotSeries {
  std::string name;
  std::vector<double> x, y;
  std::string style = "linespoints";  // any gnuplot `with` style
};

struct PlotPanel {
  std::string title, xlabel, ylabel;
  bool log_y = false;
  std::vector<PlotSeries> series;
};

struct Figure {
  std::string title;
  int width = 900, height = 600;  // pixels
  std::vector<PlotPanel> panels;  // stacked vertically
};

// True when gnuplot is on the PATH.
bool PlottingAvailable();

// Writes `figure` as a PNG. Throws OutputError if gnuplot fails or is missing.
void WritePlotPng(const std::filesystem::path& png, const Figure& figure);

}  // namespace skyear
