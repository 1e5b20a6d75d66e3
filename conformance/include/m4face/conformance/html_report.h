// The HTML report of `m4face check --report DIR`: one self-contained index.html that opens
// from disk with no network (inline CSS, inline SVG, a few lines of inline script that
// sort the tables; no external URL, font, stylesheet or script). Failures come first
// everywhere: in the summary, among the FAPs, the pictures and in every table.
//
// The page has: the verdict and the counts, the notes, a summary table (one row per check
// group), every failure, one card per FAP (an SVG plot of expected against measured
// across the values driven, with the tolerance band and the failures marked; the fold
// counts with and without the fold guard; the face at the FAP's two limits as small
// pictures that open the full one), the visemes and expressions, then one table per group
// with every check.
//
// The library never renders: the caller lists the pictures (assign_picture_files names
// their files) and draws them into the report folder.
#pragma once

#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "m4face/conformance/report.h"

namespace m4face::conformance {

struct HtmlSettings {
  std::string title;  // empty: "m4face check: <subject>"
  // Check ids whose checks give the plots when report_html() is given none (x the value
  // driven, y expected and measured), and whose tolerance fills a plot point without one.
  std::vector<std::string> plot_ids = {"fap.motion"};
  std::string footer;  // a line at the bottom (settings, command line); may be empty
};

// One value of one FAP's plot.
struct PlotPoint {
  double value = 0;          // FAP units
  double expected = kNone;   // the plot's unit
  double measured = kNone;   // NaN when the face gave none (drawn as a failure)
  double tolerance = kNone;  // allowed |measured - expected|; NaN: from the report's check
  bool pass = true;
  int folds = -1;            // folded skin triangles with the fold guard (-1: not counted)
  int folds_unguarded = -1;  // the same without it
};

// One FAP's plot (conformance/face.h's FapCurve, in the report's terms).
struct FapPlot {
  int fap = 0;             // 1..68
  std::string unit;        // "mm", "rad", ...
  bool applicable = true;  // false: listed as not applicable, with `reason`
  std::string reason;
  bool pass = true;
  std::vector<PlotPoint> points;  // any order
};

// A picture of the face.
struct Picture {
  std::string kind;       // "neutral", "fap", "viseme" or "expression"
  std::string label;      // its caption, e.g. "FAP 3 open_jaw = 1080"
  int fap = 0;            // kind "fap": the FAP
  int number = 0;         // kind "viseme" (0..14) or "expression" (1..6)
  double value = 0;       // kind "fap": the value (FAP units)
  bool pass = true;       // its checks passed
  std::string file;       // the full picture, relative to the report folder
  std::string thumbnail;  // the small one shown in the page; clicking it opens `file`
};

// Names every picture's files from its kind and numbers alone, so that they are safe on
// any file system: "img/neutral.png", "img/fap19_min.png" / "img/fap19_max.png" (the
// smaller and larger value of that FAP's pictures; "img/fap19_1.png", ... when it has
// more than two), "img/viseme1.png", "img/expression6.png"; thumbnails add "_small".
// A name already taken gets a "_2", "_3" suffix.
void assign_picture_files(std::vector<Picture>& pictures);

// The whole index.html (UTF-8). `plots`: one per FAP checked (empty: made from the
// report's checks of settings.plot_ids). `pictures`: those that exist (a FAP with plot
// points but no picture says so). All text from the report is escaped, and invalid UTF-8
// in it is replaced by U+FFFD, so any report is safe to show. NaN numbers show as a dash.
std::string report_html(const Report& report, std::span<const FapPlot> plots,
                        std::span<const Picture> pictures, const HtmlSettings& settings = {});

// The plots report_html() makes from the checks when it is given none: per FAP 1..68, the
// applicable checks of settings.plot_ids with a finite value and expected, in FAP order.
std::vector<FapPlot> plots_from_checks(const Report& report, const HtmlSettings& settings = {});

// The pieces, for tests and for other pages.
// `text` with & < > " ' escaped; invalid UTF-8 and control characters other than tab and
// line breaks replaced by U+FFFD.
std::string html_escape(std::string_view text);
// One <svg> plot: x = value, y = expected and measured, the tolerance band where every
// point has a tolerance, failing points in red with a cross, a non-finite measured value
// as a failure at the top edge, a wild one as a triangle at the edge (the scale follows
// the expected values). Points with a non-finite value or expected are left out. Empty
// when none is left.
std::string svg_plot(const FapPlot& plot, std::string_view title);

}  // namespace m4face::conformance
