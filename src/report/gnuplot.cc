#include "report/gnuplot.h"

#include <fmt/format.h>
#include <fcntl.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

namespace mvemcal {
namespace {

namespace fs = std::filesystem;

// gnuplot's single-quoted strings: a quote is doubled, and a control character (a newline
// would end the command, and the next line would run as one) becomes a space. Only titles
// and labels go through it: no path reaches the script (GnuplotBatch::Run).
std::string Quoted(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'') {
      out += "''";
    } else if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) {
      out += ' ';
    } else {
      out += c;
    }
  }
  return out + "'";
}

// Runs `gnuplot figures.gp` in dir, its output discarded, without a shell (no path is ever
// parsed as a command), and returns its exit status (-1 if it could not be started). The
// child is killed with its parent (PR_SET_PDEATHSIG): a killed run leaves no gnuplot
// behind. Between fork and exec only async-signal-safe calls.
int RunGnuplot(const std::string& dir) {
  const pid_t parent = ::getpid();
  const pid_t child = ::fork();
  if (child < 0) return -1;
  if (child == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) ::_exit(126);  // the parent died before the prctl
    const int null = ::open("/dev/null", O_WRONLY | O_CLOEXEC);  // dup2's copies stay open
    if (null >= 0) {
      ::dup2(null, STDOUT_FILENO);
      ::dup2(null, STDERR_FILENO);
    }
    if (::chdir(dir.c_str()) != 0) ::_exit(126);
    ::execlp("gnuplot", "gnuplot", "figures.gp", static_cast<char*>(nullptr));
    ::_exit(127);
  }
  int status = 0;
  while (::waitpid(child, &status, 0) < 0) {
    if (errno != EINTR) return -1;
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace

bool HaveGnuplot() { return std::system("gnuplot --version > /dev/null 2>&1") == 0; }

namespace {

// The finite points of a series; for long lines, only those a straight segment between the
// kept neighbours would miss by more than 0.1 % of the range (steady stretches of a time
// series collapse to their ends; the figure looks the same at a fraction of the size).
std::vector<size_t> Kept(const PlotSeries& series) {
  std::vector<size_t> finite;
  for (size_t i = 0; i < series.x.size() && i < series.y.size(); ++i) {
    if (std::isfinite(series.x[i]) && std::isfinite(series.y[i])) finite.push_back(i);
  }
  if (series.points || !series.low.empty()) {
    if (finite.size() <= kMaxPlottedPoints) return finite;
    // An even stride, and the extremes of y (the points a reader looks for first).
    const auto [lo, hi] = std::minmax_element(finite.begin(), finite.end(), [&](size_t a, size_t b) {
      return series.y[a] < series.y[b];
    });
    std::vector<size_t> kept;
    const double stride = static_cast<double>(finite.size()) / kMaxPlottedPoints;
    for (size_t k = 0; k < kMaxPlottedPoints; ++k) {
      kept.push_back(finite[static_cast<size_t>(static_cast<double>(k) * stride)]);
    }
    kept.push_back(*lo);
    kept.push_back(*hi);
    std::sort(kept.begin(), kept.end());
    kept.erase(std::unique(kept.begin(), kept.end()), kept.end());
    return kept;
  }
  if (finite.size() < 400) return finite;
  double lo = INFINITY, hi = -INFINITY;
  for (size_t i : finite) {
    lo = std::min(lo, series.y[i]);
    hi = std::max(hi, series.y[i]);
  }
  const double tol = 1e-3 * std::max(hi - lo, 1e-300);
  std::vector<size_t> kept = {finite.front()};
  for (size_t k = 1; k + 1 < finite.size(); ++k) {
    const size_t a = kept.back(), i = finite[k], b = finite[k + 1];
    const double t = (series.x[i] - series.x[a]) / (series.x[b] - series.x[a]);
    const double line = series.y[a] + t * (series.y[b] - series.y[a]);
    if (!(std::abs(series.y[i] - line) <= tol)) kept.push_back(i);
  }
  kept.push_back(finite.back());
  return kept;
}

// The data blocks and the plot command of one plot; blocks are numbered from `first`.
std::string PlotScript(const Plot& plot, size_t first, std::string* command) {
  std::string data;
  for (size_t s = 0; s < plot.series.size(); ++s) {
    data += fmt::format("$D{} << EOD\n", first + s);
    const PlotSeries& series = plot.series[s];
    const bool band = series.low.size() == series.y.size() && series.high.size() == series.y.size();
    for (size_t i : Kept(series)) {
      if (band) {
        if (!std::isfinite(series.low[i]) || !std::isfinite(series.high[i])) continue;
        data += fmt::format("{:.7g} {:.7g} {:.7g}\n", series.x[i], series.y[i] - series.low[i],
                            series.y[i] + series.high[i]);
      } else {
        data += fmt::format("{:.7g} {:.7g}\n", series.x[i], series.y[i]);
      }
    }
    data += "EOD\n";
  }
  std::string cells;
  if (!plot.cells.empty()) {
    const PlotCells& c = plot.cells;
    data += fmt::format("$C{} << EOD\n", first);
    auto half = [](const std::vector<double>& a, size_t i) {
      if (a.size() < 2) return 0.5;
      return 0.5 * (i + 1 < a.size() ? a[i + 1] - a[i] : a[i] - a[i - 1]);
    };
    for (size_t i = 0; i < c.x.size(); ++i) {
      for (size_t j = 0; j < c.y.size(); ++j) {
        const double v = c.value[i * c.y.size() + j];
        if (!std::isfinite(v)) continue;
        data += fmt::format("{:.7g} {:.7g} {:.7g} {:.7g} {:.7g}\n", c.x[i], c.y[j], half(c.x, i),
                            half(c.y, j), v);
      }
    }
    data += "EOD\n";
    cells = fmt::format(
        "$C{} using 1:2:3:4:5 with boxxyerror fs solid 1.0 noborder lc palette notitle", first);
  }
  *command = fmt::format("set title {}\nset xlabel {}\nset ylabel {}\n", Quoted(plot.title),
                         Quoted(plot.xlabel), Quoted(plot.ylabel));
  if (!plot.cells.empty()) {
    *command += fmt::format("set cblabel {}\nset palette rgb 33,13,10\n", Quoted(plot.cells.label));
  }
  *command += "plot " + cells;
  for (size_t s = 0; s < plot.series.size(); ++s) {
    const PlotSeries& series = plot.series[s];
    const bool band = !series.low.empty();
    std::string style = band ? fmt::format("filledcurves fs transparent solid {:.2g} noborder",
                                           series.opacity)
                             : series.points ? "points pt 7 ps 0.5" : "lines lw 1.5";
    if (series.dashed) style += " dt 2";
    if (series.color > 0) style += fmt::format(" lt {}", series.color);
    *command += fmt::format("{}$D{} using 1:2{} with {} title {}",
                            s == 0 && cells.empty() ? "" : ", ", first + s, band ? ":3" : "",
                            style, Quoted(series.label));
  }
  if (plot.zero_line) *command += ", 0 with lines dt 2 lc rgb 'black' notitle";
  if (plot.series.empty() && cells.empty()) *command += "0 notitle";
  *command += "\n";
  return data;
}

}  // namespace

void GnuplotBatch::Add(const Plot& plot, const std::string& base) {
  std::string command;
  std::string data = PlotScript(plot, blocks_, &command);
  blocks_ += plot.series.size();
  figures_.push_back({std::move(data), "set key outside right top\n", command, base, 900, 520});
}

void GnuplotBatch::AddPanels(const std::string& title, const std::vector<Plot>& panels, int columns,
                             const std::string& base) {
  std::string data, body;
  for (const Plot& p : panels) {
    std::string command;
    data += PlotScript(p, blocks_, &command);
    blocks_ += p.series.size();
    body += command;
  }
  const int rows = std::max(1, (static_cast<int>(panels.size()) + columns - 1) / columns);
  body = fmt::format("set multiplot layout {},{} title {}\n", rows, columns, Quoted(title)) + body +
         "unset multiplot\n";
  figures_.push_back(
      {std::move(data), "set key off\n", body, base, std::max(300 * columns, 900), 40 + 230 * rows});
}

bool GnuplotBatch::Run(std::string* error, std::vector<std::string>* written) {
  if (figures_.empty()) return true;
  // gnuplot renders in a private directory beside the first figure (mkdtemp), to names of
  // its own (f0.svg, ...), and the files are moved to their places after: no path of the
  // user's, whatever it holds, is ever written into the script.
  fs::path parent = fs::path(figures_.front().base).parent_path();
  if (parent.empty()) parent = ".";
  std::string pattern = (parent / ".gnuplot-XXXXXX").string();
  if (mkdtemp(pattern.data()) == nullptr) {
    *error = "cannot create a temporary directory in " + parent.string();
    return false;
  }
  const fs::path tmp = fs::absolute(pattern);  // never read as an option by cd
  std::error_code ec;
  struct Cleanup {
    const fs::path& dir;
    ~Cleanup() {
      std::error_code e;
      fs::remove_all(dir, e);
    }
  } cleanup{tmp};
  auto name = [&](size_t k, const char* ext) { return fmt::format("f{}{}", k, ext); };
  {
    std::ofstream gp(tmp / "figures.gp");
    for (const Figure& f : figures_) gp << f.data;
    gp << "set encoding utf8\n";
    for (size_t k = 0; k < figures_.size(); ++k) {
      const Figure& f = figures_[k];
      gp << "reset\nset grid\n" << f.setup;
      gp << fmt::format(
          "set terminal svg size {},{} dynamic font 'Sans,11' background rgb 'white' "
          "noenhanced\n",
          f.width, f.height);
      gp << "set output " << Quoted(name(k, ".svg")) << "\n" << f.body << "unset output\n";
      if (!png_) continue;
      gp << fmt::format("set terminal pngcairo size {},{} font 'Sans,10' noenhanced\n", f.width,
                        f.height);
      gp << "set output " << Quoted(name(k, ".png")) << "\n" << f.body << "unset output\n";
    }
  }
  bool ok = RunGnuplot(tmp.string()) == 0;
  for (size_t k = 0; k < figures_.size(); ++k) {
    ok = ok && fs::exists(tmp / name(k, ".svg")) && (!png_ || fs::exists(tmp / name(k, ".png")));
  }
  if (!ok) {
    *error =
        HaveGnuplot() ? "gnuplot failed on " + figures_.front().base : "gnuplot is not installed";
    return false;
  }
  for (size_t k = 0; k < figures_.size(); ++k) {
    for (const char* ext : {".svg", ".png"}) {
      if (!png_ && std::string(ext) == ".png") continue;
      const std::string to = figures_[k].base + ext;
      fs::rename(tmp / name(k, ext), to, ec);
      if (ec) {  // another file system: copy, then the temporary goes with the directory
        ec.clear();
        fs::copy_file(tmp / name(k, ext), to, fs::copy_options::overwrite_existing, ec);
      }
      if (ec) {
        *error = "cannot write " + to + ": " + ec.message();
        return false;
      }
      if (written != nullptr) written->push_back(to);
    }
  }
  figures_.clear();
  blocks_ = 0;
  return true;
}

bool RenderPlot(const Plot& plot, const std::string& base, std::string* error) {
  GnuplotBatch batch;
  batch.Add(plot, base);
  return batch.Run(error);
}

}  // namespace mvemcal
