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

bool RenderPlot(const Plot& plot, const std::string& base, std::string* error) {
  const std::string tag = fmt::format(".tmp{}", static_cast<long>(getpid()));
  const std::string script_path = base + tag + ".gp";
  const std::string svg_tmp = base + tag + ".svg", png_tmp = base + tag + ".png";
  {
    std::ofstream gp(script_path);
    for (size_t s = 0; s < plot.series.size(); ++s) {
      gp << "$D" << s << " << EOD\n";
      const PlotSeries& series = plot.series[s];
      for (size_t i = 0; i < series.x.size() && i < series.y.size(); ++i) {
        if (std::isfinite(series.x[i]) && std::isfinite(series.y[i])) {
          gp << fmt::format("{:.9g} {:.9g}\n", series.x[i], series.y[i]);
        }
      }
      gp << "EOD\n";
    }
    gp << "set encoding utf8\nset termoption noenhanced\nset grid\nset key outside right top\n";
    gp << "set title " << Quoted(plot.title) << "\n";
    gp << "set xlabel " << Quoted(plot.xlabel) << "\nset ylabel " << Quoted(plot.ylabel) << "\n";
    std::string command = "plot ";
    for (size_t s = 0; s < plot.series.size(); ++s) {
      const PlotSeries& series = plot.series[s];
      command +=
          fmt::format("{}$D{} using 1:2 with {} title {}", s == 0 ? "" : ", ", s,
                      series.points ? "points pt 7 ps 0.5" : "lines lw 1.5", Quoted(series.label));
    }
    if (plot.zero_line) command += ", 0 with lines dt 2 lc rgb 'black' notitle";
    if (plot.series.empty()) command = "plot 0 notitle";
    gp << "set terminal svg size 900,520 dynamic font 'Sans,11' background rgb 'white' "
          "noenhanced\n";
    gp << "set output " << Quoted(svg_tmp) << "\n" << command << "\nunset output\n";
    gp << "set terminal pngcairo size 900,520 font 'Sans,10' noenhanced\n";
    gp << "set output " << Quoted(png_tmp) << "\n" << command << "\nunset output\n";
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

}  // namespace mvemcal
