// PNG plots for results a person would rather look at (loss curves, accuracy vs masking
// ratio, flyover figures), drawn by gnuplot's pngcairo terminal (Debian gnuplot-nox). gnuplot
// is started without a shell and reads its script (data inline) from standard input; the PNG
// is written to a temporary file and renamed into place only when it is complete.
#pragma once

#include <cmath>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace skyear {

struct PlotSeries {
  std::string name;
  std::vector<double> x, y;
  std::string style = "linespoints";  // any gnuplot `with` style
};

// A heat map (spectrogram, error map): rows x cols values, row-major, row 0 at the bottom;
// cell (r, c) is drawn at x = x0 + c * dx, y = y0 + r * dy.
struct PlotImage {
  int rows = 0, cols = 0;
  std::vector<double> values;
  double x0 = 0, dx = 1, y0 = 0, dy = 1;
};

struct PlotPanel {
  PlotPanel(std::string title_ = "", std::string xlabel_ = "", std::string ylabel_ = "", bool log_y_ = false,
            std::vector<PlotSeries> series_ = {})
      : title(std::move(title_)), xlabel(std::move(xlabel_)), ylabel(std::move(ylabel_)), log_y(log_y_),
        series(std::move(series_)) {}
  std::string title, xlabel, ylabel;
  bool log_y = false;
  std::vector<PlotSeries> series;
  PlotImage image;  // drawn instead of the series when it has values
  double y_min = NAN, y_max = NAN;  // y range; NAN: autoscale
  int span = 1;     // grid columns this panel spans
};

struct Figure {
  std::string title;
  int width = 900, height = 600;  // pixels
  int columns = 1;                // panels fill a grid of this many columns, row by row
  std::vector<PlotPanel> panels;
};

// True when gnuplot is on the PATH.
bool PlottingAvailable();

// Writes `figure` as a PNG. Throws OutputError if gnuplot is missing, fails, or leaves an
// incomplete PNG (full disk); the target is then untouched.
void WritePlotPng(const std::filesystem::path& png, const Figure& figure);

// WritePlotPng for figures that are a view of results already written: a failure is logged as
// a warning naming the file and the reason, and false is returned so the caller can say the
// plot is missing.
bool WritePlotOrWarn(const std::filesystem::path& png, const Figure& figure);

}  // namespace skyear
