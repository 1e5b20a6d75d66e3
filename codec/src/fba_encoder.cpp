// FBA object encoder, predictive mode: docs/formats.md §6, the mirror
// of fba_decoder.cpp (write_* for parse_*). Choices on [M] items: fba_syntax.h.
//
// Min/max choice (issue: look ahead, or force intra frames): both, in this order. Frames
// are buffered from one intra plane to the next (at most intra_every, so memory is
// bounded); the intra min/max are computed from the intra frame and the predictive
// min/max from every closed-loop difference of the buffered segment, so nothing can fall
// outside them. A frame whose difference would not fit even the widest predictive range
// (k = 31, i.e. 1860 / fap_quant levels) is coded as a new intra plane instead.
//
// Interpolated pairs (FbaEncoderSettings::interpolate_pairs): when a segment is emitted,
// FAPs 68 down to 3 with a left/right counterpart (and, with interpolate_inner_outer, an
// inner/outer lip counterpart) are tried (so the right FAP of a pair and the outer lip
// go); a FAP is left out
// (fap_mask_type 2, bit '0') when the decoder's §7.1 fill (fba_syntax.h choice 12), simulated on
// the segment's mask, copies into it a counterpart whose reconstructed value is within its
// tolerance in every frame of the segment, and the fill changes nothing else: every other
// untransmitted FAP is filled exactly when fba_decoded_frame fills it, from a value within its
// tolerance. The fill depends on the mask only, so one simulation per candidate decides for all
// frames. Leaving a FAP out saves its four 5-bit min/max fields (20 bits) and its symbols, more
// than the mask bits a type 3 group then needs (at most 16).
#include <cmath>
#include <cstdio>

#include "fba_syntax.h"
#include "m4face/codec/fba.h"

namespace m4face::codec {
namespace {

using namespace fba;

struct FrameRateCode {
  uint32_t frame_rate = 0;  // 8 bits
  uint32_t seconds = 0;     // 4 bits, sixteenths
  bool offset = false;      // frequency_offset: times 1000/1001
  double rate = 0;
};

// The representation of `fps` closest to it; none if off by more than 0.1 %.
Result<FrameRateCode> code_frame_rate(double fps) {
  FrameRateCode best;
  double best_err = INFINITY;
  for (bool offset : {false, true}) {
    const double factor = offset ? 1000.0 / 1001.0 : 1.0;
    const long r16 = std::lround(fps / factor * 16.0);
    if (r16 < 1 || r16 > kMaxFrameRate16) continue;
    const double rate = (r16 / 16 + (r16 % 16) / 16.0) * factor;
    const double err = std::fabs(rate - fps);
    if (err < best_err - 1e-12) {
      best_err = err;
      best = {static_cast<uint32_t>(r16 / 16), static_cast<uint32_t>(r16 % 16), offset, rate};
    }
  }
  if (!(best_err <= 1e-3 * fps)) {
    return make_error(ErrorKind::kUsage,
                      "frame rate " + std::to_string(fps) +
                          " fps cannot be coded (frame_rate + sixteenths, optionally times "
                          "1000/1001, up to 255.9375)");
  }
  return best;
}

// One buffered frame: the quantised level (intra) or difference level (predictive) of
// every transmitted slot.
struct Planned {
  std::array<int32_t, kNumSlots> level{};
  std::array<int32_t, fapu::kNumFaps> value{};  // the input values (FAP units)
  bool viseme_def = false, init_face = false, expression_def = false;
  int64_t frame_number = 0;
  double time_s = 0;
};

class EncoderImpl final : public FbaEncoder {
 public:
  EncoderImpl(const FbaEncoderSettings& settings, OutputSink& sink, FrameRateCode rate)
      : settings_(settings), sink_(sink), rate_(rate) {
    segment_.reserve(static_cast<size_t>(settings.intra_every));
    if (settings.interpolate_pairs) recon_.reserve(static_cast<size_t>(settings.intra_every));
    w_.put_bits(kFbaObjectStartCode, 32);
  }
  Status encode(const FapFrame& frame) override;
  Status finish() override;

 private:
  Error frame_error(ErrorKind kind, const FapFrame& f, const std::string& what) const {
    return make_error(kind, "frame " + std::to_string(f.frame_number) + ": " + what);
  }
  Status validate(const FapFrame& f) const;
  std::array<bool, kNumSlots> transmitted(const std::array<FapMask, fapu::kNumFaps>& m) const;
  Status plan_intra(const FapFrame& f, Planned& p);
  bool plan_predictive(const FapFrame& f, Planned& p);
  Status emit_segment(int64_t next_frame_number);
  void choose_interpolated();
  bool fill_matches(const std::array<FapMask, fapu::kNumFaps>& coded,
                    const std::array<int, fapu::kNumFaps>& base, bool lr_only) const;
  void write_next_start_code();
  void write_plane_header(const Planned& p, bool intra, int64_t skip);
  void write_intra_plane_data();
  void write_segments(const Planned& p, bool intra, const Ranges& r);
  Status send();

  FbaEncoderSettings settings_;
  OutputSink& sink_;
  FrameRateCode rate_;
  BitWriter w_;
  ArithEncoder ac_;
  ModelSet models_;
  std::vector<Planned> segment_;
  std::array<FapMask, fapu::kNumFaps> mask_{};  // the input's coded mask (fba_coded_mask)
  std::array<bool, kNumSlots> sent_{};
  // The emitted segment's mask (interpolated pairs marked kInterpolate) and its slots.
  std::array<FapMask, fapu::kNumFaps> seg_mask_{};
  std::array<bool, kNumSlots> seg_sent_{};
  std::vector<std::array<int32_t, fapu::kNumFaps>> recon_;  // per segment frame, FAP units
  std::array<int64_t, kNumSlots> rec_{};                    // reconstructed values while planning
  std::array<int64_t, kNumSlots> value_{};                  // scratch: this frame's values per slot
  bool have_last_ = false;
  int64_t last_frame_number_ = 0;
  bool finished_ = false;
  int64_t planes_ = 0;
};

Status EncoderImpl::validate(const FapFrame& f) const {
  if (have_last_ && f.frame_number <= last_frame_number_) {
    return frame_error(
        ErrorKind::kInvalid, f,
        "frame numbers must increase (previous " + std::to_string(last_frame_number_) + ")");
  }
  auto check = [&](int32_t v, int max, const char* name) -> Status {
    if (v < 0 || v > max) {
      return frame_error(
          ErrorKind::kOutOfRange, f,
          std::string(name) + " " + std::to_string(v) + " is outside 0.." + std::to_string(max));
    }
    return {};
  };
  if (f.mask[0] == FapMask::kPresent) {
    if (Status s = check(f.viseme.select1, kVisemeSelectMax, "viseme_select1"); !s) return s;
    if (Status s = check(f.viseme.select2, kVisemeSelectMax, "viseme_select2"); !s) return s;
    if (Status s = check(f.viseme.blend, kHighLevelMax, "viseme_blend"); !s) return s;
  }
  if (f.mask[1] == FapMask::kPresent) {
    const Expression& e = f.expression;
    if (Status s = check(e.select1, kExpressionSelectMax, "expression_select1"); !s) return s;
    if (Status s = check(e.intensity1, kHighLevelMax, "expression_intensity1"); !s) return s;
    if (Status s = check(e.select2, kExpressionSelectMax, "expression_select2"); !s) return s;
    if (Status s = check(e.intensity2, kHighLevelMax, "expression_intensity2"); !s) return s;
  }
  if (settings_.time_codes && !(f.time_s >= 0 && f.time_s < 32 * 3600.0)) {
    return frame_error(
        ErrorKind::kOutOfRange, f,
        "time " + std::to_string(f.time_s) + " s cannot be written as a time code (0 .. 31:59:59)");
  }
  return {};
}

std::array<bool, kNumSlots> EncoderImpl::transmitted(
    const std::array<FapMask, fapu::kNumFaps>& m) const {
  std::array<bool, kNumSlots> t{};
  for (int s = 0; s < 3; ++s) t[static_cast<size_t>(s)] = m[0] == FapMask::kPresent;
  for (int s = 3; s < 7; ++s) t[static_cast<size_t>(s)] = m[1] == FapMask::kPresent;
  for (int fap = 3; fap <= fapu::kNumFaps; ++fap)
    t[static_cast<size_t>(slot_of_fap(fap))] = m[static_cast<size_t>(fap - 1)] == FapMask::kPresent;
  return t;
}

void load_values(const FapFrame& f, std::array<int64_t, kNumSlots>& v) {
  v[kSlotVisemeSelect1] = f.viseme.select1;
  v[kSlotVisemeSelect2] = f.viseme.select2;
  v[kSlotVisemeBlend] = f.viseme.blend;
  v[kSlotExprSelect1] = f.expression.select1;
  v[kSlotExprIntensity1] = f.expression.intensity1;
  v[kSlotExprSelect2] = f.expression.select2;
  v[kSlotExprIntensity2] = f.expression.intensity2;
  for (int fap = 3; fap <= fapu::kNumFaps; ++fap)
    v[static_cast<size_t>(slot_of_fap(fap))] = f.value[static_cast<size_t>(fap - 1)];
}

void copy_flags(const FapFrame& f, Planned& p) {
  p.value = f.value;
  p.viseme_def = f.viseme.def;
  p.init_face = f.expression.init_face;
  p.expression_def = f.expression.def;
  p.frame_number = f.frame_number;
  p.time_s = f.time_s;
}

Status EncoderImpl::plan_intra(const FapFrame& f, Planned& p) {
  const int fq = settings_.fap_quant;
  load_values(f, value_);
  for (int s = 0; s < kNumSlots; ++s) {
    const size_t i = static_cast<size_t>(s);
    if (!sent_[i]) continue;
    const int64_t step = slot_step(s, fq);
    const int64_t max = s < 7 ? sub_field_max(s, fq) : range_from_k(kMaxRangeK, fq);
    int64_t level = 0;
    if (!quantise_into(value_[i], step, s < 7 ? 0 : -max, max, level)) {
      const int fap = s < 7 ? (s < 3 ? 1 : 2) : s - 4;
      return frame_error(ErrorKind::kOutOfRange, f,
                         "FAP " + std::to_string(fap) + " value " + std::to_string(value_[i]) +
                             " cannot be coded at fap_quant " + std::to_string(fq) +
                             " (largest magnitude " +
                             std::to_string(dequantise(max, step) + step / 2) + ")");
    }
    p.level[i] = static_cast<int32_t>(level);
    rec_[i] = dequantise(level, step);
  }
  copy_flags(f, p);
  return {};
}

bool EncoderImpl::plan_predictive(const FapFrame& f, Planned& p) {
  const int fq = settings_.fap_quant;
  load_values(f, value_);
  std::array<int64_t, kNumSlots> rec = rec_;
  for (int s = 0; s < kNumSlots; ++s) {
    const size_t i = static_cast<size_t>(s);
    if (!sent_[i]) continue;
    const int64_t step = slot_step(s, fq);
    const int64_t max = s < 7 ? sub_field_max(s, fq) : range_from_k(kMaxRangeK, fq);
    int64_t level = 0;
    if (!quantise_into(value_[i] - rec[i], step, -max, max, level)) return false;
    p.level[i] = static_cast<int32_t>(level);
    rec[i] += dequantise(level, step);
  }
  rec_ = rec;
  copy_flags(f, p);
  return true;
}

Status EncoderImpl::encode(const FapFrame& f) {
  if (finished_) return make_error(ErrorKind::kUsage, "encode() after finish()");
  if (Status s = validate(f); !s) return s;
  const std::array<FapMask, fapu::kNumFaps> mask = fba_coded_mask(f.mask);
  if (!segment_.empty() &&
      (mask != mask_ || static_cast<int>(segment_.size()) >= settings_.intra_every)) {
    if (Status s = emit_segment(f.frame_number); !s) return s;
  }
  Planned p;
  if (!segment_.empty() && !plan_predictive(f, p)) {
    if (Status s = emit_segment(f.frame_number); !s) return s;
  }
  if (segment_.empty()) {
    mask_ = mask;
    sent_ = transmitted(mask_);
    if (Status s = plan_intra(f, p); !s) return s;
  }
  segment_.push_back(p);
  have_last_ = true;
  last_frame_number_ = f.frame_number;
  return {};
}

Status EncoderImpl::finish() {
  if (finished_) return make_error(ErrorKind::kUsage, "finish() called twice");
  finished_ = true;
  if (!segment_.empty()) {
    if (Status s = emit_segment(-1); !s) return s;
  }
  if (!have_last_) {
    // No plane carries the frame rate: say it in user data, so an empty stream keeps it.
    char text[64];
    std::snprintf(text, sizeof text, "m4face frame_rate=%.17g", rate_.rate);
    w_.put_bits(kUserDataStartCode, 32);  // byte aligned: right after the object start code
    for (const char* c = text; *c; ++c) w_.put_bits(static_cast<uint8_t>(*c), 8);
  }
  write_next_start_code();
  w_.put_bits(kFbaEndCode, 32);
  return send();
}

Status EncoderImpl::send() {
  if (w_.bytes().empty()) return {};
  Status s = sink_.write(w_.bytes());
  w_.drop_whole_bytes();
  return s;
}

// next_start_code(): '0' then '1's up to the byte boundary; 0x7F when aligned (spec §6.1).
void EncoderImpl::write_next_start_code() {
  if (w_.byte_aligned()) {
    w_.put_bits(0x7F, 8);
    return;
  }
  const int pad = static_cast<int>(8 - (w_.bit_pos() & 7));
  w_.put_bits((1u << (pad - 1)) - 1, pad);
}

// Smallest 5-bit k with range_from_k(k) >= need (need >= 0 and codable by construction).
int range_k(int64_t need, int fq) {
  int k = 0;
  while (k < kMaxRangeK && range_from_k(k, fq) < need) ++k;
  return k;
}

Status EncoderImpl::emit_segment(int64_t next_frame_number) {
  const int fq = settings_.fap_quant;
  choose_interpolated();
  Ranges r;
  std::array<int, kNumSlots> k_imax{}, k_imin{}, k_pmax{}, k_pmin{};
  for (int s = 0; s < kNumSlots; ++s) {
    const size_t i = static_cast<size_t>(s);
    if (s < 7) {
      const int32_t m = sub_field_max(s, fq);
      r.imin[i] = 0;
      r.imax[i] = m;
      r.pmin[i] = -m;
      r.pmax[i] = m;
      continue;
    }
    if (!seg_sent_[i]) continue;
    int64_t pmax = 0, pmin = 0;
    for (size_t f = 1; f < segment_.size(); ++f) {
      pmax = std::max<int64_t>(pmax, segment_[f].level[i]);
      pmin = std::min<int64_t>(pmin, segment_[f].level[i]);
    }
    const int64_t l0 = segment_[0].level[i];
    k_imax[i] = range_k(std::max<int64_t>(l0, 0), fq);
    k_imin[i] = range_k(std::max<int64_t>(-l0, 0), fq);
    k_pmax[i] = range_k(pmax, fq);
    k_pmin[i] = range_k(-pmin, fq);
    r.imax[i] = range_from_k(k_imax[i], fq);
    r.imin[i] = -range_from_k(k_imin[i], fq);
    r.pmax[i] = range_from_k(k_pmax[i], fq);
    r.pmin[i] = -range_from_k(k_pmin[i], fq);
  }
  models_.build(r);
  for (size_t f = 0; f < segment_.size(); ++f) {
    const Planned& p = segment_[f];
    const int64_t next = f + 1 < segment_.size() ? segment_[f + 1].frame_number : next_frame_number;
    const int64_t skip = next < 0 ? 0 : next - p.frame_number - 1;
    const bool intra = f == 0;
    // With seek_points, a plane start code marks intra planes for seeking; the first
    // plane needs none (it follows the object start code).
    if (intra && planes_ > 0 && settings_.seek_points) {
      write_next_start_code();
      w_.put_bits(kFbaPlaneStartCode, 32);
    }
    ++planes_;
    write_plane_header(p, intra, skip);
    if (intra) {
      write_intra_plane_data();
      // decode_new_minmax (spec §6.3): the four flags were written as 1.
      for (const auto* ks : {&k_imax, &k_imin, &k_pmax, &k_pmin}) {
        for (int g = 1; g < fapu::kNumGroups; ++g) {
          for (int fap = kGroupFirst[g]; fap < kGroupFirst[g + 1]; ++fap) {
            if (((fap - kGroupFirst[g]) & 3) == 0) w_.put_bit(true);
            const size_t i = static_cast<size_t>(slot_of_fap(fap));
            if (seg_sent_[i]) w_.put_bits(static_cast<uint32_t>((*ks)[i]), 5);
          }
        }
      }
    }
    write_segments(p, intra, r);
    if (Status s = send(); !s) return s;
  }
  segment_.clear();
  return {};
}

// For each FAP 3..68 not kPresent in `mask`, the FAP whose value the decoder's §7.1 fill
// copies into it (following chains), or 0 when it stays untransmitted.
// With lr_only, the fill of a reference decoder instead (left/right pairs only, spec §7.1
// [V-faps] interpolateLR), restricted to kInterpolate FAPs as the m4face decoder's.
std::array<int, fapu::kNumFaps> fill_sources(const std::array<FapMask, fapu::kNumFaps>& mask,
                                             bool lr_only = false) {
  FapFrame sim;
  sim.mask = mask;
  for (int fap = 3; fap <= fapu::kNumFaps; ++fap) sim.value[static_cast<size_t>(fap - 1)] = fap;
  if (lr_only) {
    InterpolationSettings lr;
    lr.inner_outer_lips = false;
    interpolate_faps(sim, lr);
  } else {
    fill_interpolated(sim);
  }
  std::array<int, fapu::kNumFaps> src{};
  for (int fap = 3; fap <= fapu::kNumFaps; ++fap) {
    const size_t i = static_cast<size_t>(fap - 1);
    if (mask[i] != FapMask::kPresent && sim.mask[i] == FapMask::kPresent) src[i] = sim.value[i];
  }
  return src;
}

// True when decoding the segment with mask `coded` gives back what fba_decoded_frame
// promises: a left-out FAP (kPresent in mask_) within its tolerance of its input value;
// any other untransmitted FAP filled exactly where `base` (the fill under mask_) fills
// it, within tolerance of the value that fill copies.
bool EncoderImpl::fill_matches(const std::array<FapMask, fapu::kNumFaps>& coded,
                               const std::array<int, fapu::kNumFaps>& base, bool lr_only) const {
  const std::array<int, fapu::kNumFaps> src = fill_sources(coded, lr_only);
  for (int fap = 3; fap <= fapu::kNumFaps; ++fap) {
    const size_t i = static_cast<size_t>(fap - 1);
    if (coded[i] == FapMask::kPresent) continue;
    const int want = mask_[i] == FapMask::kPresent ? fap : base[i];
    if ((src[i] != 0) != (want != 0)) return false;
    if (want == 0) continue;
    const int64_t tol = fba_tolerance(fap, settings_.fap_quant);
    const size_t from = static_cast<size_t>(src[i] - 1), expect = static_cast<size_t>(want - 1);
    for (size_t t = 0; t < segment_.size(); ++t)
      if (std::abs(int64_t{recon_[t][from]} - segment_[t].value[expect]) > tol) return false;
  }
  return true;
}

// Sets seg_mask_ and seg_sent_: mask_ with the interpolated pairs left out (see the top).
void EncoderImpl::choose_interpolated() {
  seg_mask_ = mask_;
  seg_sent_ = sent_;
  if (!settings_.interpolate_pairs) return;
  // Reconstructed values, as the decoder computes them (closed loop).
  recon_.resize(segment_.size());
  for (size_t t = 0; t < segment_.size(); ++t) {
    for (int fap = 3; fap <= fapu::kNumFaps; ++fap) {
      const size_t s = static_cast<size_t>(slot_of_fap(fap)), i = static_cast<size_t>(fap - 1);
      if (!sent_[s]) continue;
      const int64_t d =
          dequantise(segment_[t].level[s], slot_step(static_cast<int>(s), settings_.fap_quant));
      recon_[t][i] = static_cast<int32_t>(t == 0 ? d : recon_[t - 1][i] + d);
    }
  }
  const std::array<int, fapu::kNumFaps> base = fill_sources(mask_);
  // Without interpolate_inner_outer, a left-out FAP must also come back in a reference
  // decoder, which fills left/right pairs only (not 53 from inner 6 when 54 is left out).
  const bool lr_too = !settings_.interpolate_inner_outer;
  const std::array<int, fapu::kNumFaps> base_lr = fill_sources(mask_, true);
  std::array<FapMask, fapu::kNumFaps> drop = mask_;
  for (int fap = fapu::kNumFaps; fap >= 3; --fap) {
    const size_t i = static_cast<size_t>(fap - 1);
    // Reference decoders fill left/right pairs only; inner/outer lips are opt-in.
    const bool candidate = fapu::lr_counterpart(fap) != 0 ||
                           (settings_.interpolate_inner_outer && fapu::lip_counterpart(fap) != 0);
    if (mask_[i] != FapMask::kPresent || !candidate) continue;
    std::array<FapMask, fapu::kNumFaps> trial = drop;
    trial[i] = FapMask::kInterpolate;
    const std::array<FapMask, fapu::kNumFaps> coded = fba_coded_mask(trial);
    if (fill_matches(coded, base, false) && (!lr_too || fill_matches(coded, base_lr, true)))
      drop = trial;
  }
  seg_mask_ = fba_coded_mask(drop);
  seg_sent_ = transmitted(seg_mask_);
}

// fba_object_plane_header (spec §6.2); FAP part only (paramset mask 01).
void EncoderImpl::write_plane_header(const Planned& p, bool intra, int64_t skip) {
  w_.put_bit(intra);
  w_.put_bits(1, 2);
  if (intra) {
    w_.put_bit(true);
    w_.put_bits(rate_.frame_rate, 8);
    w_.put_bits(rate_.seconds, 4);
    w_.put_bit(rate_.offset);
    w_.put_bit(settings_.time_codes);
    if (settings_.time_codes) {
      const int64_t t = static_cast<int64_t>(std::floor(p.time_s));
      w_.put_bits(static_cast<uint32_t>(t / 3600), 5);
      w_.put_bits(static_cast<uint32_t>(t / 60 % 60), 6);
      w_.put_bit(true);
      w_.put_bits(static_cast<uint32_t>(t % 60), 6);
    }
  }
  // Frames skipped after this one: [M] choice 2 in fba_syntax.h.
  w_.put_bit(skip > 0);
  if (skip > 0) {
    int64_t left = skip;
    while (left >= 15) {
      w_.put_bits(15, 4);
      left -= 15;
    }
    w_.put_bits(static_cast<uint32_t>(left), 4);
  }
}

// fba_object_plane_data up to decode_new_minmax (spec §6.2).
void EncoderImpl::write_intra_plane_data() {
  w_.put_bits(static_cast<uint32_t>(settings_.fap_quant), 5);
  for (int g = 0; g < fapu::kNumGroups; ++g) {
    bool all = true, none = true, interpolate = false;
    for (int fap = kGroupFirst[g]; fap < kGroupFirst[g + 1]; ++fap) {
      const FapMask m = seg_mask_[static_cast<size_t>(fap - 1)];
      all = all && m == FapMask::kPresent;
      none = none && m == FapMask::kAbsent;
      interpolate = interpolate || m == FapMask::kInterpolate;
    }
    w_.put_bit(true);  // marker
    const uint32_t type = all ? 3 : none ? 0 : interpolate ? 2 : 1;
    w_.put_bits(type, 2);
    if (type == 1 || type == 2) {
      for (int fap = kGroupFirst[g]; fap < kGroupFirst[g + 1]; ++fap)
        w_.put_bit(seg_mask_[static_cast<size_t>(fap - 1)] == FapMask::kPresent);
    }
  }
  w_.put_bit(settings_.gender);
  w_.put_bit(false);    // fba_object_coding_type 0: predictive (1 bit: [M] choice 1)
  w_.put_bits(0xF, 4);  // is_i_new_max, is_i_new_min, is_p_new_max, is_p_new_min
}

// code_ifap / code_pfap (spec §6.4): three segments, each ended by a flush (spec §6.5).
void EncoderImpl::write_segments(const Planned& p, bool intra, const Ranges& r) {
  auto code_slot = [&](int s) {
    const size_t i = static_cast<size_t>(s);
    const int sym = p.level[i] - (intra ? r.imin[i] : r.pmin[i]);
    ArithModel& model = intra ? models_.intra[i] : models_.pred[i];
    ac_.encode(sym, model, w_);
    if (!intra) model.update(sym);
  };
  if (seg_mask_[0] == FapMask::kPresent) {
    ac_.reset();
    for (int s : {kSlotVisemeSelect1, kSlotVisemeSelect2, kSlotVisemeBlend}) code_slot(s);
    ac_.flush(w_);
    w_.put_bit(p.viseme_def);
  }
  if (seg_mask_[1] == FapMask::kPresent) {
    ac_.reset();
    for (int s : {kSlotExprSelect1, kSlotExprIntensity1, kSlotExprSelect2, kSlotExprIntensity2})
      code_slot(s);
    ac_.flush(w_);
    w_.put_bit(p.init_face);
    w_.put_bit(p.expression_def);
  }
  ac_.reset();
  for (int fap = 3; fap <= fapu::kNumFaps; ++fap)
    if (seg_sent_[static_cast<size_t>(slot_of_fap(fap))]) code_slot(slot_of_fap(fap));
  ac_.flush(w_);
}

}  // namespace

Result<std::unique_ptr<FbaEncoder>> FbaEncoder::create(const FbaEncoderSettings& settings,
                                                       OutputSink& sink) {
  if (settings.fap_quant < 0 || settings.fap_quant > kMaxQuant) {
    return make_error(ErrorKind::kUsage,
                      "fap_quant " + std::to_string(settings.fap_quant) + " is outside 0..31");
  }
  if (settings.intra_every < 1 || settings.intra_every > 4096) {
    return make_error(ErrorKind::kUsage, "intra_every " + std::to_string(settings.intra_every) +
                                             " is outside 1..4096");
  }
  if (settings.interpolate_inner_outer && !settings.interpolate_pairs) {
    return make_error(ErrorKind::kUsage,
                      "interpolate_inner_outer needs interpolate_pairs (inner/outer lip pairs "
                      "are interpolated pairs)");
  }
  Result<FrameRateCode> rate = code_frame_rate(settings.fps);
  if (!rate) return rate.error();
  return std::unique_ptr<FbaEncoder>(new EncoderImpl(settings, sink, *rate));
}

}  // namespace m4face::codec
