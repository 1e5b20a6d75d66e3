// m4face info FILE|- [--json] [--strict]: reads a FAP stream of either format to its end
// (in constant memory) and reports its header, frames, duration, FAPs used with their
// min/max, the masks used and the reader's warnings.
#include <algorithm>
#include <array>
#include <bitset>
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "command.h"
#include "m4face/codec/stream.h"

namespace m4face::cli {
namespace {

using MaskBits = std::bitset<fapu::kNumFaps>;  // bit i: FAP i + 1 present

// Distinct masks are kept up to this many, so that memory stays bounded.
constexpr size_t kMaxMasks = 64;

struct Stats {
  int64_t frames = 0;
  int64_t first_number = -1, last_number = -1;
  bool sparse = false;
  double last_time = 0;
  MaskBits used;
  std::array<int32_t, fapu::kNumFaps> min{}, max{};
  std::bitset<fapu::kNumVisemes> visemes;
  std::bitset<fapu::kNumExpressions> expressions;
  std::vector<std::pair<MaskBits, int64_t>> masks;
  bool more_masks = false;

  void add(const codec::FapFrame& f) {
    if (frames > 0 && f.frame_number != last_number + 1) sparse = true;
    if (frames == 0) first_number = f.frame_number;
    last_number = f.frame_number;
    last_time = f.time_s;
    ++frames;
    MaskBits m;
    for (int i = 0; i < fapu::kNumFaps; ++i) {
      if (f.mask[static_cast<size_t>(i)] != codec::FapMask::kPresent) continue;
      m.set(static_cast<size_t>(i));
      const int32_t v = f.value[static_cast<size_t>(i)];
      auto& lo = min[static_cast<size_t>(i)];
      auto& hi = max[static_cast<size_t>(i)];
      if (!used.test(static_cast<size_t>(i))) lo = hi = v;
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
    used |= m;
    if (f.has(1)) {
      visemes.set(static_cast<size_t>(f.viseme.select1));
      visemes.set(static_cast<size_t>(f.viseme.select2));
    }
    if (f.has(2)) {
      expressions.set(static_cast<size_t>(f.expression.select1));
      expressions.set(static_cast<size_t>(f.expression.select2));
    }
    for (auto& [bits, count] : masks)
      if (bits == m) {
        ++count;
        return;
      }
    if (masks.size() < kMaxMasks)
      masks.emplace_back(m, 1);
    else
      more_masks = true;
  }
};

std::vector<int> numbers(const MaskBits& m) {
  std::vector<int> out;
  for (int i = 0; i < fapu::kNumFaps; ++i)
    if (m.test(static_cast<size_t>(i))) out.push_back(i + 1);
  return out;
}

// "3-20,23-26,63", or "none".
std::string ranges(const std::vector<int>& v) {
  std::string s;
  for (size_t i = 0; i < v.size();) {
    size_t j = i;
    while (j + 1 < v.size() && v[j + 1] == v[j] + 1) ++j;
    if (!s.empty()) s += ",";
    s += std::to_string(v[i]);
    if (j > i) s += "-" + std::to_string(v[j]);
    i = j + 1;
  }
  return s.empty() ? "none" : s;
}

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

RunFn add_info(CLI::App& sub) {
  struct Options {
    std::string input;
    bool json = false;
    bool strict = false;
  };
  auto opt = std::make_shared<Options>();
  sub.add_option("input", opt->input, "FAP stream: .fap text or FBA bitstream, '-' for stdin")
      ->required();
  sub.add_flag("--json", opt->json, "Print one JSON object instead of text");
  sub.add_flag("--strict", opt->strict, "Reject what lenient reading tolerates with a warning");
  return [opt]() -> int {
    codec::ReadSettings settings;
    settings.strict = opt->strict;
    auto opened = codec::open_fap_stream(opt->input, settings);
    if (!opened.ok()) return fail("info", opened.error().to_string());
    codec::FapStream& stream = **opened;
    Stats st;
    codec::FapFrame frame;
    for (;;) {
      auto got = stream.next(frame);
      if (!got.ok()) return fail("info", got.error().to_string());
      if (!*got) break;
      st.add(frame);
    }
    const codec::StreamInfo& info = stream.info();
    const double duration = st.frames > 0 ? st.last_time + 1.0 / info.fps : 0.0;
    const bool has_bitrate = info.format == "fba" && info.byte_size >= 0 && duration > 0;
    const double kbps = has_bitrate ? static_cast<double>(info.byte_size) * 8 / duration / 1000 : 0;
    const std::vector<int> used = numbers(st.used);

    if (opt->json) {
      nlohmann::json j;
      j["format"] = info.format;
      j["version"] = info.version;
      j["name"] = info.name;
      j["fps"] = info.fps;
      j["frames"] = st.frames;
      j["declared_frames"] =
          info.declared_frames >= 0 ? nlohmann::json(info.declared_frames) : nlohmann::json();
      j["first_frame_number"] = st.frames ? nlohmann::json(st.first_number) : nlohmann::json();
      j["last_frame_number"] = st.frames ? nlohmann::json(st.last_number) : nlohmann::json();
      j["sparse_frame_numbers"] = st.sparse;
      j["duration_s"] = duration;
      j["byte_size"] = info.byte_size >= 0 ? nlohmann::json(info.byte_size) : nlohmann::json();
      if (info.format == "fba")
        j["bitrate_kbps"] = has_bitrate ? nlohmann::json(kbps) : nlohmann::json();
      j["faps_used"] = used;
      nlohmann::json rj = nlohmann::json::array();
      for (int f : used) {
        if (f <= 2) continue;
        rj.push_back({{"fap", f},
                      {"name", std::string(fapu::fap(f).name)},
                      {"min", st.min[static_cast<size_t>(f - 1)]},
                      {"max", st.max[static_cast<size_t>(f - 1)]}});
      }
      j["ranges"] = rj;
      std::vector<int> vis, expr;
      for (int i = 0; i < fapu::kNumVisemes; ++i)
        if (st.visemes.test(static_cast<size_t>(i))) vis.push_back(i);
      for (int i = 0; i < fapu::kNumExpressions; ++i)
        if (st.expressions.test(static_cast<size_t>(i))) expr.push_back(i);
      j["visemes_used"] = vis;
      j["expressions_used"] = expr;
      nlohmann::json mj = nlohmann::json::array();
      for (const auto& [bits, count] : st.masks)
        mj.push_back({{"faps", numbers(bits)}, {"frames", count}});
      j["masks"] = mj;
      j["masks_truncated"] = st.more_masks;
      j["warnings"] = stream.warnings();
      std::cout << j.dump(2) << "\n";
      return kExitOk;
    }

    std::cout << "file:       " << opt->input << "\n"
              << "format:     " << info.format
              << (info.version.empty() ? "" : " (version " + info.version + ")") << "\n"
              << "name:       " << info.name << "\n"
              << "fps:        " << fmt("%g", info.fps) << "\n"
              << "frames:     " << st.frames;
    if (info.declared_frames >= 0) std::cout << " (header declares " << info.declared_frames << ")";
    if (st.frames)
      std::cout << ", numbered " << st.first_number << ".." << st.last_number
                << (st.sparse ? ", with gaps" : ", contiguous");
    std::cout << "\n"
              << "duration:   " << fmt("%.3f", duration) << " s\n";
    if (info.byte_size >= 0) std::cout << "size:       " << info.byte_size << " bytes\n";
    if (has_bitrate) std::cout << "bitrate:    " << fmt("%.3f", kbps) << " kbit/s\n";
    std::cout << "FAPs used:  " << ranges(used) << " (" << used.size() << ")\n";
    if (st.used.test(0)) {
      std::cout << "visemes:   ";
      for (int i = 0; i < fapu::kNumVisemes; ++i)
        if (st.visemes.test(static_cast<size_t>(i)))
          std::cout << " " << i << " " << fapu::visemes()[static_cast<size_t>(i)].name;
      std::cout << "\n";
    }
    if (st.used.test(1)) {
      std::cout << "expressions:";
      for (int i = 0; i < fapu::kNumExpressions; ++i)
        if (st.expressions.test(static_cast<size_t>(i)))
          std::cout << " " << i << " " << fapu::expressions()[static_cast<size_t>(i)].name;
      std::cout << "\n";
    }
    std::cout << "masks:      " << st.masks.size() << (st.more_masks ? "+" : "") << " distinct\n";
    for (const auto& [bits, count] : st.masks)
      std::cout << "  " << ranges(numbers(bits)) << ": " << count << " frame"
                << (count == 1 ? "" : "s") << "\n";
    if (st.more_masks)
      std::cout << "  (only the first " << kMaxMasks << " distinct masks are listed)\n";
    std::cout << "ranges:\n";
    for (int f : used) {
      if (f <= 2) continue;
      char line[128];
      std::snprintf(line, sizeof line, "  FAP %2d %-22s min %7d  max %7d\n", f,
                    std::string(fapu::fap(f).name).c_str(), st.min[static_cast<size_t>(f - 1)],
                    st.max[static_cast<size_t>(f - 1)]);
      std::cout << line;
    }
    std::cout << "warnings:   "
              << (stream.warnings().empty() ? std::string("none")
                                            : std::to_string(stream.warnings().size()))
              << "\n";
    for (const std::string& w : stream.warnings()) std::cout << "  " << w << "\n";
    return kExitOk;
  };
}

}  // namespace

M4FACE_COMMAND(
    info, 10,
    "Print a FAP stream's header, frames, duration, FAPs used and their ranges, masks and warnings",
    add_info)

}  // namespace m4face::cli
