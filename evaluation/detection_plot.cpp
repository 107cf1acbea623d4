// The figure of `skyear detect --plot` (see detection_plot.h).
#include "evaluation/detection_plot.h"

#include <algorithm>
#include <cstdio>

#include "core/plot.h"

namespace skyear {
namespace {

PlotImage Image(const float* v, int rows, int cols, double x0, double dx, double y0, double dy) {
  PlotImage im;
  im.rows = rows;
  im.cols = cols;
  im.values.assign(v, v + static_cast<size_t>(rows) * cols);
  im.x0 = x0, im.dx = dx, im.y0 = y0, im.dy = dy;
  return im;
}

}  // namespace

void WriteDetectionPlot(const std::filesystem::path& png, const std::string& input, ExportedModel& model,
                        const std::vector<SentinelWindow>& windows, double threshold,
                        const std::vector<SentinelTrigger>& triggers, double seconds) {
  PlotSeries score{"D_re", {}, {}, "lines"}, trig{"trigger", {}, {}, "points pt 7 ps 1.5"};
  for (const auto& w : windows) score.x.push_back(w.end_s), score.y.push_back(w.d_re);
  for (const auto& t : triggers) trig.x.push_back(t.t_trig), trig.y.push_back(t.d_re);
  Figure fig;
  std::string name;  // file names keep their underscores in gnuplot's enhanced text
  for (char c : input) name += c == '_' ? std::string("\\_") : std::string(1, c);
  char th[32];
  std::snprintf(th, sizeof th, "%.4f", threshold);
  fig.title = name + " (" + model.metadata().scenario + " model, D_th " + th + ")";
  fig.columns = 3;
  PlotPanel timeline{"Sentinel scores at clip end", "time (s)", "D_re", false,
                     {score, {"D_th", {0, seconds}, {threshold, threshold}, "lines dashtype 2"}, trig}};
  timeline.span = 3;
  fig.panels.push_back(timeline);
  const auto& f = model.metadata().frontend;
  const int F = f.mel.n_mels, T = f.n_frames, P = model.metadata().patch_size;
  const double frame_s = static_cast<double>(f.stft.hop_length) / f.stft.sample_rate;
  const size_t shown = std::min<size_t>(triggers.size(), 3);
  for (size_t k = 0; k < shown; ++k) {
    const auto& t = triggers[k];
    const torch::Tensor x = torch::from_blob(const_cast<float*>(t.logmel.data()), {1, F, T}).clone();
    const torch::Tensor rec = model.Reconstruct(x).contiguous(), err = model.ErrorMap(x).contiguous();
    char title[96];
    std::snprintf(title, sizeof title, "trigger %zu at %.2f s: log-Mel (dB)", k + 1, t.t_trig);
    PlotPanel a{title, "time (s)", "mel bin", false, {}};
    a.image = Image(t.logmel.data(), F, T, t.clip_start_s, frame_s, 0, 1);
    PlotPanel b{"reconstruction (dB)", "time (s)", "mel bin", false, {}};
    b.image = Image(rec.data_ptr<float>(), F, T, t.clip_start_s, frame_s, 0, 1);
    std::snprintf(title, sizeof title, "per-patch error (D_re %.3f)", t.d_re);
    PlotPanel c{title, "time patch", "frequency patch", false, {}};
    c.image = Image(err.data_ptr<float>(), F / P, T / P, 0, 1, 0, 1);
    fig.panels.push_back(a);
    fig.panels.push_back(b);
    fig.panels.push_back(c);
  }
  fig.width = 1200;
  fig.height = 350 * static_cast<int>(1 + shown);
  WritePlotPng(png, fig);
}

}  // namespace skyear
