#include "report/gnuplot.h"

#include <fmt/format.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

namespace mvemcal {
namespace {

namespace fs = std::filesystem;

// gnuplot's single-quoted strings: a quote is doubled.
std::string Quoted(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'')
      out += "''";
    else
      out += c;
  }
  return out + "'";
}

std::string ShellQuoted(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'')
      out += "'\\''";
    else
      out += c;
  }
  return out + "'";
}

}  // namespace

bool HaveGnuplot() { return std::system("gnuplot --version > /dev/null 2>&1") == 0; }

namespace {

// The data blocks and the plot command of one plot; blocks are numbered from `first`.
std::string PlotScript(const Plot& plot, size_t first, std::string* command) {
  std::string data;
  for (size_t s = 0; s < plot.series.size(); ++s) {
    data += fmt::format("$D{} << EOD\n", first + s);
    const PlotSeries& series = plot.series[s];
    for (size_t i = 0; i < series.x.size() && i < series.y.size(); ++i) {
      if (std::isfinite(series.x[i]) && std::isfinite(series.y[i])) {
        data += fmt::format("{:.9g} {:.9g}\n", series.x[i], series.y[i]);
      }
    }
    data += "EOD\n";
  }
  *command = fmt::format("set title {}\nset xlabel {}\nset ylabel {}\nplot ", Quoted(plot.title),
                         Quoted(plot.xlabel), Quoted(plot.ylabel));
  for (size_t s = 0; s < plot.series.size(); ++s) {
    const PlotSeries& series = plot.series[s];
    *command +=
        fmt::format("{}$D{} using 1:2 with {} title {}", s == 0 ? "" : ", ", first + s,
                    series.points ? "points pt 7 ps 0.5" : "lines lw 1.5", Quoted(series.label));
  }
  if (plot.zero_line) *command += ", 0 with lines dt 2 lc rgb 'black' notitle";
  if (plot.series.empty()) *command += "0 notitle";
  *command += "\n";
  return data;
}

// Runs a script that draws `body` once per terminal into BASE.svg and BASE.png.
bool Render(const std::string& data, const std::string& setup, const std::string& body, int width,
            int height, const std::string& base, std::string* error) {
  const std::string tag = fmt::format(".tmp{}", static_cast<long>(getpid()));
  const std::string script_path = base + tag + ".gp";
  const std::string svg_tmp = base + tag + ".svg", png_tmp = base + tag + ".png";
  {
    std::ofstream gp(script_path);
    gp << data << "set encoding utf8\nset grid\n" << setup;
    gp << fmt::format(
        "set terminal svg size {},{} dynamic font 'Sans,11' background rgb 'white' "
        "noenhanced\n",
        width, height);
    gp << "set output " << Quoted(svg_tmp) << "\n" << body << "unset output\n";
    gp << fmt::format("set terminal pngcairo size {},{} font 'Sans,10' noenhanced\n", width,
                      height);
    gp << "set output " << Quoted(png_tmp) << "\n" << body << "unset output\n";
  }
  const int status =
      std::system(fmt::format("gnuplot {} > /dev/null 2>&1", ShellQuoted(script_path)).c_str());
  std::error_code ec;
  fs::remove(script_path, ec);
  if (status != 0 || !fs::exists(svg_tmp) || !fs::exists(png_tmp)) {
    fs::remove(svg_tmp, ec);
    fs::remove(png_tmp, ec);
    *error = HaveGnuplot() ? "gnuplot failed on " + base : "gnuplot is not installed";
    return false;
  }
  fs::rename(svg_tmp, base + ".svg");
  fs::rename(png_tmp, base + ".png");
  return true;
}

}  // namespace

bool RenderPlot(const Plot& plot, const std::string& base, std::string* error) {
  std::string command;
  const std::string data = PlotScript(plot, 0, &command);
  return Render(data, "set key outside right top\n", command, 900, 520, base, error);
}

bool RenderPanels(const std::string& title, const std::vector<Plot>& panels, int columns,
                  const std::string& base, std::string* error) {
  std::string data, body;
  size_t block = 0;
  for (const Plot& p : panels) {
    std::string command;
    data += PlotScript(p, block, &command);
    block += p.series.size();
    body += command;
  }
  const int rows = std::max(1, (static_cast<int>(panels.size()) + columns - 1) / columns);
  body = fmt::format("set multiplot layout {},{} title {}\n", rows, columns, Quoted(title)) + body +
         "unset multiplot\n";
  return Render(data, "set key off\nset xlabel\nset ylabel\n", body, 300 * columns, 40 + 230 * rows,
                base, error);
}

}  // namespace mvemcal
