// gnuplot-backed PNG plots (see plot.h).
#include "core/plot.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "core/error.h"
#include "core/files.h"

namespace skyear {
namespace fs = std::filesystem;

namespace {
std::string Quote(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}
}  // namespace

bool PlottingAvailable() { return std::system("command -v gnuplot >/dev/null 2>&1") == 0; }

void WritePlotPng(const fs::path& png, const Figure& figure) {
  if (!PlottingAvailable()) throw OutputError(png.string() + ": gnuplot not found (install gnuplot-nox) to draw plots");
  AtomicFile out(png);
  const fs::path work = fs::path(out.temp_path().string() + ".d");
  EnsureDirectory(work);
  std::ostringstream gp;
  gp << "set terminal pngcairo size " << figure.width << "," << figure.height << " font 'Sans,10'\n"
     << "set output " << Quote(out.temp_path().string()) << "\n"
     << "set grid\nset key outside right top\n";
  // Grid placement: panels fill rows of `columns` cells, a panel taking `span` cells.
  const int columns = std::max(1, figure.columns);
  std::vector<std::pair<int, int>> cell;  // (row, column) of each panel
  int row = 0, col = 0;
  for (const auto& panel : figure.panels) {
    const int span = std::clamp(panel.span, 1, columns);
    if (col + span > columns) row += 1, col = 0;
    cell.emplace_back(row, col);
    col += span;
  }
  const int rows = figure.panels.empty() ? 1 : row + 1;
  const bool multi = figure.panels.size() > 1;
  const double top = multi ? 0.96 : 1.0;  // room for the figure title
  if (multi) gp << "set multiplot title " << Quote(figure.title) << "\n";
  for (size_t p = 0; p < figure.panels.size(); ++p) {
    const PlotPanel& panel = figure.panels[p];
    if (multi) {
      const double w = 1.0 / columns, h = top / rows;
      gp << "set origin " << cell[p].second * w << "," << top - (cell[p].first + 1) * h << "\nset size "
         << w * std::clamp(panel.span, 1, columns) << "," << h << "\n";
    }
    gp << "set title " << Quote(multi ? panel.title : (figure.title.empty() ? panel.title : figure.title))
       << "\nset xlabel " << Quote(panel.xlabel) << "\nset ylabel " << Quote(panel.ylabel) << "\n"
       << (panel.log_y ? "set logscale y\n" : "unset logscale y\n");
    if (std::isfinite(panel.y_min) && std::isfinite(panel.y_max))
      gp << "set yrange [" << panel.y_min << ":" << panel.y_max << "]\n";
    else
      gp << "set autoscale y\n";
    if (!panel.image.values.empty()) {
      const PlotImage& im = panel.image;
      const fs::path data = work / ("p" + std::to_string(p) + "_image.dat");
      std::ofstream d(data);
      for (int r = 0; r < im.rows; ++r) {
        for (int c = 0; c < im.cols; ++c) d << (c ? " " : "") << im.values[static_cast<size_t>(r) * im.cols + c];
        d << '\n';
      }
      gp << "set autoscale xfix\nset autoscale yfix\nunset grid\n"
         << "plot " << Quote(data.string()) << " matrix using (" << im.x0 << "+$1*" << im.dx << "):(" << im.y0 << "+$2*"
         << im.dy << "):3 with image notitle\nset grid\nset autoscale\n";
      continue;
    }
    std::string plot = "plot ";
    for (size_t s = 0; s < panel.series.size(); ++s) {
      const PlotSeries& series = panel.series[s];
      const fs::path data = work / ("p" + std::to_string(p) + "_s" + std::to_string(s) + ".dat");
      std::ofstream d(data);
      for (size_t i = 0; i < series.x.size() && i < series.y.size(); ++i) d << series.x[i] << ' ' << series.y[i] << '\n';
      plot += (s ? ", " : "") + Quote(data.string()) + " using 1:2 with " + series.style + " title " + Quote(series.name);
    }
    if (panel.series.empty()) plot += "NaN notitle";
    gp << plot << "\n";
  }
  if (figure.panels.size() > 1) gp << "unset multiplot\n";
  gp << "set output\n";
  const fs::path script = work / "plot.gp";
  std::ofstream(script) << gp.str();
  const std::string cmd = "gnuplot " + Quote(script.string()) + " > " + Quote((work / "gnuplot.log").string()) + " 2>&1";
  const int rc = std::system(cmd.c_str());
  std::string log;
  try {
    log = ReadTextFile(work / "gnuplot.log");
  } catch (const Error&) {
  }
  std::error_code ec;
  fs::remove_all(work, ec);
  if (rc != 0) throw OutputError(png.string() + ": gnuplot failed: " + log);
  out.Commit();
}

}  // namespace skyear
