// The HTML report of `m4face check --report DIR`: one self-contained index.html that opens
// from disk with no network (inline CSS, inline SVG, a few lines of inline script that
// sort the tables; no external URL, font, stylesheet or script). Failures come first
// everywhere: in the summary, among the FAPs and in every table.
//
// The page has: the verdict and the counts, the notes, a summary table (one row per check
// group), every failure, one card per FAP (an SVG plot per plotted check id of expected
// against measured across the values driven, with the tolerance band and the failures
// marked, and the face at the FAP's two limits as small pictures that open the full one),
// then one table per group with every check.
//
// The library never renders: report_poses() says which pictures the page wants and the
// command draws them into the report folder under the file names given there.
#pragma once

#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "m4face/conformance/report.h"

namespace m4face::conformance {

struct HtmlSettings {
  std::string title;  // empty: "m4face check: <subject>"
  // Check ids plotted per FAP: x is the value driven (FAP units), y expected and measured
  // (the checks' unit), the band expected +- tolerance. One plot per FAP and id, made when
  // the FAP has checks of the id with a finite value and expected.
  std::vector<std::string> plot_ids = {"fap.motion"};
  std::string footer;  // a line at the bottom (e.g. the command line); may be empty
};

// A picture of the face that the report shows.
struct Pose {
  int fap = 0;            // 1..68: FAP `fap` alone at `value`; 0: the neutral face
  double value = 0;       // FAP units
  std::string file;       // the full picture, relative to the report folder
  std::string thumbnail;  // the small one shown in the page; clicking it opens `file`
};

// The pictures report_html() shows: the neutral face ("img/neutral.png"), then for every
// FAP 1..68 with a plotted check (settings.plot_ids) the face at the smallest and at the
// largest value driven, in FAP order ("img/fap19_min.png", "img/fap19_max.png" and the
// thumbnails "img/fap19_min_small.png", ...). A FAP driven at a single value gets one
// picture. The names depend only on the FAP number, so they are safe on any file system.
std::vector<Pose> report_poses(const Report& report, const HtmlSettings& settings = {});

// The whole index.html (UTF-8). `poses`: the pictures that exist (usually
// report_poses(), or fewer when some could not be drawn; a FAP without its pictures says
// so). All text from the report is escaped, and invalid UTF-8 in it is replaced by U+FFFD,
// so any report is safe to show. Numbers that are NaN show as a dash.
std::string report_html(const Report& report, std::span<const Pose> poses,
                        const HtmlSettings& settings = {});

// The pieces, for tests and for other pages.
// `text` with & < > " ' escaped and invalid UTF-8 sequences replaced by U+FFFD.
std::string html_escape(std::string_view text);
// One <svg> plot of `checks` (one FAP's checks of one id): x = value, y = expected and
// measured, tolerance band, failing points marked in red with a cross. Checks with a
// non-finite value or expected are left out; a non-finite measured value is drawn as a
// failure at the plot's edge. Empty when no check is left.
std::string svg_plot(std::span<const Check> checks, std::string_view title);

}  // namespace m4face::conformance
