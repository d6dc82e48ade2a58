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
  // A band: filled between y - low and y + high (translucent), instead of a line or markers.
  std::vector<double> low = {}, high = {};
  double opacity = 0.2;  // of a band's fill
};

// Cells coloured by a value over (x, y), centred on the nodes of a rectangular grid (x
// outer), with a colour box; drawn under the series.
struct PlotCells {
  std::vector<double> x, y, value;  // value: x.size() * y.size(), NaN: left blank
  std::string label;                // of the colour box
  bool empty() const { return value.empty(); }
};

struct Plot {
  std::string title, xlabel, ylabel;
  std::vector<PlotSeries> series;
  bool zero_line = false;  // a dashed y = 0 (residual plots)
  PlotCells cells = {};
};

// Markers of a series beyond this many are thinned to an even stride (with the extremes of y
// kept), so a log of hundreds of thousands of points renders in a figure of bounded size.
inline constexpr size_t kMaxPlottedPoints = 4000;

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
