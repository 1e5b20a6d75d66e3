// A talking head's FAP stream from phoneme times: the mouth from coarticulated visemes
// (coarticulation.h), an expression held under the speech, and, unless told to keep
// still, what makes a face look alive: blinks, small head motion and eye saccades.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "m4face/codec/fap_frame.h"
#include "m4face/drive/high_level.h"
#include "m4face/fapu/result.h"
#include "m4face/speech/phoneme_timeline.h"

namespace m4face::speech {

struct AnimationSettings {
  double fps = 25;
  // Blinks (about 17 a minute at irregular intervals, never closer than 1.2 s), head
  // motion (a slow sway of about 1-2 degrees in pitch, yaw and roll) and eye saccades
  // (a new gaze within about 4 degrees every 0.6-3 s). false: only the mouth and the
  // expression move.
  bool alive = true;
  uint32_t seed = 1;             // the blinks', sway's and saccades' random draws (reproducible)
  int expression = 0;            // 0..6 (fapu::expressions()), held under the speech
  double expression_weight = 0;  // 0..1
  // Everything eases in from the neutral face over the first `edge_s` seconds and out
  // to it over the last, so the first and last frames are neutral.
  double edge_s = 0.2;
  const drive::HighLevelTable* table = nullptr;  // visemes and expressions; null: standard
};

// Frames k = 0, 1, ... with k / fps < duration_s (at least one), frame_number k and
// time_s = k / fps; low-level FAPs only (values rounded to FAP units). Every frame sends
// the same FAPs: the mouth's, the alive motions' and the expression's. Errors (kUsage):
// fps not in (0, 1000], a non-positive duration, expression out of range or weight not
// in 0..1.
Result<std::vector<codec::FapFrame>> animate(std::span<const PhonemeSegment> phonemes,
                                             double duration_s, const AnimationSettings& settings);

// Parses "NAME:W" or "NAME" (weight 1): NAME an expression name (joy, sadness, anger,
// fear, disgust, surprise, neutral) or number 0..6, W in 0..1. kUsage on anything else.
struct ExpressionChoice {
  int expression = 0;
  double weight = 0;
};
Result<ExpressionChoice> parse_expression(const std::string& text);

// Writes frames as a canonical .fap file (temporary file and rename; "-" for stdout).
Status write_fap_file(const std::string& path, std::span<const codec::FapFrame> frames, double fps,
                      const std::string& name);

}  // namespace m4face::speech
