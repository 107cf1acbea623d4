// gnuplot-backed PNG plots (see plot.h). No shell and no file names reach gnuplot: the
// script (data inline as datablocks) is its standard input, the PNG its standard output, and
// the program is started by posix_spawnp with an argument vector. So a file, folder or title
// containing quotes, `$`, backticks or newlines can neither run a command nor break the script.
#include "core/plot.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <locale>
#include <sstream>

#include <spdlog/spdlog.h>

#include "core/error.h"
#include "core/files.h"

extern char** environ;

namespace skyear {
namespace fs = std::filesystem;

namespace {

// A gnuplot single-quoted string: the only escape is '' for ', and no substitution (backquote,
// macro) happens inside it. A line break would end the command, so control characters are
// shown as spaces.
std::string Quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'') out += "''";
    else if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) out += ' ';
    else out += c;
  }
  return out + "'";
}

// Plot styles come from code, not users; anything but plain words would be a bug.
std::string CheckedStyle(const std::string& style) {
  for (char c : style)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || (c != '\0' && std::strchr(" .-#'", c))))
      throw OutputError("plot style '" + style + "': expected gnuplot style words only");
  return style;
}

// A closed-on-exec anonymous file; the child gets it through dup2.
class MemFile {
 public:
  explicit MemFile(const char* name) : fd_(::memfd_create(name, MFD_CLOEXEC)) {
    if (fd_ < 0) throw OutputError(std::string("memfd_create: ") + std::strerror(errno));
  }
  ~MemFile() { ::close(fd_); }
  MemFile(const MemFile&) = delete;
  MemFile& operator=(const MemFile&) = delete;
  int fd() const { return fd_; }
  void WriteAll(const std::string& s) {
    size_t done = 0;
    while (done < s.size()) {
      const ssize_t n = ::write(fd_, s.data() + done, s.size() - done);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) throw OutputError(std::string("plot script: ") + std::strerror(errno));
      done += static_cast<size_t>(n);
    }
    ::lseek(fd_, 0, SEEK_SET);
  }
  std::string ReadAll() const {
    std::string out;
    char buf[4096];
    ::lseek(fd_, 0, SEEK_SET);
    for (;;) {
      const ssize_t n = ::read(fd_, buf, sizeof buf);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) break;
      out.append(buf, static_cast<size_t>(n));
    }
    return out;
  }

 private:
  int fd_;
};

// A complete PNG ends with the IEND chunk; gnuplot does not report a short write (full disk).
bool EndsLikeAPng(const fs::path& file) {
  static const unsigned char kIend[12] = {0, 0, 0, 0, 'I', 'E', 'N', 'D', 0xAE, 0x42, 0x60, 0x82};
  std::ifstream in(file, std::ios::binary | std::ios::ate);
  if (!in) return false;
  const std::streamoff size = in.tellg();
  if (size < 8 + 12) return false;
  char head[8], tail[12];
  in.seekg(0);
  in.read(head, 8);
  in.seekg(size - 12);
  in.read(tail, 12);
  return in && std::memcmp(head + 1, "PNG", 3) == 0 && std::memcmp(tail, kIend, 12) == 0;
}

void Datablock(std::ostream& gp, const std::string& name, const std::string& rows) {
  gp << name << " << EOD\n" << rows << "EOD\n";
}

std::string Script(const Figure& figure) {
  std::ostringstream gp;
  gp.imbue(std::locale::classic());  // '.' decimals whatever the user's locale
  gp.precision(9);
  // noenhanced: titles and file names are drawn as written (no '_' subscripts, no '@', '{').
  gp << "set terminal pngcairo noenhanced size " << figure.width << "," << figure.height << " font 'Sans,10'\n"
     << "set output\n"  // standard output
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
      std::ostringstream d;
      d.imbue(std::locale::classic());
      d.precision(7);
      for (int r = 0; r < im.rows; ++r) {
        for (int c = 0; c < im.cols; ++c) d << (c ? " " : "") << im.values[static_cast<size_t>(r) * im.cols + c];
        d << '\n';
      }
      const std::string name = "$p" + std::to_string(p) + "_image";
      Datablock(gp, name, d.str());
      gp << "set autoscale xfix\nset autoscale yfix\nunset grid\n"
         << "plot " << name << " matrix using (" << im.x0 << "+$1*" << im.dx << "):(" << im.y0 << "+$2*" << im.dy
         << "):3 with image notitle\nset grid\nset autoscale\n";
      continue;
    }
    std::string plot = "plot ";
    for (size_t s = 0; s < panel.series.size(); ++s) {
      const PlotSeries& series = panel.series[s];
      std::ostringstream d;
      d.imbue(std::locale::classic());
      d.precision(9);
      for (size_t i = 0; i < series.x.size() && i < series.y.size(); ++i) d << series.x[i] << ' ' << series.y[i] << '\n';
      const std::string name = "$p" + std::to_string(p) + "_s" + std::to_string(s);
      Datablock(gp, name, d.str());
      plot += (s ? ", " : "") + name + " using 1:2 with " + CheckedStyle(series.style) + " title " + Quote(series.name);
    }
    if (panel.series.empty()) plot += "NaN notitle";
    gp << plot << "\n";
  }
  if (multi) gp << "unset multiplot\n";
  gp << "set output\n";
  return gp.str();
}

}  // namespace

bool PlottingAvailable() {
  // The same PATH search posix_spawnp does, without a shell.
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path ? path : "/usr/bin:/bin");
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    const fs::path candidate = fs::path(dir.empty() ? "." : dir) / "gnuplot";
    if (::access(candidate.c_str(), X_OK) == 0) return true;
  }
  return false;
}

void WritePlotPng(const fs::path& png, const Figure& figure) {
  if (!PlottingAvailable()) throw OutputError(png.string() + ": gnuplot not found (install gnuplot-nox) to draw plots");
  const std::string script = Script(figure);
  AtomicFile out(png);
  const int png_fd = ::open(out.temp_path().c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (png_fd < 0) throw OutputError(png.string() + ": cannot create " + out.temp_path().string() + ": " + std::strerror(errno));
  MemFile in("skyear-plot-script"), log("skyear-plot-log");
  try {
    in.WriteAll(script);
  } catch (...) {
    ::close(png_fd);
    throw;
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, in.fd(), STDIN_FILENO);
  posix_spawn_file_actions_adddup2(&actions, png_fd, STDOUT_FILENO);
  posix_spawn_file_actions_adddup2(&actions, log.fd(), STDERR_FILENO);
  char arg0[] = "gnuplot";
  char* argv[] = {arg0, nullptr};
  pid_t pid = 0;
  const int spawn_rc = ::posix_spawnp(&pid, "gnuplot", &actions, nullptr, argv, environ);
  posix_spawn_file_actions_destroy(&actions);
  ::close(png_fd);
  if (spawn_rc != 0) throw OutputError(png.string() + ": cannot start gnuplot: " + std::strerror(spawn_rc));
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  const std::string messages = log.ReadAll();
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw OutputError(png.string() + ": gnuplot failed (" +
                      (WIFEXITED(status) ? "exit " + std::to_string(WEXITSTATUS(status))
                                         : "signal " + std::to_string(WIFSIGNALED(status) ? WTERMSIG(status) : 0)) +
                      "): " + messages);
  if (!EndsLikeAPng(out.temp_path()))
    throw OutputError(png.string() + ": gnuplot wrote an incomplete PNG (disk full or file size limit?)" +
                      (messages.empty() ? std::string() : ": " + messages));
  out.Commit();
}

bool WritePlotOrWarn(const fs::path& png, const Figure& figure) {
  try {
    WritePlotPng(png, figure);
    return true;
  } catch (const Error& e) {
    spdlog::warn("plot {} not written: {}", png.string(), e.what());
    return false;
  }
}

}  // namespace skyear
