// The one plotting module of the tools (crane-scenario --plot, crane-learn
// --plot, crane-plot for tools/demo's craned log): figures of stacked panels
// drawn by gnuplot (Debian's gnuplot-nox, pngcairo), with
//   - a brake marker: a dashed vertical line at the braking decision on
//     every panel, named in the first panel's legend;
//   - horizontal references (a target, the swing limit) in their own
//     colour, with the y range padded so that no line sits on the frame;
//   - every legend outside the plotting area, right of it, so that it never
//     covers a curve; the margins are fixed, so the panels' time axes align.
// The data go to gnuplot inline (datablocks); nothing is left on disk but
// the PNG. Not real time.
#pragma once

#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace craned::plotting {

/// One curve: y against x. NaN values are gaps. `style` is gnuplot's
/// "with ..." part, e.g. "lines lw 2 lc 'red'", "points pt 7 ps 0.6".
struct Curve {
  std::string title;
  std::vector<double> x, y;
  std::string style = "lines lw 2";
};

/// A horizontal reference line (a target, a limit).
struct HLine {
  double y = 0.0;
  std::string title;  ///< "" : no legend entry
  std::string style = "lines dt 2 lw 1.5 lc 'red'";
};

struct Panel {
  std::string ylabel;
  std::vector<Curve> curves;
  std::vector<HLine> hlines;
};

struct Figure {
  std::string title;
  std::string xlabel = "t (s)";
  std::vector<Panel> panels;
  /// The braking decision (x of the marker); NaN: none.
  double marker_x = std::numeric_limits<double>::quiet_NaN();
  std::string marker_title = "brake decision";
  int width_px = 1100;
  int height_px = 0;  ///< 0: 260 per panel
};

/// The gnuplot script that draws `f` into `png` (exposed for tests).
std::string gnuplot_script(const Figure& f, const std::string& png);

/// Draws `f` into `png` with gnuplot. Throws std::runtime_error naming the
/// file when the figure is empty or gnuplot fails (missing, bad output path).
void render_png(const Figure& f, const std::string& png);

}  // namespace craned::plotting
