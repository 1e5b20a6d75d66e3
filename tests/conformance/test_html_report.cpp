// The HTML report's text: escaping, one plot per FAP, failures first, and nothing that
// reaches outside the page.
#include "m4face/conformance/html_report.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <regex>
#include <string>
#include <vector>

namespace m4face::conformance {
namespace {

size_t count(const std::string& s, const std::string& what) {
  size_t n = 0;
  for (size_t p = s.find(what); p != std::string::npos; p = s.find(what, p + what.size())) ++n;
  return n;
}

size_t pos(const std::string& s, const std::string& what) {
  const size_t p = s.find(what);
  EXPECT_NE(p, std::string::npos) << "missing: " << what;
  return p;
}

Check motion(int fap, double value, double expected, double measured, bool pass) {
  Check c;
  c.id = "fap.motion";
  c.group = "FAP motion";
  c.item = "FAP " + std::to_string(fap);
  c.fap = fap;
  c.value = value;
  c.expected = expected;
  c.measured = measured;
  c.tolerance = std::max(0.02 * std::abs(expected), 0.05);
  c.unit = "mm";
  c.pass = pass;
  if (!pass) c.message = "moved the wrong way";
  return c;
}

// FAP 3 passes at 8 values, FAP 19 fails at one, FAP 44 is not applicable, plus a
// locality group that passes and a hostile item.
Report sample() {
  Report r;
  r.subject = "head <b>&amp;";
  r.kind = "face";
  r.notes = {"fold guard on", "note with \"quotes\""};
  for (double f : {-1.0, -0.5, -0.125, -1.0 / 64, 1.0 / 64, 0.125, 0.5, 1.0}) {
    const double v = 1080 * f;
    const double e = f < 0 ? 0 : v * 0.05;
    r.add(motion(3, v, e, e * 1.01, true));
  }
  for (double f : {-1.0, -0.5, -0.125, -1.0 / 64, 1.0 / 64, 0.125, 0.5, 1.0}) {
    const double v = 1080 * f;
    const double e = -v * 0.01;
    const bool bad = f == 0.5;
    r.add(motion(19, v, e, bad ? -e : e, !bad));
  }
  Check na;
  na.id = "fap.motion";
  na.group = "FAP motion";
  na.item = "FAP 44 raise_tongue_tip";
  na.fap = 44;
  na.applicable = false;
  na.message = "the face has no tongue";
  r.add(na);
  Check loc;
  loc.id = "fap.locality";
  loc.group = "FAP locality";
  loc.item = "FAP 3";
  loc.fap = 3;
  loc.value = 1080;
  loc.measured = 0.001;
  loc.tolerance = 0.5;
  r.add(loc);
  Check evil;
  evil.id = "fp.present";
  evil.group = "Feature points";
  evil.item = "<script>alert('x')</script> \xff\xfe bad bytes";
  evil.message = "a & b < c";
  r.add(evil);
  return r;
}

// The neutral face and the two limits of every plotted FAP, named.
std::vector<Picture> pictures(const Report& r) {
  std::vector<Picture> out;
  Picture n;
  n.kind = "neutral";
  out.push_back(n);
  for (const FapPlot& p : plots_from_checks(r)) {
    double lo = p.points.front().value, hi = lo;
    for (const PlotPoint& q : p.points) {
      lo = std::min(lo, q.value);
      hi = std::max(hi, q.value);
    }
    for (double v : {lo, hi}) {
      Picture f;
      f.kind = "fap";
      f.fap = p.fap;
      f.value = v;
      f.pass = p.pass;
      out.push_back(f);
    }
  }
  assign_picture_files(out);
  return out;
}

FapPlot plot_of(const std::vector<Check>& checks) {
  FapPlot p;
  p.fap = checks.empty() ? 5 : checks.front().fap;
  p.unit = "mm";
  for (const Check& c : checks)
    p.points.push_back({c.value, c.expected, c.measured, c.tolerance, c.pass, -1, -1});
  return p;
}

TEST(HtmlEscape, EscapesTheFiveSpecialCharacters) {
  EXPECT_EQ(html_escape("<a href='x'>&\"</a>"), "&lt;a href=&#39;x&#39;&gt;&amp;&quot;&lt;/a&gt;");
  EXPECT_EQ(html_escape("plain text 12.5 mm"), "plain text 12.5 mm");
}

TEST(HtmlEscape, KeepsValidUtf8AndReplacesInvalidSequences) {
  const std::string fffd = "\xEF\xBF\xBD";
  EXPECT_EQ(html_escape("caf\xC3\xA9 \xE2\x80\x93 \xF0\x9F\x98\x80"),
            "caf\xC3\xA9 \xE2\x80\x93 \xF0\x9F\x98\x80");
  EXPECT_EQ(html_escape("a\xFF"
                        "b"),
            "a" + fffd + "b");
  EXPECT_EQ(html_escape("\xC0\xAF"), fffd + fffd);                        // overlong '/'
  EXPECT_EQ(html_escape("\xED\xA0\x80"), fffd + fffd + fffd);             // a surrogate
  EXPECT_EQ(html_escape("x\xE2\x80"), "x" + fffd + fffd);                 // cut short at the end
  EXPECT_EQ(html_escape("\xF4\x90\x80\x80"), fffd + fffd + fffd + fffd);  // above U+10FFFF
  EXPECT_EQ(html_escape(std::string("a\0b\x1b", 4)), "a" + fffd + "b" + fffd);
  EXPECT_EQ(html_escape("tab\tnew\nline"), "tab\tnew\nline");
}

TEST(HtmlReport, EscapesEveryTextFromTheReport) {
  const Report r = sample();
  const std::string h = report_html(r, {}, pictures(r));
  EXPECT_EQ(h.find("<script>alert"), std::string::npos);
  EXPECT_NE(h.find("&lt;script&gt;alert(&#39;x&#39;)&lt;/script&gt;"), std::string::npos);
  EXPECT_EQ(h.find("\xff"), std::string::npos);
  EXPECT_NE(h.find("head &lt;b&gt;&amp;amp;"), std::string::npos);
  EXPECT_NE(h.find("a &amp; b &lt; c"), std::string::npos);
  EXPECT_NE(h.find("note with &quot;quotes&quot;"), std::string::npos);
  // The only script is the page's own, inline one.
  EXPECT_EQ(count(h, "<script"), 1u);
}

TEST(HtmlReport, IsSelfContained) {
  const Report r = sample();
  const std::string h = report_html(r, {}, pictures(r));
  for (const char* banned : {"http://", "https://", "ftp://", "//cdn", "<script src", "<link",
                             "@import", "url(", "<iframe", "<object", "<embed"})
    EXPECT_EQ(h.find(banned), std::string::npos) << banned;
  // Every src and href is a picture in the report folder or an anchor in the page.
  const std::regex attr(R"re((src|href)="([^"]*)")re");
  size_t n = 0;
  for (auto it = std::sregex_iterator(h.begin(), h.end(), attr); it != std::sregex_iterator();
       ++it, ++n) {
    const std::string v = (*it)[2];
    EXPECT_TRUE(v.rfind("img/", 0) == 0 || v.rfind("#", 0) == 0) << v;
    EXPECT_EQ(v.find(".."), std::string::npos) << v;
  }
  EXPECT_GT(n, 5u);
}

TEST(HtmlReport, HasOnePlotPerPlottedFapInItsCard) {
  const Report r = sample();
  const std::string h = report_html(r, {}, pictures(r));
  EXPECT_EQ(count(h, "<svg"), 2u);  // FAPs 3 and 19; 44 is not applicable
  EXPECT_EQ(count(h, "<svg"), count(h, "</svg>"));
  EXPECT_EQ(count(h, "<g>"), count(h, "</g>"));
  for (int fap : {3, 19}) {
    const size_t card = pos(h, "id=\"fap" + std::to_string(fap) + "\"");
    const size_t svg = h.find("<svg", card);
    const size_t end = h.find("</div>\n", card);
    EXPECT_LT(svg, end) << "FAP " << fap << "'s card has no plot";
  }
  // Eight measured points each: FAP 3's all pass, FAP 19 has one failure.
  EXPECT_EQ(count(h, "class=\"measured\" cx"), 8u + 7u + 2u);  // + the legends'
  EXPECT_EQ(count(h, "<circle class=\"fail\""), 1u);
  // The not-applicable FAP is listed with its reason.
  EXPECT_NE(h.find("FAP 44 raise_tongue_tip</b>: the face has no tongue"), std::string::npos);
  for (const char* tag : {"<table", "<tr", "<section", "<details"}) {
    const std::string t = tag;
    EXPECT_EQ(count(h, t + " ") + count(h, t + ">"), count(h, "</" + t.substr(1) + ">")) << tag;
  }
}

TEST(HtmlReport, PutsFailuresFirst) {
  const Report r = sample();
  const std::string h = report_html(r, {}, pictures(r));
  EXPECT_LT(pos(h, "class=\"verdict fail\">FAIL"), pos(h, "<h2>Summary"));
  // The list of failures precedes the cards; the failing FAP's card comes first; in a
  // group's table, failures, then passes, then the not applicable.
  EXPECT_LT(pos(h, "id=\"failures\""), pos(h, "id=\"faps\""));
  EXPECT_LT(pos(h, "id=\"fap19\""), pos(h, "id=\"fap3\""));
  const size_t table = pos(h, "<h3>FAP motion");
  const size_t first_fail = h.find("<tr class=\"fail\">", table);
  const size_t first_pass = h.find("<tr class=\"pass\">", table);
  const size_t first_na = h.find("<tr class=\"na\">", table);
  EXPECT_LT(first_fail, first_pass);
  EXPECT_LT(first_pass, first_na);
}

TEST(HtmlReport, SortsFailingGroupsFirstInTheSummary) {
  Report r;
  r.subject = "s";
  r.kind = "stream";
  Check a;
  a.group = "Alpha";
  a.id = "a";
  r.add(a);
  Check b;
  b.group = "Beta";
  b.id = "b";
  b.pass = false;
  r.add(b);
  const std::string h = report_html(r, {}, {});
  const size_t summary = pos(h, "<h2>Summary");
  EXPECT_LT(h.find(">Beta</a>", summary), h.find(">Alpha</a>", summary));
  EXPECT_LT(h.find("<h3>Beta", summary), h.find("<h3>Alpha", summary));
  EXPECT_EQ(h.find("<svg"), std::string::npos);  // no FAP checks, no plots, no pictures
  EXPECT_EQ(h.find("<img"), std::string::npos);
}

TEST(HtmlReport, AllPassingSaysPass) {
  Report r;
  r.subject = "s";
  r.kind = "face";
  r.add(motion(5, 100, 1, 1, true));
  const std::string h = report_html(r, {}, {});
  EXPECT_NE(h.find("class=\"verdict pass\">PASS"), std::string::npos);
  EXPECT_EQ(h.find("id=\"failures\""), std::string::npos);
}

TEST(AssignPictureFiles, NamesByKindAndNumbersOnly) {
  std::vector<Picture> p(7);
  p[0].kind = "neutral";
  p[1].kind = "fap";
  p[1].fap = 3;
  p[1].value = 1080;
  p[2].kind = "fap";
  p[2].fap = 3;
  p[2].value = -1080;
  p[3].kind = "fap";
  p[3].fap = 41;
  p[3].value = -300;
  p[4].kind = "viseme";
  p[4].number = 1;
  p[4].label = "viseme 1 PP / ../../etc";
  p[5].kind = "expression";
  p[5].number = 6;
  p[6].kind = "expression";
  p[6].number = 6;
  assign_picture_files(p);
  EXPECT_EQ(p[0].file, "img/neutral.png");
  EXPECT_EQ(p[0].thumbnail, "img/neutral_small.png");
  EXPECT_EQ(p[1].file, "img/fap3_max.png");
  EXPECT_EQ(p[2].file, "img/fap3_min.png");
  EXPECT_EQ(p[2].thumbnail, "img/fap3_min_small.png");
  EXPECT_EQ(p[3].file, "img/fap41_min.png");
  EXPECT_EQ(p[4].file, "img/viseme1.png");
  EXPECT_EQ(p[5].file, "img/expression6.png");
  EXPECT_EQ(p[6].file, "img/expression6_2.png");
}

TEST(HtmlReport, ShowsThePicturesItIsGivenAndSaysWhichAreMissing) {
  const Report r = sample();
  std::vector<Picture> poses = pictures(r);
  ASSERT_EQ(poses.size(), 5u);
  std::string h = report_html(r, {}, poses);
  for (const Picture& p : poses) {
    EXPECT_NE(h.find("href=\"" + p.file + "\""), std::string::npos) << p.file;
    EXPECT_NE(h.find("src=\"" + p.thumbnail + "\""), std::string::npos) << p.thumbnail;
  }
  EXPECT_EQ(h.find("no picture"), std::string::npos);
  poses.erase(poses.begin() + 3, poses.end());  // FAP 19's could not be drawn
  h = report_html(r, {}, poses);
  const size_t card = pos(h, "id=\"fap19\"");
  EXPECT_LT(h.find("no picture", card), h.find("</div>\n", card));
  EXPECT_EQ(h.find("fap19_max"), std::string::npos);
}

// The face check's own curves: plotted, tolerances filled from the report's checks, fold
// counts shown, a FAP the face cannot show listed with its reason; the visemes and
// expressions shown failures first.
TEST(HtmlReport, UsesTheFaceChecksCurvesAndPictures) {
  Report r;
  r.subject = "face";
  r.kind = "face";
  r.add(motion(5, -200, -2, -2, true));
  r.add(motion(5, 200, 2, 2, true));
  std::vector<FapPlot> plots(2);
  plots[0].fap = 5;
  plots[0].unit = "mm";
  plots[0].points = {{-200, -2, -2, kNone, true, 0, 3},
                     {0, 0, 0, kNone, true, -1, -1},
                     {200, 2, 2, kNone, true, 0, 0}};
  plots[1].fap = 44;
  plots[1].applicable = false;
  plots[1].reason = "the face has no tongue";
  std::vector<Picture> pics(3);
  pics[0].kind = "viseme";
  pics[0].number = 1;
  pics[0].label = "viseme 1 PP";
  pics[1].kind = "expression";
  pics[1].number = 6;
  pics[1].label = "expression 6 surprise";
  pics[1].pass = false;
  pics[2].kind = "expression";
  pics[2].number = 1;
  pics[2].label = "expression 1 joy";
  assign_picture_files(pics);
  const std::string h = report_html(r, plots, pics);
  EXPECT_EQ(count(h, "<svg"), 1u);
  EXPECT_EQ(count(h, "<circle class=\"edot\""), 3u);  // the curve's points, not the checks'
  EXPECT_EQ(count(h, "class=\"bandbar\""), 2u);  // tolerances from the checks, at -200 and 200 only
  EXPECT_NE(h.find("<th>value</th><th class=\"n\">-200</th><th class=\"n\">+200</th></tr>"),
            std::string::npos);
  EXPECT_NE(h.find("<th>folded triangles</th><td class=\"n\">0</td><td class=\"n\">0</td>"),
            std::string::npos);
  EXPECT_NE(h.find("<th>without the fold guard</th><td class=\"n\">3</td><td class=\"n\">0</td>"),
            std::string::npos);
  plots[0].points[0].folds_unguarded = 0;
  EXPECT_NE(report_html(r, plots, pics).find("No folded skin triangle at the 2 values counted"),
            std::string::npos);
  EXPECT_NE(h.find("FAP 44 raise_tongue_tip</b>: the face has no tongue"), std::string::npos);
  EXPECT_EQ(h.find("id=\"fap44\""), std::string::npos);
  const size_t gallery = pos(h, "id=\"high-level\"");
  EXPECT_LT(h.find("expression 6 surprise (FAIL)", gallery), h.find("viseme 1 PP", gallery));
  EXPECT_LT(h.find("viseme 1 PP", gallery), h.find("expression 1 joy", gallery));
}

// Points sit where their numbers say: y grows upward, a measured point equal to its
// expected value is drawn on the expected line, and x follows the value.
TEST(SvgPlot, PlacesPointsByTheirNumbers) {
  std::vector<Check> checks;
  checks.push_back(motion(5, -100, -1, -1, true));
  checks.push_back(motion(5, 100, 1, 1, true));
  checks.push_back(motion(5, 50, 0.5, 0.9, false));
  const std::string s = svg_plot(plot_of(checks), "t");
  ASSERT_FALSE(s.empty());
  const std::regex dot(R"re(class="(edot|measured)" cx="([-0-9.]+)" cy="([-0-9.]+)")re");
  std::vector<std::array<double, 2>> e, m;
  for (auto it = std::sregex_iterator(s.begin(), s.end(), dot); it != std::sregex_iterator(); ++it)
    ((*it)[1] == "edot" ? e : m).push_back({std::stod((*it)[2]), std::stod((*it)[3])});
  ASSERT_EQ(e.size(), 3u);
  ASSERT_EQ(m.size(), 3u);  // two points and the legend's
  // Expected dots sorted by value: -100, 50, 100.
  EXPECT_LT(e[0][0], e[1][0]);
  EXPECT_LT(e[1][0], e[2][0]);
  EXPECT_GT(e[0][1], e[1][1]);  // -1 is drawn below 0.5
  EXPECT_GT(e[1][1], e[2][1]);
  EXPECT_EQ(m[0], e[0]);
  EXPECT_EQ(m[1], e[2]);
  // The failure is a red circle above its expected dot.
  const std::regex fail(R"re(<circle class="fail" cx="([-0-9.]+)" cy="([-0-9.]+)")re");
  std::smatch f;
  ASSERT_TRUE(std::regex_search(s, f, fail));
  EXPECT_EQ(std::stod(f[1]), e[1][0]);
  EXPECT_LT(std::stod(f[2]), e[1][1]);
  EXPECT_NE(s.find("class=\"band\" points="), std::string::npos);
}

TEST(SvgPlot, DrawsNanAndWildValuesAtTheEdge) {
  std::vector<Check> checks;
  checks.push_back(motion(5, 0, 0, 0, true));
  checks.push_back(motion(5, 100, 1, std::nan(""), false));
  checks.push_back(motion(5, 200, 2, 1e9, false));
  const std::string s = svg_plot(plot_of(checks), "t");
  EXPECT_NE(s.find("class=\"nan\""), std::string::npos);
  EXPECT_NE(s.find("class=\"fail off\""), std::string::npos);
  // The wild value does not flatten the scale: the y ticks stay near the expected 0..2
  // (the tooltip still says 1e+09).
  const std::regex tick(R"re(class="tick" x="[-0-9.]+" y="[-0-9.]+" text-anchor="end">([^<]*)<)re");
  int n = 0;
  for (auto it = std::sregex_iterator(s.begin(), s.end(), tick); it != std::sregex_iterator();
       ++it, ++n)
    EXPECT_LE(std::abs(std::stod((*it)[1])), 10) << (*it)[1];
  EXPECT_GE(n, 3);
  EXPECT_NE(s.find("measured 1e+09"), std::string::npos);
}

TEST(SvgPlot, EmptyWithoutNumbers) {
  FapPlot p;
  p.points.push_back({5, kNone, 1, 1, true, -1, -1});  // no expected value
  EXPECT_TRUE(svg_plot(p, "t").empty());
  EXPECT_TRUE(svg_plot(FapPlot{}, "t").empty());
}

}  // namespace
}  // namespace m4face::conformance
