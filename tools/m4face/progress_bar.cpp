#include "progress_bar.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <utility>

namespace m4face::cli {

ProgressBar::ProgressBar(int64_t total, std::string label, ProgressMode mode, std::FILE* out)
    : total_(total),
      label_(std::move(label)),
      out_(out),
      enabled_(out != nullptr && (mode == ProgressMode::kAlways ||
                                  (mode == ProgressMode::kAuto && isatty(fileno(out)) == 1))),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {}

ProgressBar::~ProgressBar() {
  if (drawn_ && !finished_) std::fputc('\n', out_);
}

std::string ProgressBar::format_line(const std::string& label, int64_t done, int64_t total,
                                     double elapsed_seconds, int bar_width) {
  std::string line = label;
  char buf[96];
  if (total > 0) {
    const double fraction =
        std::clamp(static_cast<double>(done) / static_cast<double>(total), 0.0, 1.0);
    const int filled = static_cast<int>(std::lround(fraction * bar_width));
    line += " [" + std::string(static_cast<size_t>(filled), '#') +
            std::string(static_cast<size_t>(bar_width - filled), '.') + "]";
    std::snprintf(buf, sizeof buf, " %lld/%lld frames", static_cast<long long>(done),
                  static_cast<long long>(total));
  } else {
    std::snprintf(buf, sizeof buf, " %lld frames", static_cast<long long>(done));
  }
  line += buf;
  const double fps = elapsed_seconds > 0 ? static_cast<double>(done) / elapsed_seconds : 0.0;
  std::snprintf(buf, sizeof buf, "  %.1f fps", fps);
  line += buf;
  if (total > 0 && fps > 0 && done <= total) {
    const auto left = static_cast<long long>(std::ceil(static_cast<double>(total - done) / fps));
    std::snprintf(buf, sizeof buf, "  %lld:%02lld left", left / 60, left % 60);
    line += buf;
  }
  return line;
}

void ProgressBar::draw(int64_t done) {
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  // Trailing spaces wipe what a longer previous line left behind.
  std::fprintf(out_, "\r%s   ", format_line(label_, done, total_, elapsed).c_str());
  std::fflush(out_);
  drawn_ = true;
}

void ProgressBar::update(int64_t done) {
  if (!enabled_) return;
  std::lock_guard lock(mutex_);
  if (finished_) return;
  last_done_ = done;
  const auto now = std::chrono::steady_clock::now();
  if (now - last_draw_ < std::chrono::milliseconds(100) && done != total_) return;
  last_draw_ = now;
  draw(done);
}

void ProgressBar::finish() {
  if (!enabled_) return;
  std::lock_guard lock(mutex_);
  if (finished_) return;
  draw(last_done_);
  std::fputc('\n', out_);
  finished_ = true;
}

}  // namespace m4face::cli
