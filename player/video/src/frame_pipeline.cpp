#include "m4face/video/frame_pipeline.h"

#include <pthread.h>

#include <condition_variable>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace m4face::video {

namespace {

Status check(const PipelineSettings& s, std::span<FrameSink* const> sinks) {
  if (s.frame.width < 1 || s.frame.height < 1) {
    return make_error(ErrorKind::kUsage, "the pipeline's frame size is empty");
  }
  if (s.frame_count < 1) {
    return make_error(ErrorKind::kUsage,
                      "nothing to render: the frame count is " + std::to_string(s.frame_count));
  }
  if (s.queue_frames < 2 || s.queue_frames > 64) {
    return make_error(ErrorKind::kUsage, "the frame queue must hold 2..64 frames");
  }
  for (FrameSink* sink : sinks) {
    const FrameFormat& f = sink->format();
    if (f.width != s.frame.width || f.height != s.frame.height || f.rows != s.frame.rows) {
      return make_error(ErrorKind::kUsage, "a frame sink's format differs from the pipeline's");
    }
  }
  return {};
}

bool stop_requested(const PipelineSettings& s) {
  return s.cancel && s.cancel->load(std::memory_order_relaxed);
}

Error stopped_error() {
  return make_error(ErrorKind::kIo, "cancelled; the partial output was removed");
}

Status write_to_sinks(std::span<FrameSink* const> sinks, const uint8_t* rgba) {
  for (FrameSink* sink : sinks) {
    if (Status st = sink->write_frame(rgba); !st) return st;
  }
  return {};
}

Status finish_sinks(const PipelineSettings& s, std::span<FrameSink* const> sinks) {
  for (FrameSink* sink : sinks) {
    if (stop_requested(s)) return stopped_error();
    if (Status st = sink->finish(); !st) return st;
  }
  return {};
}

}  // namespace

Status run_frames_sequential(const PipelineSettings& s, const RenderFn& render,
                             std::span<FrameSink* const> sinks) {
  if (Status st = check(s, sinks); !st) return st;
  // Not zeroed: the renderer writes the whole frame before a sink reads it.
  const auto frame = std::make_unique_for_overwrite<uint8_t[]>(s.frame.bytes());
  for (int64_t i = 0; i < s.frame_count; ++i) {
    if (stop_requested(s)) return stopped_error();
    if (Status st = render(i, frame.get()); !st) return st;
    if (Status st = write_to_sinks(sinks, frame.get()); !st) return st;
    if (s.progress) s.progress(i + 1);
  }
  return finish_sinks(s, sinks);
}

Status run_frame_pipeline(const PipelineSettings& s, const RenderFn& render,
                          std::span<FrameSink* const> sinks) {
  if (Status st = check(s, sinks); !st) return st;
  const size_t bytes = s.frame.bytes();
  const auto slots = static_cast<int64_t>(s.queue_frames);
  // Not zeroed (the renderer writes a whole slot before the encoder reads it): zeroing
  // touched every page of every slot before the first frame, on the start-up's critical
  // path (about 3 ms at 640x480, 8 ms at 1280x720, for a one-frame render); now a slot's
  // pages are first touched by the frame written into it.
  const auto ring = std::make_unique_for_overwrite<uint8_t[]>(bytes * static_cast<size_t>(slots));

  // Frames [consumed, produced) are filled and waiting; the producer may fill up to
  // `slots` ahead of the consumer.
  std::mutex mutex;
  std::condition_variable slot_free;
  std::condition_variable frame_ready;
  int64_t produced = 0;
  int64_t consumed = 0;
  bool producer_done = false;
  bool abort = false;
  std::optional<Error> encode_error;

  std::thread encoder([&] {
    // Named for top and M4FACE_TIMINGS (at most 15 characters).
    pthread_setname_np(pthread_self(), "m4face-encode");
    for (;;) {
      int64_t index = 0;
      {
        std::unique_lock lock(mutex);
        frame_ready.wait(lock, [&] { return consumed < produced || producer_done || abort; });
        if (abort || consumed == produced) return;
        index = consumed;
      }
      Status st =
          stop_requested(s)
              ? Status(stopped_error())
              : write_to_sinks(sinks, ring.get() + bytes * static_cast<size_t>(index % slots));
      int64_t done = 0;
      {
        std::lock_guard lock(mutex);
        if (!st) {
          encode_error = st.error();
          abort = true;
          slot_free.notify_one();
          return;
        }
        done = ++consumed;
        slot_free.notify_one();
      }
      if (s.progress) s.progress(done);
    }
  });

  std::optional<Error> render_error;
  for (int64_t i = 0; i < s.frame_count; ++i) {
    {
      std::unique_lock lock(mutex);
      slot_free.wait(lock, [&] { return produced - consumed < slots || abort; });
      if (abort) break;
    }
    if (stop_requested(s)) {
      render_error = stopped_error();
      break;
    }
    if (Status st = render(i, ring.get() + bytes * static_cast<size_t>(i % slots)); !st) {
      render_error = st.error();
      break;
    }
    std::lock_guard lock(mutex);
    ++produced;
    frame_ready.notify_one();
  }
  {
    std::lock_guard lock(mutex);
    producer_done = true;
    if (render_error) abort = true;
    frame_ready.notify_one();
  }
  encoder.join();
  if (render_error) return *render_error;
  if (encode_error) return *encode_error;
  return finish_sinks(s, sinks);
}

}  // namespace m4face::video
