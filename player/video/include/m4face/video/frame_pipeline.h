// The frame loop of `m4face render`: the renderer (a callback, on the calling thread,
// which owns the GL context) fills frames into a bounded ring of preallocated RGBA
// buffers, while an encoder thread hands them to the sinks (MP4 writer, PNG writer), so
// rendering and encoding overlap; libx264 adds its own threads.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <span>

#include "m4face/fapu/result.h"
#include "m4face/video/frame_sink.h"

namespace m4face::video {

struct PipelineSettings {
  FrameFormat frame;        // the layout the renderer writes; every sink must match it
  int64_t frame_count = 0;  // frames to render, >= 1
  int queue_frames = 4;     // ring slots, 2..64; memory = queue_frames * frame.bytes()
  // Optional: called with the number of frames written so far after each frame, on the
  // encoder thread (run_frame_pipeline) or the calling thread (run_frames_sequential).
  // A progress bar is the caller's business; the library draws nothing.
  std::function<void(int64_t frames_done)> progress;
  // Optional stop flag (not owned), polled per frame, e.g. set by the program's signal
  // handler: the run stops and returns a "cancelled" kIo error.
  const std::atomic<bool>* cancel = nullptr;
};

// Fills `rgba` (frame.bytes() bytes, FrameFormat layout) with frame `index`
// (0..frame_count-1, called in order, always on the thread that called the pipeline, so
// it may use a GL context current there). A failed Status stops the run; it must not
// throw.
using RenderFn = std::function<Status(int64_t index, uint8_t* rgba)>;

// Renders frame_count frames, writes each to every sink in order, then finishes the
// sinks. Stops early, without finishing any sink, when the renderer or a sink fails or
// when `cancel` is set: then it returns that error (kIo "cancelled; the partial output
// was removed" for the last) and the caller destroys the sinks, which removes their
// partial output. The per-frame loop
// allocates nothing. kUsage for bad settings or a sink whose format differs.
Status run_frame_pipeline(const PipelineSettings& settings, const RenderFn& render,
                          std::span<FrameSink* const> sinks);

// The same contract on one thread: render a frame, write it, repeat. The reference the
// threaded pipeline is tested against, and a fallback for single-core runs.
Status run_frames_sequential(const PipelineSettings& settings, const RenderFn& render,
                             std::span<FrameSink* const> sinks);

}  // namespace m4face::video
