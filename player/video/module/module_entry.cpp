// The video module's entry point (see module_api.h): the one symbol libm4face_video.so
// exports (module.map); everything else in it binds to its own copy.
#include "module_api.h"

extern "C" __attribute__((visibility("default"))) const m4face::video::module::VideoModuleApi*
m4face_video_module_api() {
  using namespace m4face::video;
  static const module::VideoModuleApi api{
      module::kVideoModuleAbi,  module::kVideoModuleLayout, M4FACE_VERSION,     &Mp4Writer::open,
      &PngSequenceWriter::open, &AudioReader::open,         &AudioPlayer::open, &probe_audio,
      &run_frame_pipeline,      &run_frames_sequential,
  };
  return &api;
}
