// The tools' one plotting module (craned/tools/plot.hpp): the brake marker
// on every panel and in the legend, references drawn with their titles, the
// legends outside the plotting area, NaN as gaps, and a real PNG from
// gnuplot; a bad output path is an error naming the file.
#include "craned/tools/plot.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

namespace craned::plotting {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

Figure two_panels(double marker) {
  Figure f;
  f.title = "a \"quoted\" title\nsecond line";
  f.marker_x = marker;
  f.panels.push_back(Panel{"position (m)",
                           {Curve{"trolley x", {0.0, 1.0, 2.0}, {0.0, std::nan(""), 1.0}}},
                           {HLine{1.8, "target", "lines dt 3 lc 'dark-green'"}}});
  f.panels.push_back(Panel{"swing (rad)",
                           {Curve{"theta", {0.0, 1.0}, {0.01, -0.01}}},
                           {HLine{0.02, "swing limit"}, HLine{-0.02, ""}}});
  return f;
}

TEST(Plot, TheScriptMarksTheBrakeDecisionAndKeepsLegendsOutside) {
  const std::string gp = gnuplot_script(two_panels(3.3), "/tmp/x.png");
  EXPECT_THAT(gp, HasSubstr("set arrow 1 from 3.3, graph 0 to 3.3, graph 1 nohead"));
  EXPECT_THAT(gp, HasSubstr("title \"brake decision (3.3)\""));
  EXPECT_THAT(gp, HasSubstr("set key outside right top"));
  EXPECT_THAT(gp, HasSubstr("set offsets 0, 0, graph 0.08, graph 0.08"));  // no line on the frame
  EXPECT_THAT(gp, HasSubstr("1.8 with lines dt 3 lc 'dark-green' title \"target\""));
  EXPECT_THAT(gp, HasSubstr("-0.02 with lines dt 2 lw 1.5 lc 'red' notitle"));
  EXPECT_THAT(gp, HasSubstr("1 NaN\n"));  // a gap, not a zero
  EXPECT_THAT(gp, HasSubstr("\"a \\\"quoted\\\" title\\nsecond line\""));
  EXPECT_THAT(gp, HasSubstr("set multiplot layout 2,1"));
  // Without a braking decision: no marker at all.
  EXPECT_THAT(gnuplot_script(two_panels(std::nan("")), "/tmp/x.png"), Not(HasSubstr("arrow")));
  EXPECT_THROW(gnuplot_script(Figure{}, "/tmp/x.png"), std::runtime_error);
}

TEST(Plot, GnuplotWritesAPngAndABadPathIsAnError) {
  const std::string png = ::testing::TempDir() + "craned-plot-test.png";
  std::remove(png.c_str());
  render_png(two_panels(0.5), png);
  std::ifstream in(png, std::ios::binary);
  char magic[8] = {};
  in.read(magic, 8);
  EXPECT_EQ(std::string(magic + 1, 3), "PNG");
  std::remove(png.c_str());
  try {
    render_png(two_panels(0.5), "/nonexistent-dir/x.png");
    FAIL() << "no error for a path that cannot be written";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("/nonexistent-dir/x.png"));
  }
}

}  // namespace
}  // namespace craned::plotting
