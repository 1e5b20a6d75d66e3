// The table of entry points that the video module (libm4face_video.so, built from
// module_entry.cpp and the m4face_video library) hands to the m4face program, which opens
// it with dlopen (module_loader.cpp) and forwards the module's free and static functions
// through it (module_shim.cpp). Everything else is reached through the objects these
// return: their members are virtual. Types cross the boundary as C++ types, so the module
// and the program must come from the same build: kVideoModuleAbi changes with this
// table, and the project version and a layout check are compared too.
#pragma once

#include <cstddef>
#include <cstdint>

#include "m4face/video/audio_player.h"
#include "m4face/video/audio_reader.h"
#include "m4face/video/frame_pipeline.h"
#include "m4face/video/mp4_writer.h"
#include "m4face/video/png_sequence_writer.h"

namespace m4face::video::module {

inline constexpr uint32_t kVideoModuleAbi = 1;

// Sizes of the types that cross the boundary: a module built against other headers fails
// the check instead of corrupting memory.
inline constexpr size_t kVideoModuleLayout =
    sizeof(Mp4Settings) * 1000003 + sizeof(PipelineSettings) * 10007 +
    sizeof(AudioReaderSettings) * 101 + sizeof(PngSequenceSettings) * 11 + sizeof(Error);

struct VideoModuleApi {
  uint32_t abi;
  size_t layout;
  const char* project_version;
  decltype(&Mp4Writer::open) mp4_open;
  decltype(&PngSequenceWriter::open) png_sequence_open;
  decltype(&AudioReader::open) audio_reader_open;
  decltype(&AudioPlayer::open) audio_player_open;
  decltype(&probe_audio) probe;
  decltype(&run_frame_pipeline) pipeline;
  decltype(&run_frames_sequential) sequential;
};

// The module's one exported symbol.
inline constexpr const char* kVideoModuleEntry = "m4face_video_module_api";

}  // namespace m4face::video::module

extern "C" {
using M4faceVideoModuleEntry = const m4face::video::module::VideoModuleApi* (*)();
}
