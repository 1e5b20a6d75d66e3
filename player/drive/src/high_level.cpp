// The project's viseme and expression table, and FAP 1 / FAP 2 blending (spec §4).
//
// Scale of the numbers: lip and jaw FAPs are in MNS (1024 MNS = the mouth-nose distance,
// about 18 mm, so 100 MNS is about 1.8 mm), lip-corner stretches and tongue tip shift or
// thrust in MW (1024 = the mouth width, about 50 mm), eyebrows, cheek lift and nose in ENS
// (1024 = eye-nose distance, about 45 mm), eyelids in IRISD (1024 = iris diameter: a lid
// travelling 1024 closes the eye), cheek puff and brow squeeze in ES (1024 = eye
// separation, about 62 mm). The jaw FAP moves the chin and the lower lip rests on the jaw
// (docs/method.md §4, "Jaw and lower lip"): a lower-lip raise below lifts the lip from
// where the jaw put it; a lower-lip drop is from the neutral face, the jaw's share
// included, so it shows only where it goes further than the jaw carries the lip (about
// 1.3 x open_jaw at 2.3 on the default head).
#include "m4face/drive/high_level.h"

#include <algorithm>
#include <cassert>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <sstream>
#include <string_view>
#include <utility>

#include <nlohmann/json.hpp>

#include "m4face/base/json_error.h"
#include "m4face/base/read_file.h"

namespace m4face::drive {
namespace {

using Entry = std::initializer_list<std::pair<std::string_view, double>>;

FapValues make(Entry entry) {
  FapValues v;
  for (const auto& [name, value] : entry) {
    std::optional<int> f = fapu::fap_by_name(name);
    assert(f && *f >= 3);
    v.at(*f) = value;
  }
  return v;
}

HighLevelTable build() {
  HighLevelTable t;
  // The table is aligned by hand, one FAP group per row.
  // clang-format off
  // Visemes (spec §4.1). 0 sil: neutral, mouth at rest.
  // 1 PP (p, b, m): bilabial closure. Jaw at rest, both lips pressed together and slightly
  // rolled in (compression of orbicularis oris).
  t.visemes[1] = make({{"lower_t_midlip", 40}, {"raise_b_midlip", 40},
                       {"lower_t_lip_lm", 30}, {"lower_t_lip_rm", 30},
                       {"raise_b_lip_lm", 30}, {"raise_b_lip_rm", 30},
                       {"lower_t_midlip_o", 30}, {"raise_b_midlip_o", 40},
                       {"lower_t_lip_lm_o", 20}, {"lower_t_lip_rm_o", 20},
                       {"raise_b_lip_lm_o", 30}, {"raise_b_lip_rm_o", 30},
                       {"push_t_lip", -40}, {"push_b_lip", -40}});
  // 2 FF (f, v): labiodental. The jaw drops a little and the lower lip rises and draws
  // back under the upper incisors; the upper lip lifts slightly off the teeth.
  t.visemes[2] = make({{"open_jaw", 120}, {"raise_b_midlip", 150},
                       {"raise_b_lip_lm", 120}, {"raise_b_lip_rm", 120},
                       {"raise_b_midlip_o", 150}, {"raise_b_lip_lm_o", 120},
                       {"raise_b_lip_rm_o", 120}, {"push_b_lip", -250},
                       {"lower_t_midlip", -60}, {"lower_t_midlip_o", -60},
                       {"lower_t_lip_lm", -50}, {"lower_t_lip_rm", -50},
                       {"lower_t_lip_lm_o", -50}, {"lower_t_lip_rm_o", -50}});
  // 3 TH (think, that): dental. Jaw slightly open, tongue tip forward between the teeth.
  t.visemes[3] = make({{"open_jaw", 160}, {"thrust_tongue_tip", 250}, {"raise_tongue_tip", 60},
                       {"lower_t_midlip", -40}, {"lower_t_midlip_o", -40},
                       {"raise_b_midlip", -30}, {"raise_b_midlip_o", -30}});
  // 4 DD (t, d): alveolar stop. Jaw slightly open, tongue tip up against the ridge.
  t.visemes[4] = make({{"open_jaw", 150}, {"raise_tongue_tip", 300}, {"thrust_tongue_tip", 60},
                       {"lower_t_midlip", -30}, {"lower_t_midlip_o", -30}});
  // 5 kk (k, g): velar stop. The tongue body rises to the soft palate, the tip stays low.
  t.visemes[5] = make({{"open_jaw", 200}, {"raise_tongue", 250}, {"raise_tongue_tip", -60},
                       {"lower_t_midlip", -40}, {"lower_t_midlip_o", -40}});
  // 6 CH (tS, dZ, S): postalveolar. Lips rounded and protruded (both lips forward, corners
  // narrowed, a small opening), jaw nearly closed, tongue blade raised.
  t.visemes[6] = make({{"open_jaw", 120}, {"push_t_lip", 250}, {"push_b_lip", 250},
                       {"stretch_l_cornerlip", -80}, {"stretch_r_cornerlip", -80},
                       {"stretch_l_cornerlip_o", -80}, {"stretch_r_cornerlip_o", -80},
                       {"lower_t_midlip", -100}, {"lower_t_midlip_o", -100},
                       {"raise_b_midlip", -60}, {"raise_b_midlip_o", -60},
                       {"raise_tongue_tip", 200}, {"raise_tongue", 100}});
  // 7 SS (s, z): alveolar fricative. Teeth almost together, lips spread and parted to show
  // them, tongue tip raised behind the teeth.
  t.visemes[7] = make({{"open_jaw", 60}, {"stretch_l_cornerlip", 80}, {"stretch_r_cornerlip", 80},
                       {"stretch_l_cornerlip_o", 80}, {"stretch_r_cornerlip_o", 80},
                       {"lower_t_midlip", -60}, {"lower_t_midlip_o", -60},
                       {"raise_b_midlip", -60}, {"raise_b_midlip_o", -60},
                       {"raise_tongue_tip", 150}});
  // 8 nn (n, l): alveolar nasal and lateral. Jaw a little open, tongue tip up, lips relaxed.
  t.visemes[8] = make({{"open_jaw", 160}, {"raise_tongue_tip", 300},
                       {"lower_t_midlip", -20}, {"lower_t_midlip_o", -20}});
  // 9 RR (r): approximant with lip rounding (English r is labialised), tongue bunched up.
  t.visemes[9] = make({{"open_jaw", 150}, {"push_t_lip", 150}, {"push_b_lip", 150},
                       {"stretch_l_cornerlip", -60}, {"stretch_r_cornerlip", -60},
                       {"stretch_l_cornerlip_o", -60}, {"stretch_r_cornerlip_o", -60},
                       {"raise_tongue", 120}, {"raise_tongue_tip", 150}});
  // 10 aa (A: as in car): open back vowel. Jaw wide open, upper lip lifts a little,
  // corners relaxed, tongue low and back; the lower lip drops off the lower teeth beyond
  // where the jaw carries it (2.3 rides about 1.3 x open_jaw, its sides less): on the jaw
  // alone its sides' rim, rising toward the corners, hid the near half of the lower teeth
  // in three-quarter view. Its sides and outer middle only (a drop of -1400 at 2.8/2.9
  // alone made a W of the lip; 2.3 itself is the bilabial closure's, whose coarticulation
  // keeps a fiftieth of the vowel at the "m"). The outer middle 8.2 drops a little further
  // than its neighbours 8.7/8.8 (-1450 against -1300): level with them, the lower lip's
  // outline showed two dark notches between them (the skin under the lip folding where the
  // outline's curve turned).
  t.visemes[10] = make({{"open_jaw", 700}, {"lower_t_midlip", -100}, {"lower_t_midlip_o", -80},
                        {"lower_t_lip_lm", -60}, {"lower_t_lip_rm", -60},
                        {"lower_t_lip_lm_o", -50}, {"lower_t_lip_rm_o", -50},
                        {"stretch_l_cornerlip", 40}, {"stretch_r_cornerlip", 40},
                        {"raise_b_lip_lm", -1400}, {"raise_b_lip_rm", -1400},
                        {"raise_b_lip_lm_o", -1300}, {"raise_b_lip_rm_o", -1300},
                        {"raise_b_midlip_o", -1450},
                        {"raise_tongue", -100}});
  // 11 E (e as in bed): open-mid front vowel. Jaw half open, lips spread.
  t.visemes[11] = make({{"open_jaw", 350}, {"stretch_l_cornerlip", 100}, {"stretch_r_cornerlip", 100},
                        {"stretch_l_cornerlip_o", 100}, {"stretch_r_cornerlip_o", 100},
                        {"raise_l_cornerlip", 30}, {"raise_r_cornerlip", 30},
                        {"raise_l_cornerlip_o", 30}, {"raise_r_cornerlip_o", 30},
                        {"lower_t_midlip", -60}, {"lower_t_midlip_o", -60},
                        {"raise_tongue", 80}});
  // 12 ih (I as in tip): close front vowel. Jaw slightly open, lips spread more, corners
  // slightly up, tongue body high and front.
  t.visemes[12] = make({{"open_jaw", 200}, {"stretch_l_cornerlip", 140}, {"stretch_r_cornerlip", 140},
                        {"stretch_l_cornerlip_o", 140}, {"stretch_r_cornerlip_o", 140},
                        {"raise_l_cornerlip", 40}, {"raise_r_cornerlip", 40},
                        {"raise_l_cornerlip_o", 40}, {"raise_r_cornerlip_o", 40},
                        {"lower_t_midlip", -50}, {"lower_t_midlip_o", -50},
                        {"raise_tongue", 150}});
  // 13 oh (Q as in top): open back rounded vowel. Jaw well open, lips rounded (corners in,
  // a little forward).
  t.visemes[13] = make({{"open_jaw", 500}, {"stretch_l_cornerlip", -120}, {"stretch_r_cornerlip", -120},
                        {"stretch_l_cornerlip_o", -120}, {"stretch_r_cornerlip_o", -120},
                        {"push_t_lip", 150}, {"push_b_lip", 150},
                        {"lower_t_midlip", -60}, {"lower_t_midlip_o", -60},
                        {"raise_tongue", -60}});
  // 14 ou (U as in book): near-close back rounded vowel. Jaw slightly open, lips strongly
  // rounded and protruded around a small opening.
  t.visemes[14] = make({{"open_jaw", 250}, {"stretch_l_cornerlip", -200}, {"stretch_r_cornerlip", -200},
                        {"stretch_l_cornerlip_o", -200}, {"stretch_r_cornerlip_o", -200},
                        {"push_t_lip", 300}, {"push_b_lip", 300},
                        {"lower_t_midlip", -60}, {"lower_t_midlip_o", -60},
                        {"raise_b_midlip", 40}, {"raise_b_midlip_o", 40},
                        {"raise_tongue", 100}});

  // Expressions (spec §4.2 descriptions; FACS action units in brackets).
  // 1 joy: "eyebrows relaxed, mouth open, corners pulled back toward the ears". Lip
  // corners back and up (AU12), cheeks raised and lower lids pushed up (AU6, the
  // Duchenne smile), jaw a little open, upper lip lifted to show the teeth. The corners
  // more up than back (stretch 190 MW, raise 240 MNS): at 250 and 200 the mouth read wide
  // and flat, folded at the corners.
  t.expressions[1] = make({{"stretch_l_cornerlip", 190}, {"stretch_r_cornerlip", 190},
                           {"stretch_l_cornerlip_o", 190}, {"stretch_r_cornerlip_o", 190},
                           {"raise_l_cornerlip", 240}, {"raise_r_cornerlip", 240},
                           {"raise_l_cornerlip_o", 240}, {"raise_r_cornerlip_o", 240},
                           {"open_jaw", 200}, {"lower_t_midlip", -80}, {"lower_t_midlip_o", -80},
                           {"lift_l_cheek", 200}, {"lift_r_cheek", 200},
                           {"close_b_l_eyelid", 150}, {"close_b_r_eyelid", 150}});
  // 2 sadness: "inner eyebrows bent upward, eyes slightly closed, mouth relaxed". Inner
  // brows up and together (AU1+4), upper lids lowered, lip corners down (AU15), chin
  // raised (AU17). The middle of the brow follows the inner end part of the way and the
  // tail stays (240, 150, -20 ENS): at 250, 80, -60 the brows became straight slants
  // meeting in a sharp inverted V, the arch gone.
  t.expressions[2] = make({{"raise_l_i_eyebrow", 240}, {"raise_r_i_eyebrow", 240},
                           {"raise_l_m_eyebrow", 150}, {"raise_r_m_eyebrow", 150},
                           {"raise_l_o_eyebrow", -20}, {"raise_r_o_eyebrow", -20},
                           {"squeeze_l_eyebrow", 80}, {"squeeze_r_eyebrow", 80},
                           {"close_t_l_eyelid", 250}, {"close_t_r_eyelid", 250},
                           {"raise_l_cornerlip", -150}, {"raise_r_cornerlip", -150},
                           {"raise_l_cornerlip_o", -150}, {"raise_r_cornerlip_o", -150},
                           {"depress_chin", 150}, {"raise_b_midlip_o", 60}});
  // 3 anger: "inner eyebrows pulled downward and together, eyes wide open, lips pressed".
  // Brows lowered and drawn together (AU4), upper lids raised (AU5), lower lids tensed
  // (AU7), lips pressed (AU24), nostrils flared. The inner brows come down about 6 mm and
  // 5.8 mm toward the midline on the default head (ENS0 50 mm, ES0 59 mm): at -250 ENS and
  // 200 ES (12 mm each way, the inner ends 4 mm from the midline, 15 mm at rest) the brows
  // and the skin between them were torn and folded; at -170 and 80 (8 and 4.6 mm) the skin
  // over the nose bridge, pressed between the lowered brows and the raised upper lids,
  // showed a crease across it.
  t.expressions[3] = make({{"raise_l_i_eyebrow", -120}, {"raise_r_i_eyebrow", -120},
                           {"raise_l_m_eyebrow", -90}, {"raise_r_m_eyebrow", -90},
                           {"raise_l_o_eyebrow", -40}, {"raise_r_o_eyebrow", -40},
                           {"squeeze_l_eyebrow", 100}, {"squeeze_r_eyebrow", 100},
                           {"close_t_l_eyelid", -200}, {"close_t_r_eyelid", -200},
                           {"close_b_l_eyelid", 100}, {"close_b_r_eyelid", 100},
                           {"lower_t_midlip", 50}, {"raise_b_midlip", 50},
                           {"lower_t_midlip_o", 40}, {"raise_b_midlip_o", 40},
                           {"stretch_l_cornerlip", -40}, {"stretch_r_cornerlip", -40},
                           {"stretch_l_nose", 100}, {"stretch_r_nose", 100}});
  // 4 fear: "eyebrows raised and pulled together, inner eyebrows bent upward, eyes tense
  // and alert". AU1+2+4, upper lids raised (AU5), lips stretched sideways (AU20), jaw
  // dropped a little (AU26). The outer lip corners go down with the inner ones (-80 MNS):
  // the inner ones lowered alone opened a dark wedge at the upper lip's outer corners.
  t.expressions[4] = make({{"raise_l_i_eyebrow", 400}, {"raise_r_i_eyebrow", 400},
                           {"raise_l_m_eyebrow", 250}, {"raise_r_m_eyebrow", 250},
                           {"raise_l_o_eyebrow", 150}, {"raise_r_o_eyebrow", 150},
                           {"squeeze_l_eyebrow", 150}, {"squeeze_r_eyebrow", 150},
                           {"close_t_l_eyelid", -250}, {"close_t_r_eyelid", -250},
                           {"close_b_l_eyelid", 50}, {"close_b_r_eyelid", 50},
                           {"open_jaw", 250},
                           {"stretch_l_cornerlip", 150}, {"stretch_r_cornerlip", 150},
                           {"stretch_l_cornerlip_o", 150}, {"stretch_r_cornerlip_o", 150},
                           {"raise_l_cornerlip", -80}, {"raise_r_cornerlip", -80},
                           {"raise_l_cornerlip_o", -80}, {"raise_r_cornerlip_o", -80}});
  // 5 disgust: "eyebrows and eyelids relaxed, upper lip raised and curled, often
  // asymmetrically". Upper lip raiser (AU10, stronger on the face's left), nose wrinkle
  // (AU9: nose tip up, nostrils wider), cheeks up, brows slightly lowered.
  t.expressions[5] = make({{"lower_t_midlip", -200}, {"lower_t_midlip_o", -250},
                           {"lower_t_lip_lm", -200}, {"lower_t_lip_rm", -140},
                           {"lower_t_lip_lm_o", -250}, {"lower_t_lip_rm_o", -170},
                           {"raise_l_cornerlip", -80}, {"raise_r_cornerlip", -80},
                           {"raise_b_midlip", -60}, {"raise_b_midlip_o", -40},
                           {"raise_nose", 150}, {"stretch_l_nose", 100}, {"stretch_r_nose", 100},
                           {"lift_l_cheek", 150}, {"lift_r_cheek", 120},
                           {"close_b_l_eyelid", 100}, {"close_b_r_eyelid", 100},
                           {"raise_l_i_eyebrow", -100}, {"raise_r_i_eyebrow", -100}});
  // 6 surprise: "eyebrows raised, upper eyelids wide open, the lower relaxed, jaw opened".
  // AU1+2, AU5, AU26 (jaw drop with relaxed lips). The brows raised alike along their
  // length (280, 280, 260 ENS): raised less at the outer ends (220) they bent into thin
  // arcs.
  t.expressions[6] = make({{"raise_l_i_eyebrow", 280}, {"raise_r_i_eyebrow", 280},
                           {"raise_l_m_eyebrow", 280}, {"raise_r_m_eyebrow", 280},
                           {"raise_l_o_eyebrow", 260}, {"raise_r_o_eyebrow", 260},
                           {"close_t_l_eyelid", -300}, {"close_t_r_eyelid", -300},
                           {"open_jaw", 600}, {"lower_t_midlip", -60}, {"lower_t_midlip_o", -60},
                           {"stretch_l_cornerlip", -50}, {"stretch_r_cornerlip", -50},
                           {"stretch_l_cornerlip_o", -50}, {"stretch_r_cornerlip_o", -50}});
  // clang-format on
  return t;
}

std::optional<int> parse_int(std::string_view s) {
  int v = 0;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || p != s.data() + s.size()) return std::nullopt;
  return v;
}

template <class Infos>
std::optional<int> find_entry(const Infos& infos, std::string_view key) {
  if (std::optional<int> n = parse_int(key)) {
    if (*n >= 0 && *n < static_cast<int>(infos.size())) return *n;
    return std::nullopt;
  }
  for (const auto& info : infos)
    if (info.name == key) return info.number;
  return std::nullopt;
}

Error json_error(ErrorKind kind, std::string message, const std::string& file, std::string item) {
  Location where;
  where.file = file;
  where.item = std::move(item);
  return make_error(kind, std::move(message), std::move(where));
}

template <class Infos, size_t N>
Status apply_section(const nlohmann::json& section, const char* section_name, const Infos& infos,
                     std::array<FapValues, N>& entries, const std::string& file) {
  if (!section.is_object())
    return json_error(ErrorKind::kSyntax, "expected an object", file, section_name);
  for (const auto& [key, faps] : section.items()) {
    std::string item = std::string(section_name) + "." + key;
    std::optional<int> index = find_entry(infos, key);
    if (!index)
      return json_error(ErrorKind::kInvalid,
                        std::string("unknown ") + section_name + " entry (expected a name or 0.." +
                            std::to_string(N - 1) + ")",
                        file, item);
    if (!faps.is_object())
      return json_error(ErrorKind::kSyntax, "expected an object of FAP values", file, item);
    FapValues values;
    for (const auto& [fap_key, value] : faps.items()) {
      std::string fap_item = item + "." + fap_key;
      std::optional<int> f = fapu::fap_by_name(fap_key);
      if (!f) f = parse_int(fap_key);
      if (!f || *f < 3 || *f > fapu::kNumFaps)
        return json_error(ErrorKind::kInvalid, "unknown FAP (expected a FAP name or 3..68)", file,
                          fap_item);
      if (!value.is_number())
        return json_error(ErrorKind::kSyntax, "expected a number (FAP units)", file, fap_item);
      double v = value.template get<double>();
      if (!std::isfinite(v) || std::abs(v) > 100000)
        return json_error(ErrorKind::kOutOfRange, "value outside -100000..100000", file, fap_item);
      values.at(*f) = v;
    }
    entries[static_cast<size_t>(*index)] = values;
  }
  return {};
}

}  // namespace

const HighLevelTable& HighLevelTable::standard() {
  static const HighLevelTable table = build();
  return table;
}

namespace {

Error json_syntax_error(const std::string& text, const std::string& file) {
  return m4face::json_syntax_error<nlohmann::json>(text, file);  // base/json_error.h
}

}  // namespace

Result<HighLevelTable> parse_high_level_overrides(const std::string& json_text,
                                                  const HighLevelTable& base,
                                                  const std::string& file) {
  nlohmann::json doc = nlohmann::json::parse(json_text, nullptr, false);
  if (doc.is_discarded()) return json_syntax_error(json_text, file);
  if (!doc.is_object())
    return json_error(ErrorKind::kSyntax, "expected a JSON object at the top level", file, "");
  HighLevelTable table = base;
  for (const auto& [key, section] : doc.items()) {
    Status s;
    if (key == "visemes")
      s = apply_section(section, "visemes", fapu::visemes(), table.visemes, file);
    else if (key == "expressions")
      s = apply_section(section, "expressions", fapu::expressions(), table.expressions, file);
    else
      return json_error(ErrorKind::kInvalid,
                        "unknown member (expected \"visemes\" or \"expressions\")", file, key);
    if (!s) return s.error();
  }
  return table;
}

Result<HighLevelTable> load_high_level_overrides(const std::string& path,
                                                 const HighLevelTable& base) {
  // Checked before reading: a regular file (not /dev/zero or a FIFO) of bounded size.
  auto text = read_regular_file(path, kMaxOverridesBytes, "viseme and expression file");
  if (!text.ok()) return text.error();
  return parse_high_level_overrides(*text, base, path);
}

namespace {
int clamp_count(int32_t v, int hi, bool& clamped) {
  if (v < 0 || v > hi) {
    clamped = true;
    return v < 0 ? 0 : hi;
  }
  return v;
}
int select_or_neutral(int32_t s, int count, bool& clamped) {
  if (s < 0 || s >= count) {
    clamped = true;
    return 0;
  }
  return s;
}
void add_scaled(const FapValues& src, double k, FapValues& out) {
  if (k == 0) return;
  for (size_t i = 0; i < out.value.size(); ++i) out.value[i] += k * src.value[i];
}
}  // namespace

bool add_viseme(const HighLevelTable& table, const codec::Viseme& v, FapValues& out) {
  bool clamped = false;
  int s1 = select_or_neutral(v.select1, fapu::kNumVisemes, clamped);
  int s2 = select_or_neutral(v.select2, fapu::kNumVisemes, clamped);
  double w = clamp_count(v.blend, 63, clamped) / 63.0;
  add_scaled(table.visemes[s1], w, out);
  add_scaled(table.visemes[s2], 1 - w, out);
  return !clamped;
}

bool add_expression(const HighLevelTable& table, const codec::Expression& e, FapValues& out) {
  bool clamped = false;
  int s1 = select_or_neutral(e.select1, fapu::kNumExpressions, clamped);
  int s2 = select_or_neutral(e.select2, fapu::kNumExpressions, clamped);
  add_scaled(table.expressions[s1], clamp_count(e.intensity1, 63, clamped) / 63.0, out);
  add_scaled(table.expressions[s2], clamp_count(e.intensity2, 63, clamped) / 63.0, out);
  return !clamped;
}

}  // namespace m4face::drive
