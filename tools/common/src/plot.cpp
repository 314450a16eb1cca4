#include "craned/tools/plot.hpp"

#include <algorithm>
#include <cstdio>
#include <sstream>
#include <stdexcept>

namespace craned::plotting {
namespace {

std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '\n') {
      out += "\\n";  // gnuplot's newline in a double-quoted string
      continue;
    }
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

std::string number(double v) {
  if (!std::isfinite(v)) return "NaN";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

}  // namespace

std::string gnuplot_script(const Figure& f, const std::string& png) {
  if (f.panels.empty()) throw std::runtime_error(png + ": a figure without panels");
  const int n = static_cast<int>(f.panels.size());
  const int height = f.height_px > 0 ? f.height_px : 120 + 260 * n;
  std::ostringstream gp;
  gp << "set terminal pngcairo size " << f.width_px << "," << height << " font \",10\"\n"
     << "set output " << quoted(png) << "\n"
     << "set datafile missing \"NaN\"\nset grid\n";
  // The data, one datablock per curve.
  for (int p = 0; p < n; ++p) {
    const Panel& panel = f.panels[static_cast<std::size_t>(p)];
    for (std::size_t c = 0; c < panel.curves.size(); ++c) {
      const Curve& curve = panel.curves[c];
      gp << "$d" << p << "_" << c << " << EOD\n";
      const std::size_t rows = std::min(curve.x.size(), curve.y.size());
      for (std::size_t i = 0; i < rows; ++i) {
        gp << number(curve.x[i]) << " " << number(curve.y[i]) << "\n";
      }
      gp << "EOD\n";
    }
  }
  // Fixed margins (the panels' x axes align whatever their labels), the
  // legends outside on the right, the y range padded by 8 % of the data.
  gp << "set lmargin 12\nset rmargin 50\n"
     << "set key outside right top Left reverse samplen 3\n"
     << "set offsets 0, 0, graph 0.08, graph 0.08\n";
  if (std::isfinite(f.marker_x)) {
    gp << "set arrow 1 from " << number(f.marker_x) << ", graph 0 to " << number(f.marker_x)
       << ", graph 1 nohead dt 2 lw 1.5 lc 'dark-gray' front\n";
  }
  gp << "set multiplot layout " << n << ",1 title " << quoted(f.title) << "\n";
  for (int p = 0; p < n; ++p) {
    const Panel& panel = f.panels[static_cast<std::size_t>(p)];
    gp << "set ylabel " << quoted(panel.ylabel) << "\n";
    gp << (p == n - 1 ? "set xlabel " + quoted(f.xlabel) : std::string("unset xlabel")) << "\n";
    std::vector<std::string> items;
    for (std::size_t c = 0; c < panel.curves.size(); ++c) {
      const Curve& curve = panel.curves[c];
      items.push_back("$d" + std::to_string(p) + "_" + std::to_string(c) + " using 1:2 with " +
                      curve.style + " title " + quoted(curve.title));
    }
    for (const HLine& h : panel.hlines) {
      items.push_back(number(h.y) + " with " + h.style +
                      (h.title.empty() ? " notitle" : " title " + quoted(h.title)));
    }
    // The marker's legend entry (the line itself is the arrow above).
    if (p == 0 && std::isfinite(f.marker_x)) {
      items.push_back("NaN with lines dt 2 lw 1.5 lc 'dark-gray' title " +
                      quoted(f.marker_title + " (" + number(f.marker_x) + ")"));
    }
    if (items.empty()) items.push_back("NaN notitle");
    gp << "plot ";
    for (std::size_t i = 0; i < items.size(); ++i) gp << (i ? ", \\\n     " : "") << items[i];
    gp << "\n";
  }
  gp << "unset multiplot\n";
  return gp.str();
}

void render_png(const Figure& f, const std::string& png) {
  const std::string script = gnuplot_script(f, png);
  FILE* gp = popen("gnuplot", "w");
  if (gp == nullptr) throw std::runtime_error(png + ": cannot run gnuplot (Debian: gnuplot-nox)");
  const bool written = std::fwrite(script.data(), 1, script.size(), gp) == script.size();
  const int status = pclose(gp);
  if (!written || status != 0) {
    throw std::runtime_error(png + ": gnuplot failed (status " + std::to_string(status) +
                             "; is gnuplot-nox installed, can the file be written?)");
  }
}

}  // namespace craned::plotting
