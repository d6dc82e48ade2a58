#pragma once
// Figures rendered by gnuplot (gnuplot-nox): one script with inline data blocks per figure,
// written to BASE.svg and BASE.png. Each output appears whole or not at all (rendered to a
// temporary name, then renamed).

#include <string>
#include <vector>

namespace mvemcal {

struct PlotSeries {
  std::string label;
  std::vector<double> x, y;
  bool points = false;  // markers (data) instead of a line
  bool dashed = false;
  int color = 0;  // 0: gnuplot's sequence; else linetype number (same number, same colour)
};

struct Plot {
  std::string title, xlabel, ylabel;
  std::vector<PlotSeries> series;
  bool zero_line = false;  // a dashed y = 0 (residual plots)
};

// Many figures rendered by one gnuplot process (a process costs ~60 ms to start here).
class GnuplotBatch {
 public:
  void Add(const Plot& plot, const std::string& base_path);
  // Small multiples: one panel per plot, `columns` across, in one figure.
  void AddPanels(const std::string& title, const std::vector<Plot>& panels, int columns,
                 const std::string& base_path);
  // Renders every figure to BASE.svg and BASE.png. False with the reason when gnuplot is
  // missing or fails; nothing is left behind then. `written` gets the paths on success.
  bool Run(std::string* error, std::vector<std::string>* written = nullptr);
  bool empty() const { return figures_.empty(); }
  // PNG next to every SVG (default); off for pages that inline the SVG only.
  void set_png(bool png) { png_ = png; }

 private:
  struct Figure {
    std::string data, setup, body, base;
    int width, height;
  };
  std::vector<Figure> figures_;
  size_t blocks_ = 0;
  bool png_ = true;
};

// One figure (a batch of one).
bool RenderPlot(const Plot& plot, const std::string& base_path, std::string* error);

// Whether a gnuplot executable is on the PATH.
bool HaveGnuplot();

}  // namespace mvemcal
