#include "m4face/conformance/html_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>

#include "m4face/fapu/tables.h"

namespace m4face::conformance {
namespace {

// ---------------------------------------------------------------------------------------
// Text

// Length of the valid UTF-8 sequence at s[i], or 0 (RFC 3629: no overlongs, no
// surrogates, nothing above U+10FFFF).
size_t utf8_length(std::string_view s, size_t i) {
  const auto b = [&](size_t k) { return static_cast<unsigned char>(s[i + k]); };
  const unsigned char c = b(0);
  if (c < 0x80) return 1;
  size_t n = 0;
  unsigned char lo = 0x80, hi = 0xBF;
  if (c >= 0xC2 && c <= 0xDF) {
    n = 2;
  } else if (c >= 0xE0 && c <= 0xEF) {
    n = 3;
    if (c == 0xE0) lo = 0xA0;
    if (c == 0xED) hi = 0x9F;
  } else if (c >= 0xF0 && c <= 0xF4) {
    n = 4;
    if (c == 0xF0) lo = 0x90;
    if (c == 0xF4) hi = 0x8F;
  } else {
    return 0;
  }
  if (i + n > s.size()) return 0;
  if (b(1) < lo || b(1) > hi) return 0;
  for (size_t k = 2; k < n; ++k)
    if (b(k) < 0x80 || b(k) > 0xBF) return 0;
  return n;
}

std::string esc(std::string_view s) {
  return html_escape(s);
}

// Four significant digits, no exponent for everyday magnitudes; NaN as a dash.
std::string num(double v) {
  if (std::isnan(v)) return "\xE2\x80\x93";  // en dash
  if (std::isinf(v)) return v > 0 ? "\xE2\x88\x9E" : "\xE2\x88\x92\xE2\x88\x9E";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v == 0 ? 0.0 : v);
  return buf;
}

// A number for an attribute or a coordinate (never NaN: callers check).
std::string fixed(double v, int decimals = 1) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  std::string s = buf;
  if (s == "-0" || s == "-0.0" || s == "-0.00") s = s.substr(1);
  return s;
}

// data-v value the sort script reads: the number, or NaN.
std::string sort_key(double v) {
  if (!std::isfinite(v)) return "NaN";
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

std::string fap_title(int fap) {
  if (!fapu::is_valid_fap(fap)) return "FAP " + std::to_string(fap);
  return "FAP " + std::to_string(fap) + " " + std::string(fapu::fap(fap).name);
}

// ---------------------------------------------------------------------------------------
// Plots

struct Ticks {
  double lo = 0, hi = 1, step = 1;
};

// Round numbers 1, 2, 5 x 10^k covering [lo, hi] with about `n` intervals.
Ticks nice_ticks(double lo, double hi, int n) {
  if (!(hi > lo)) {
    const double m = std::max(1.0, std::abs(lo));
    lo -= m;
    hi += m;
  }
  const double raw = (hi - lo) / n;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double f : {1.0, 2.0, 2.5, 5.0, 10.0}) {
    step = f * mag;
    if (step >= raw) break;
  }
  return {std::floor(lo / step) * step, std::ceil(hi / step) * step, step};
}

std::string tick_label(double v, double step) {
  if (std::abs(v) < step * 1e-6) return "0";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

struct Point {
  double x, e, m, t;
  bool pass;
  int folds, folds_unguarded;
};

}  // namespace

std::string html_escape(std::string_view s) {
  std::string out;
  out.reserve(s.size() + s.size() / 8);
  for (size_t i = 0; i < s.size();) {
    const char c = s[i];
    switch (c) {
      case '&':
        out += "&amp;";
        ++i;
        continue;
      case '<':
        out += "&lt;";
        ++i;
        continue;
      case '>':
        out += "&gt;";
        ++i;
        continue;
      case '"':
        out += "&quot;";
        ++i;
        continue;
      case '\'':
        out += "&#39;";
        ++i;
        continue;
      default:
        break;
    }
    const size_t n = utf8_length(s, i);
    if (n == 0 ||
        (n == 1 && static_cast<unsigned char>(c) < 0x20 && c != '\n' && c != '\t' && c != '\r')) {
      out += "\xEF\xBF\xBD";  // U+FFFD: invalid UTF-8, or a control character HTML forbids
      ++i;
    } else {
      out.append(s.substr(i, n));
      i += n;
    }
  }
  return out;
}

std::string svg_plot(const FapPlot& plot, std::string_view title) {
  std::vector<Point> pts;
  for (const PlotPoint& p : plot.points)
    if (std::isfinite(p.value) && std::isfinite(p.expected))
      pts.push_back(
          {p.value, p.expected, p.measured, p.tolerance, p.pass, p.folds, p.folds_unguarded});
  if (pts.empty()) return {};
  std::stable_sort(pts.begin(), pts.end(),
                   [](const Point& a, const Point& b) { return a.x < b.x; });
  const std::string& unit = plot.unit;

  constexpr double W = 400, H = 236, ml = 58, mr = 14, mt = 26, mb = 40;
  double x0 = 0, x1 = 0, y0 = 0, y1 = 0;
  for (const Point& p : pts) {
    x0 = std::min(x0, p.x);
    x1 = std::max(x1, p.x);
    const double t = std::isfinite(p.t) ? std::abs(p.t) : 0;
    y0 = std::min(y0, p.e - t);
    y1 = std::max(y1, p.e + t);
  }
  // The measured points widen the scale, but at most by the expected span on each side:
  // a wild value is drawn at the edge (a triangle) rather than flatten the expected line.
  const double span = std::max(y1 - y0, 1e-12);
  const double lim0 = y0 - span, lim1 = y1 + span;
  for (const Point& p : pts) {
    if (!std::isfinite(p.m)) continue;
    y0 = std::min(y0, std::max(p.m, lim0));
    y1 = std::max(y1, std::min(p.m, lim1));
  }
  // The data, padded by 5%; ticks at round numbers inside it.
  if (!(x1 > x0)) {
    x0 -= 1;
    x1 += 1;
  }
  if (!(y1 > y0)) {
    const double m = std::max(1e-9, std::abs(y0));
    y0 -= m;
    y1 += m;
  }
  const double xp = 0.05 * (x1 - x0), yp = 0.07 * (y1 - y0);
  x0 -= xp;
  x1 += xp;
  y0 -= yp;
  y1 += yp;
  const Ticks xt = nice_ticks(x0, x1, 6), yt = nice_ticks(y0, y1, 5);
  const double pw = W - ml - mr, ph = H - mt - mb;
  const auto sx = [&](double x) { return ml + (x - x0) / (x1 - x0) * pw; };
  const auto sy = [&](double y) { return mt + (y1 - y) / (y1 - y0) * ph; };
  const auto pt = [&](double x, double y) { return fixed(sx(x)) + "," + fixed(sy(y)) + " "; };

  std::string s;
  s += "<svg class=\"plot\" viewBox=\"0 0 " + fixed(W, 0) + " " + fixed(H, 0) + "\" width=\"" +
       fixed(W, 0) + "\" height=\"" + fixed(H, 0) + "\" role=\"img\">";
  s += "<title>" + esc(title) + "</title>";
  s += "<rect x=\"" + fixed(ml) + "\" y=\"" + fixed(mt) + "\" width=\"" + fixed(pw) +
       "\" height=\"" + fixed(ph) + "\" class=\"bg\"/>";
  // Grid and tick labels.
  // (The domains hold 0, so lo + i x step advances; the count bounds it anyway.)
  for (int i = 0; i <= 64; ++i) {
    const double v = xt.lo + i * xt.step;
    if (v > xt.hi + xt.step * 1e-6) break;
    if (v < x0 || v > x1) continue;
    const std::string x = fixed(sx(v));
    s += "<line class=\"grid\" x1=\"" + x + "\" x2=\"" + x + "\" y1=\"" + fixed(mt) + "\" y2=\"" +
         fixed(mt + ph) + "\"/><text class=\"tick\" x=\"" + x + "\" y=\"" + fixed(mt + ph + 14) +
         "\" text-anchor=\"middle\">" + tick_label(v, xt.step) + "</text>";
  }
  for (int i = 0; i <= 64; ++i) {
    const double v = yt.lo + i * yt.step;
    if (v > yt.hi + yt.step * 1e-6) break;
    if (v < y0 || v > y1) continue;
    const std::string y = fixed(sy(v));
    s += "<line class=\"grid\" x1=\"" + fixed(ml) + "\" x2=\"" + fixed(ml + pw) + "\" y1=\"" + y +
         "\" y2=\"" + y + "\"/><text class=\"tick\" x=\"" + fixed(ml - 5) + "\" y=\"" +
         fixed(sy(v) + 4) + "\" text-anchor=\"end\">" + tick_label(v, yt.step) + "</text>";
  }
  // Zero axes.
  if (x0 <= 0 && x1 >= 0)
    s += "<line class=\"axis\" x1=\"" + fixed(sx(0)) + "\" x2=\"" + fixed(sx(0)) + "\" y1=\"" +
         fixed(mt) + "\" y2=\"" + fixed(mt + ph) + "\"/>";
  if (y0 <= 0 && y1 >= 0)
    s += "<line class=\"axis\" x1=\"" + fixed(ml) + "\" x2=\"" + fixed(ml + pw) + "\" y1=\"" +
         fixed(sy(0)) + "\" y2=\"" + fixed(sy(0)) + "\"/>";
  // Tolerance band over each run of points that have a tolerance: upper edge left to
  // right, lower edge back (a lone point gets a short bar).
  for (size_t i = 0; i < pts.size();) {
    if (!std::isfinite(pts[i].t)) {
      ++i;
      continue;
    }
    size_t j = i;
    while (j < pts.size() && std::isfinite(pts[j].t)) ++j;
    std::string band;
    for (size_t k = i; k < j; ++k) band += pt(pts[k].x, pts[k].e + std::abs(pts[k].t));
    for (size_t k = j; k-- > i;) band += pt(pts[k].x, pts[k].e - std::abs(pts[k].t));
    if (j - i == 1)
      s += "<line class=\"bandbar\" x1=\"" + fixed(sx(pts[i].x)) + "\" x2=\"" +
           fixed(sx(pts[i].x)) + "\" y1=\"" + fixed(sy(pts[i].e + std::abs(pts[i].t))) +
           "\" y2=\"" + fixed(sy(pts[i].e - std::abs(pts[i].t))) + "\"/>";
    else
      s += "<polygon class=\"band\" points=\"" + band + "\"/>";
    i = j;
  }
  std::string line;
  for (const Point& p : pts) line += pt(p.x, p.e);
  s += "<polyline class=\"expected\" points=\"" + line + "\"/>";
  for (const Point& p : pts)
    s += "<circle class=\"edot\" cx=\"" + fixed(sx(p.x)) + "\" cy=\"" + fixed(sy(p.e)) +
         "\" r=\"2\"/>";
  // Measured points, failures last so that they are drawn on top.
  std::vector<const Point*> order;
  for (const Point& p : pts) order.push_back(&p);
  std::stable_partition(order.begin(), order.end(), [](const Point* p) { return p->pass; });
  for (const Point* p : order) {
    std::string tip = "value " + num(p->x) + ": expected " + num(p->e) + ", measured " + num(p->m);
    if (std::isfinite(p->t)) tip += " \xC2\xB1 " + num(p->t);
    if (!unit.empty()) tip += " " + unit;
    tip += p->pass ? " (pass)" : " (FAIL)";
    const double cx = sx(p->x);
    const auto cross = [&](double cy, double r) {
      return "<path class=\"fail\" d=\"M" + fixed(cx - r) + "," + fixed(cy - r) + "L" +
             fixed(cx + r) + "," + fixed(cy + r) + "M" + fixed(cx - r) + "," + fixed(cy + r) + "L" +
             fixed(cx + r) + "," + fixed(cy - r) + "\"/>";
    };
    std::string mark;
    if (!std::isfinite(p->m)) {
      const double cy = mt + 6;
      mark = cross(cy, 5) + "<text class=\"nan\" x=\"" + fixed(cx + 7) + "\" y=\"" + fixed(cy + 4) +
             "\">" + num(p->m) + "</text>";
    } else if (p->m > lim1 || p->m < lim0) {
      const double cy = sy(std::clamp(p->m, lim0, lim1));
      const double d = p->m > lim1 ? -7 : 7;
      mark = "<path class=\"" + std::string(p->pass ? "offpass" : "fail off") + "\" d=\"M" +
             fixed(cx) + "," + fixed(cy + d) + "L" + fixed(cx - 5) + "," + fixed(cy) + "L" +
             fixed(cx + 5) + "," + fixed(cy) + "Z\"/>";
    } else if (p->pass) {
      mark = "<circle class=\"measured\" cx=\"" + fixed(cx) + "\" cy=\"" + fixed(sy(p->m)) +
             "\" r=\"3.5\"/>";
    } else {
      mark = "<circle class=\"fail\" cx=\"" + fixed(cx) + "\" cy=\"" + fixed(sy(p->m)) +
             "\" r=\"5\"/>" + cross(sy(p->m), 4);
    }
    s += "<g><title>" + esc(tip) + "</title>" + mark + "</g>";
  }
  // Frame, axis titles, legend.
  s += "<rect x=\"" + fixed(ml) + "\" y=\"" + fixed(mt) + "\" width=\"" + fixed(pw) +
       "\" height=\"" + fixed(ph) + "\" class=\"frame\"/>";
  s += "<text class=\"label\" x=\"" + fixed(ml + pw / 2) + "\" y=\"" + fixed(H - 6) +
       "\" text-anchor=\"middle\">value driven (FAP units)</text>";
  s += "<text class=\"label\" transform=\"translate(13," + fixed(mt + ph / 2) +
       ") rotate(-90)\" text-anchor=\"middle\">" +
       (unit.empty() ? std::string("measure") : esc(unit)) + "</text>";
  const double ly = 14;
  s += "<line class=\"expected\" x1=\"" + fixed(ml) + "\" x2=\"" + fixed(ml + 18) + "\" y1=\"" +
       fixed(ly - 4) + "\" y2=\"" + fixed(ly - 4) + "\"/><text class=\"legend\" x=\"" +
       fixed(ml + 22) + "\" y=\"" + fixed(ly) + "\">expected</text>";
  s += "<rect class=\"band\" x=\"" + fixed(ml + 84) + "\" y=\"" + fixed(ly - 9) +
       "\" width=\"14\" height=\"10\"/><text class=\"legend\" x=\"" + fixed(ml + 102) + "\" y=\"" +
       fixed(ly) + "\">tolerance</text>";
  s += "<circle class=\"measured\" cx=\"" + fixed(ml + 172) + "\" cy=\"" + fixed(ly - 4) +
       "\" r=\"3.5\"/><text class=\"legend\" x=\"" + fixed(ml + 180) + "\" y=\"" + fixed(ly) +
       "\">measured</text>";
  s += "<path class=\"fail\" d=\"M" + fixed(ml + 246) + "," + fixed(ly - 8) + "L" +
       fixed(ml + 254) + "," + fixed(ly) + "M" + fixed(ml + 246) + "," + fixed(ly) + "L" +
       fixed(ml + 254) + "," + fixed(ly - 8) + "\"/><text class=\"legend\" x=\"" + fixed(ml + 260) +
       "\" y=\"" + fixed(ly) + "\">failed</text>";
  s += "</svg>";
  return s;
}

namespace {

bool plotted(const HtmlSettings& st, const Check& c) {
  return c.applicable && c.fap >= 1 && c.fap <= fapu::kNumFaps && std::isfinite(c.value) &&
         std::find(st.plot_ids.begin(), st.plot_ids.end(), c.id) != st.plot_ids.end();
}

// ---------------------------------------------------------------------------------------
// Page

constexpr const char* kStyle = R"css(
:root{--pass:#1a7f37;--fail:#cf222e;--na:#6e7781;--ink:#1f2328;--mute:#57606a;--line:#d0d7de;--bg:#f6f8fa}
*{box-sizing:border-box}
body{margin:0;font:14px/1.45 system-ui,-apple-system,"Segoe UI",Roboto,"DejaVu Sans",sans-serif;color:var(--ink);background:#fff}
main{max-width:1280px;margin:0 auto;padding:20px 24px 40px}
h1{font-size:22px;margin:0 0 4px}
h2{font-size:18px;margin:28px 0 10px;padding-bottom:4px;border-bottom:1px solid var(--line)}
h3{font-size:15px;margin:18px 0 6px}
a{color:#0969da;text-decoration:none}a:hover{text-decoration:underline}
.top{display:flex;gap:24px;align-items:flex-start}
.top .info{flex:1}
.verdict{display:inline-block;font-weight:700;font-size:16px;padding:2px 12px;border-radius:6px;color:#fff;margin-right:10px;vertical-align:middle}
.verdict.pass{background:var(--pass)}.verdict.fail{background:var(--fail)}
.counts{font-size:15px;vertical-align:middle}
.sub{color:var(--mute)}
.notes{margin:10px 0 0;padding-left:18px;color:var(--mute)}
table{border-collapse:collapse;font-size:13px;margin:4px 0}
th,td{padding:3px 8px;border-bottom:1px solid var(--line);text-align:left;vertical-align:top}
th{background:var(--bg);position:sticky;top:0;user-select:none}
table.sort th{cursor:pointer}table.sort th:hover{background:#eaeef2}
th[data-dir=asc]::after{content:" \25B2";font-size:10px}th[data-dir=desc]::after{content:" \25BC";font-size:10px}
td.n{text-align:right;font-variant-numeric:tabular-nums;white-space:nowrap}
td.msg{max-width:520px}td.item{white-space:nowrap}
.scroll{max-height:420px;overflow:auto;border:1px solid var(--line);border-radius:6px;display:inline-block;max-width:100%}
.scroll table{margin:0}
tr.fail td{background:#ffebe9}tr.na td{color:var(--na)}
.st{font-weight:700;white-space:nowrap}.st.pass{color:var(--pass)}.st.fail{color:var(--fail)}.st.na{color:var(--na);font-weight:400}
.cards{display:grid;grid-template-columns:repeat(auto-fill,minmax(400px,1fr));gap:14px}
.card{border:1px solid var(--line);border-radius:8px;padding:10px 12px;background:#fff}
.card.fail{border-color:var(--fail);box-shadow:0 0 0 1px var(--fail) inset}
.card h3{margin:0 0 2px;font-size:15px}
.card .desc{color:var(--mute);font-size:12px;margin-bottom:6px}
.card ul{margin:4px 0;padding-left:18px;font-size:12px}
.card li.fail{color:var(--fail)}
.card .ptitle{font-size:12px;color:var(--mute);margin-top:6px}
.shots{display:flex;gap:10px;margin-top:6px}
.shots figure{margin:0;text-align:center;font-size:12px;color:var(--mute)}
.shots img{display:block;width:120px;height:120px;border:1px solid var(--line);border-radius:4px}
.shots .none{width:120px;height:120px;border:1px dashed var(--line);border-radius:4px;display:flex;align-items:center;justify-content:center}
.neutral img{width:160px;height:160px;border:1px solid var(--line);border-radius:6px;display:block}
.neutral figcaption{font-size:12px;color:var(--mute);text-align:center}
.neutral{margin:0}
svg.plot{display:block;max-width:100%;height:auto;font:11px system-ui,"DejaVu Sans",sans-serif}
svg.plot .bg{fill:#fff}svg.plot .frame{fill:none;stroke:#8c959f}
svg.plot .grid{stroke:#eaeef2}svg.plot .axis{stroke:#8c959f;stroke-dasharray:3 3}
svg.plot .tick{fill:var(--mute)}svg.plot .label,svg.plot .legend{fill:var(--ink)}
svg.plot .band{fill:#2da44e;fill-opacity:.18;stroke:none}svg.plot .bandbar{stroke:#2da44e;stroke-opacity:.35;stroke-width:6}
svg.plot .expected{fill:none;stroke:#2da44e;stroke-width:1.5}
svg.plot .edot{fill:#2da44e}
svg.plot .measured{fill:#0969da;stroke:#fff;stroke-width:1}
svg.plot .offpass{fill:#0969da}
svg.plot circle.fail{fill:none;stroke:var(--fail);stroke-width:1.5}
svg.plot path.fail{stroke:var(--fail);stroke-width:2;fill:none}
svg.plot path.fail.off{fill:var(--fail)}
svg.plot .nan{fill:var(--fail);font-weight:700}
details>summary{cursor:pointer;color:var(--mute);margin:4px 0}
.na-list{font-size:13px;color:var(--mute)}
.folds{font-size:12px;margin-top:6px;color:var(--mute);overflow-x:auto}.folds table{font-size:12px}.folds td,.folds th{padding:1px 6px}.folds td.bad{color:var(--fail);font-weight:700}
.gallery{display:flex;flex-wrap:wrap;gap:12px}
.gallery figure{margin:0;text-align:center;font-size:12px;width:124px}
.gallery img{display:block;width:120px;height:120px;border:1px solid var(--line);border-radius:4px}
.gallery figure.fail img{border:2px solid var(--fail)}
.gallery figure.fail figcaption{color:var(--fail);font-weight:600}
footer{margin-top:30px;color:var(--mute);font-size:12px;border-top:1px solid var(--line);padding-top:8px}
)css";

// Sorts a table by the clicked column: numbers by their data-v, text naturally; a second
// click reverses. Inline, so the page needs nothing but itself.
constexpr const char* kScript = R"js(
for (const t of document.querySelectorAll('table.sort')) {
  const hs = t.tHead.rows[0].cells;
  for (let i = 0; i < hs.length; i++) hs[i].addEventListener('click', () => {
    const b = t.tBodies[0], rows = Array.from(b.rows);
    const dir = hs[i].dataset.dir === 'asc' ? -1 : 1;
    for (const h of hs) delete h.dataset.dir;
    hs[i].dataset.dir = dir > 0 ? 'asc' : 'desc';
    const key = r => { const c = r.cells[i]; return c.dataset.v !== undefined ? parseFloat(c.dataset.v) : c.textContent; };
    rows.sort((x, y) => {
      const a = key(x), c = key(y);
      if (typeof a === 'number') {
        if (isNaN(a)) return isNaN(c) ? 0 : 1;
        if (isNaN(c)) return -1;
        return dir * (a - c);
      }
      return dir * a.localeCompare(c, undefined, {numeric: true});
    });
    for (const r of rows) b.appendChild(r);
  });
}
)js";

struct GroupInfo {
  std::string name;
  std::vector<const Check*> checks;
  int passed = 0, failed = 0, na = 0;
};

const char* status_class(const Check& c) {
  return !c.applicable ? "na" : c.pass ? "pass" : "fail";
}
const char* status_text(const Check& c) {
  return !c.applicable ? "n/a" : c.pass ? "pass" : "FAIL";
}
int status_rank(const Check& c) {
  return !c.applicable ? 2 : c.pass ? 1 : 0;
}

std::string group_anchor(size_t index) {
  return "g" + std::to_string(index + 1);
}

// A table of checks; the unit, location and message columns only when some row has one.
std::string check_table(const std::vector<const Check*>& rows, bool with_group) {
  bool unit = false, location = false, message = false;
  for (const Check* c : rows) {
    unit = unit || !c->unit.empty();
    location = location || !c->location.empty();
    message = message || !c->message.empty();
  }
  std::string s = "<table class=\"sort\"><thead><tr><th>status</th>";
  if (with_group) s += "<th>group</th>";
  s += "<th>item</th><th>value</th><th>expected</th><th>measured</th><th>tolerance</th>";
  if (unit) s += "<th>unit</th>";
  if (location) s += "<th>location</th>";
  if (message) s += "<th>message</th>";
  s += "</tr></thead><tbody>\n";
  for (const Check* cp : rows) {
    const Check& c = *cp;
    s += "<tr class=\"" + std::string(status_class(c)) + "\"><td class=\"st " + status_class(c) +
         "\" data-v=\"" + std::to_string(status_rank(c)) + "\">" + status_text(c) + "</td>";
    if (with_group) s += "<td>" + esc(c.group) + "</td>";
    s += "<td class=\"item\">" + esc(c.item) + "</td>";
    for (double v : {c.value, c.expected, c.measured, c.tolerance})
      s += "<td class=\"n\" data-v=\"" + sort_key(v) + "\">" + num(v) + "</td>";
    if (unit) s += "<td>" + esc(c.unit) + "</td>";
    if (location) s += "<td>" + esc(c.location) + "</td>";
    if (message) s += "<td class=\"msg\">" + esc(c.message) + "</td>";
    s += "</tr>\n";
  }
  s += "</tbody></table>\n";
  return s;
}

// Failures, then passes, then not applicable; otherwise the report's order.
std::vector<const Check*> failures_first(std::vector<const Check*> v) {
  std::stable_sort(v.begin(), v.end(), [](const Check* a, const Check* b) {
    return status_rank(*a) < status_rank(*b);
  });
  return v;
}

std::string figure(const Picture& p, const std::string& caption, const std::string& css_class) {
  return "<figure" + (css_class.empty() ? std::string() : " class=\"" + css_class + "\"") +
         "><a href=\"" + esc(p.file) + "\"><img src=\"" +
         esc(p.thumbnail.empty() ? p.file : p.thumbnail) + "\" alt=\"" + esc(caption) +
         "\" loading=\"lazy\"></a><figcaption>" + esc(caption) + "</figcaption></figure>";
}

std::string signed_value(double v) {
  return (v > 0 ? "+" : "") + num(v);
}

std::string folds_text(int n) {
  return n < 0 ? "\xE2\x80\x93" : std::to_string(n);
}

}  // namespace

void assign_picture_files(std::vector<Picture>& pictures) {
  std::map<int, std::vector<size_t>> fap_pictures;
  for (size_t i = 0; i < pictures.size(); ++i)
    if (pictures[i].kind == "fap") fap_pictures[pictures[i].fap].push_back(i);
  std::vector<std::string> base(pictures.size());
  for (auto& [fap, idx] : fap_pictures) {
    std::stable_sort(idx.begin(), idx.end(),
                     [&](size_t a, size_t b) { return pictures[a].value < pictures[b].value; });
    for (size_t k = 0; k < idx.size(); ++k) {
      std::string tag = idx.size() > 2              ? std::to_string(k + 1)
                        : k == 0 && idx.size() == 2 ? "min"
                                                    : "max";
      if (idx.size() == 1 && pictures[idx[0]].value < 0) tag = "min";
      base[idx[k]] = "fap" + std::to_string(fap) + "_" + tag;
    }
  }
  std::set<std::string> taken;
  for (size_t i = 0; i < pictures.size(); ++i) {
    Picture& p = pictures[i];
    std::string b = base[i];
    if (b.empty()) {
      if (p.kind == "viseme" || p.kind == "expression")
        b = p.kind + std::to_string(p.number);
      else if (p.kind == "neutral")
        b = "neutral";
      else
        b = "picture";
    }
    std::string name = b;
    for (int k = 2; !taken.insert(name).second; ++k) name = b + "_" + std::to_string(k);
    p.file = "img/" + name + ".png";
    p.thumbnail = "img/" + name + "_small.png";
  }
}

std::vector<FapPlot> plots_from_checks(const Report& report, const HtmlSettings& settings) {
  std::map<int, FapPlot> by_fap;
  for (const Check& c : report.checks) {
    if (!plotted(settings, c) || !std::isfinite(c.expected)) continue;
    FapPlot& p = by_fap[c.fap];
    if (p.points.empty()) {
      p.fap = c.fap;
      p.unit = c.unit;
    }
    p.pass = p.pass && c.pass;
    PlotPoint q;
    q.value = c.value;
    q.expected = c.expected;
    q.measured = c.measured;
    q.tolerance = c.tolerance;
    q.pass = c.pass;
    p.points.push_back(q);
  }
  std::vector<FapPlot> out;
  for (auto& [fap, p] : by_fap) out.push_back(std::move(p));
  return out;
}

std::string report_html(const Report& report, std::span<const FapPlot> given_plots,
                        std::span<const Picture> pictures, const HtmlSettings& settings) {
  const std::string title =
      settings.title.empty() ? "m4face check: " + report.subject : settings.title;
  // Groups in order of first appearance; failing groups first.
  std::vector<GroupInfo> groups;
  for (const Check& c : report.checks) {
    auto it = std::find_if(groups.begin(), groups.end(),
                           [&](const GroupInfo& g) { return g.name == c.group; });
    if (it == groups.end()) it = groups.insert(groups.end(), GroupInfo{c.group, {}});
    it->checks.push_back(&c);
    (!c.applicable ? it->na : c.pass ? it->passed : it->failed) += 1;
  }
  std::stable_sort(groups.begin(), groups.end(), [](const GroupInfo& a, const GroupInfo& b) {
    return (a.failed > 0) > (b.failed > 0);
  });

  // Plots: the given ones, their missing tolerances from the report's checks.
  std::vector<FapPlot> plots(given_plots.begin(), given_plots.end());
  if (plots.empty()) plots = plots_from_checks(report, settings);
  for (FapPlot& p : plots)
    for (PlotPoint& q : p.points) {
      if (std::isfinite(q.tolerance)) continue;
      for (const Check& c : report.checks)
        if (plotted(settings, c) && c.fap == p.fap &&
            std::abs(c.value - q.value) <= 1e-9 * (1 + std::abs(q.value)) &&
            std::isfinite(c.tolerance)) {
          q.tolerance = c.tolerance;
          break;
        }
    }
  std::map<int, const FapPlot*> plot_of;
  for (const FapPlot& p : plots)
    if (p.fap >= 1 && p.fap <= fapu::kNumFaps) plot_of[p.fap] = &p;

  // Checks per FAP.
  std::map<int, std::vector<const Check*>> by_fap;
  for (const Check& c : report.checks)
    if (c.fap >= 1 && c.fap <= fapu::kNumFaps) by_fap[c.fap].push_back(&c);

  const bool ok = report.ok();
  std::string h;
  h.reserve(64 * 1024 + report.checks.size() * 400);
  h += "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
       "<meta name=\"viewport\" content=\"width=device-width,initial-scale=1\"><title>" +
       esc(title) + "</title><style>" + kStyle + "</style></head><body><main>\n";

  // Summary.
  h += "<div class=\"top\"><div class=\"info\"><h1>" + esc(title) + "</h1>";
  h += "<div class=\"sub\">" + esc(report.kind) + " " + esc(report.subject) + "</div><p>";
  h += std::string("<span class=\"verdict ") + (ok ? "pass\">PASS" : "fail\">FAIL") + "</span>";
  h += "<span class=\"counts\">" + std::to_string(report.passed()) + " passed, " +
       std::to_string(report.failed()) + " failed";
  if (report.not_applicable() > 0)
    h += ", " + std::to_string(report.not_applicable()) + " not applicable";
  h += "</span></p>";
  if (!report.notes.empty()) {
    h += "<ul class=\"notes\">";
    for (const std::string& n : report.notes) h += "<li>" + esc(n) + "</li>";
    h += "</ul>";
  }
  h += "</div>";
  for (const Picture& p : pictures)
    if (p.kind == "neutral") {
      h += figure(p, p.label.empty() ? "neutral" : p.label, "neutral");
      break;
    }
  h += "</div>\n";

  h += "<h2>Summary</h2><table><thead><tr><th>group</th><th>status</th><th>passed</th>"
       "<th>failed</th><th>not applicable</th></tr></thead><tbody>\n";
  for (size_t i = 0; i < groups.size(); ++i) {
    const GroupInfo& g = groups[i];
    const char* cls = g.failed ? "fail" : g.passed ? "pass" : "na";
    h += std::string("<tr class=\"") + cls + "\"><td><a href=\"#" + group_anchor(i) + "\">" +
         esc(g.name) + "</a></td><td class=\"st " + cls + "\">" +
         (g.failed   ? "FAIL"
          : g.passed ? "pass"
                     : "n/a") +
         "</td><td class=\"n\">" + std::to_string(g.passed) + "</td><td class=\"n\">" +
         std::to_string(g.failed) + "</td><td class=\"n\">" + std::to_string(g.na) + "</td></tr>\n";
  }
  h += "</tbody></table>\n";

  // Every failure (scrolls when long, so that the plots stay near the top).
  if (!ok) {
    std::vector<const Check*> fails;
    for (const Check& c : report.checks)
      if (c.applicable && !c.pass) fails.push_back(&c);
    h += "<h2 id=\"failures\">Failures (" + std::to_string(fails.size()) +
         ")</h2>\n<div class=\"scroll\">";
    h += check_table(fails, true);
    h += "</div>\n";
  }

  // One card per FAP with applicable checks or a plot; failing FAPs first.
  std::set<int> faps;
  for (const auto& [fap, list] : by_fap) faps.insert(fap);
  for (const auto& [fap, p] : plot_of) faps.insert(fap);
  std::vector<int> card_faps, na_faps;
  const auto fap_failed = [&](int fap) {
    const auto it = by_fap.find(fap);
    const bool check_failed =
        it != by_fap.end() && std::any_of(it->second.begin(), it->second.end(),
                                          [](const Check* c) { return c->applicable && !c->pass; });
    const auto pit = plot_of.find(fap);
    return check_failed || (pit != plot_of.end() && pit->second->applicable && !pit->second->pass);
  };
  for (int fap : faps) {
    const auto it = by_fap.find(fap);
    const auto pit = plot_of.find(fap);
    const bool applicable_check =
        it != by_fap.end() && std::any_of(it->second.begin(), it->second.end(),
                                          [](const Check* c) { return c->applicable; });
    const bool applicable_plot = pit != plot_of.end() && pit->second->applicable;
    const bool card = applicable_check || applicable_plot;
    (card ? card_faps : na_faps).push_back(fap);
  }
  std::stable_sort(card_faps.begin(), card_faps.end(),
                   [&](int a, int b) { return fap_failed(a) > fap_failed(b); });
  if (!card_faps.empty()) {
    int nfail = 0;
    for (int f : card_faps) nfail += fap_failed(f) ? 1 : 0;
    h += "<h2 id=\"faps\">FAPs (" + std::to_string(card_faps.size()) + " checked, " +
         std::to_string(nfail) + " failing)</h2><div class=\"cards\">\n";
  }
  static const std::vector<const Check*> kNoChecks;
  for (int fap : card_faps) {
    const auto bit = by_fap.find(fap);
    const std::vector<const Check*>& list = bit == by_fap.end() ? kNoChecks : bit->second;
    const auto pit = plot_of.find(fap);
    const FapPlot* plot = pit == plot_of.end() ? nullptr : pit->second;
    const bool failed = fap_failed(fap);
    h += std::string("<div class=\"card") + (failed ? " fail" : "") + "\" id=\"fap" +
         std::to_string(fap) + "\">";
    h += "<h3>" + esc(fap_title(fap)) + " <span class=\"st " +
         (failed ? "fail\">FAIL" : "pass\">pass") + "</span></h3>";
    const fapu::FapInfo& info = fapu::fap(fap);
    std::string desc(info.description);
    if (!info.feature_point.empty())
      desc += " \xC2\xB7 feature point " + std::string(info.feature_point);
    h += "<div class=\"desc\">" + esc(desc) + "</div>";
    // Counts per group for this FAP, and its first failures.
    std::vector<std::pair<std::string, std::pair<int, int>>> counts;
    for (const Check* c : list) {
      if (!c->applicable) continue;
      auto it = std::find_if(counts.begin(), counts.end(),
                             [&](const auto& e) { return e.first == c->group; });
      if (it == counts.end()) {
        counts.emplace_back(c->group, std::pair<int, int>{0, 0});
        it = counts.end() - 1;
      }
      (c->pass ? it->second.first : it->second.second) += 1;
    }
    h += "<ul>";
    for (const auto& [g, pf] : counts) {
      h += std::string("<li") + (pf.second ? " class=\"fail\"" : "") + ">" + esc(g) + ": " +
           std::to_string(pf.first) + " passed";
      if (pf.second) h += ", " + std::to_string(pf.second) + " failed";
      h += "</li>";
    }
    int shown = 0, total_fail = 0;
    for (const Check* c : list) {
      if (!c->applicable || c->pass) continue;
      if (++total_fail > 3) continue;
      ++shown;
      std::string line = c->group + " at " + num(c->value) + ": ";
      line += c->message.empty() ? "expected " + num(c->expected) + ", measured " +
                                       num(c->measured) + " " + c->unit
                                 : c->message;
      h += "<li class=\"fail\">" + esc(line) + "</li>";
    }
    if (total_fail > shown)
      h += "<li class=\"fail\">and " + std::to_string(total_fail - shown) +
           " more (<a href=\"#failures\">failures</a>)</li>";
    h += "</ul>";
    if (plot) {
      const std::string svg = svg_plot(*plot, fap_title(fap) + ": expected and measured");
      if (!svg.empty())
        h += "<div class=\"ptitle\">expected and measured across the range</div>" + svg;
      // Fold counts where they were counted, with and without the guard: one line when
      // there are none, else a row per setting and a column per value.
      std::vector<PlotPoint> pts;
      for (const PlotPoint& q : plot->points)
        if (q.folds >= 0 || q.folds_unguarded >= 0) pts.push_back(q);
      std::stable_sort(pts.begin(), pts.end(),
                       [](const PlotPoint& a, const PlotPoint& b) { return a.value < b.value; });
      const bool any = std::any_of(pts.begin(), pts.end(), [](const PlotPoint& q) {
        return q.folds > 0 || q.folds_unguarded > 0;
      });
      if (!pts.empty() && !any) {
        h += "<div class=\"folds\">No folded skin triangle at the " + std::to_string(pts.size()) +
             " values counted, with or without the fold guard.</div>";
      } else if (any) {
        std::string head = "<tr><th>value</th>", on = "<tr><th>folded triangles</th>",
                    off = "<tr><th>without the fold guard</th>";
        for (const PlotPoint& q : pts) {
          head += "<th class=\"n\">" + signed_value(q.value) + "</th>";
          on += std::string("<td class=\"n") + (q.folds > 0 ? " bad" : "") + "\">" +
                folds_text(q.folds) + "</td>";
          off += "<td class=\"n\">" + folds_text(q.folds_unguarded) + "</td>";
        }
        h += "<div class=\"folds\"><table><thead>" + head + "</tr></thead><tbody>" + on + "</tr>" +
             off + "</tr></tbody></table></div>";
      }
    }
    std::vector<const Picture*> shots;
    for (const Picture& p : pictures)
      if (p.kind == "fap" && p.fap == fap) shots.push_back(&p);
    std::stable_sort(shots.begin(), shots.end(),
                     [](const Picture* a, const Picture* b) { return a->value < b->value; });
    if (!shots.empty()) {
      h += "<div class=\"shots\">";
      for (const Picture* p : shots)
        h += figure(*p, "at " + signed_value(p->value), p->pass ? "" : "fail");
      h += "</div>";
    } else if (plot && !plot->points.empty() && !pictures.empty()) {
      h += "<div class=\"shots\"><div class=\"none\">no picture</div></div>";
    }
    h += "</div>\n";
  }
  if (!card_faps.empty()) h += "</div>\n";
  if (!na_faps.empty()) {
    h += "<h3>Not applicable to this face</h3><ul class=\"na-list\">";
    for (int fap : na_faps) {
      std::set<std::string> reasons;
      if (const auto it = by_fap.find(fap); it != by_fap.end())
        for (const Check* c : it->second)
          if (!c->message.empty()) reasons.insert(c->message);
      if (const auto pit = plot_of.find(fap); pit != plot_of.end() && !pit->second->reason.empty())
        reasons.insert(pit->second->reason);
      std::string why;
      for (const std::string& r : reasons) why += (why.empty() ? "" : "; ") + r;
      h +=
          "<li><b>" + esc(fap_title(fap)) + "</b>" + (why.empty() ? "" : ": " + esc(why)) + "</li>";
    }
    h += "</ul>\n";
  }

  // Visemes and expressions, failures first.
  std::vector<const Picture*> high;
  for (const Picture& p : pictures)
    if (p.kind == "viseme" || p.kind == "expression") high.push_back(&p);
  std::stable_sort(high.begin(), high.end(),
                   [](const Picture* a, const Picture* b) { return !a->pass && b->pass; });
  if (!high.empty()) {
    h += "<h2 id=\"high-level\">Visemes and expressions</h2><div class=\"gallery\">";
    for (const Picture* p : high)
      h += figure(*p, p->label + (p->pass ? "" : " (FAIL)"), p->pass ? "" : "fail");
    h += "</div>\n";
  }

  // A table per group.
  h += "<h2 id=\"groups\">Checks by group</h2>\n";
  for (size_t i = 0; i < groups.size(); ++i) {
    const GroupInfo& g = groups[i];
    h += "<section id=\"" + group_anchor(i) + "\"><h3>" + esc(g.name) + " <span class=\"st " +
         (g.failed   ? "fail\">FAIL"
          : g.passed ? "pass\">pass"
                     : "na\">n/a") +
         "</span></h3>";
    h += std::string("<details") + (g.failed ? " open" : "") + "><summary>" +
         std::to_string(g.checks.size()) + " checks: " + std::to_string(g.passed) + " passed, " +
         std::to_string(g.failed) + " failed";
    if (g.na) h += ", " + std::to_string(g.na) + " not applicable";
    h += " (click a column to sort)</summary>";
    h += check_table(failures_first(g.checks), false);
    h += "</details></section>\n";
  }

  h += "<footer>Made by m4face check";
  if (!settings.footer.empty()) h += " \xC2\xB7 " + esc(settings.footer);
  h += ". Each picture shows the face with that FAP alone at the value shown (or the viseme or "
       "expression at full intensity); click one for the full size.</footer>\n";
  h += "</main><script>";
  h += kScript;
  h += "</script></body></html>\n";
  return h;
}

}  // namespace m4face::conformance
