#include "m4face/video/mp4_writer.h"

#include <algorithm>
#include <array>
#include <cstring>
#include <optional>
#include <utility>

#include "color_convert.h"
#include "ffmpeg_util.h"
#include "file_location.h"
#include "m4face/video/audio_reader.h"
#include "temp_file.h"

extern "C" {
#include <libavutil/channel_layout.h>
#include <libavutil/opt.h>
}

namespace m4face::video {

using namespace detail;

namespace {

constexpr std::array<const char*, 10> kPresets = {"ultrafast", "superfast", "veryfast", "faster",
                                                  "fast",      "medium",    "slow",     "slower",
                                                  "veryslow",  "placebo"};

struct OutputFormatFreer {
  void operator()(AVFormatContext* f) const {
    if (f->pb) avio_closep(&f->pb);
    avformat_free_context(f);
  }
};
using OutputFormatPtr = std::unique_ptr<AVFormatContext, OutputFormatFreer>;

Status check_settings(const Mp4Settings& s) {
  if (Status st = check_frame_size(s.frame.width, s.frame.height); !st) return st;
  if (s.fps_num <= 0 || s.fps_den <= 0 || static_cast<double>(s.fps_num) / s.fps_den > 240.0 ||
      static_cast<double>(s.fps_num) / s.fps_den < 0.1) {
    return make_error(ErrorKind::kUsage, "frame rate " + std::to_string(s.fps_num) + "/" +
                                             std::to_string(s.fps_den) +
                                             " is outside 0.1..240 frames per second");
  }
  if (s.crf < 0 || s.crf > 51) {
    return make_error(ErrorKind::kUsage, "CRF must be 0..51, got " + std::to_string(s.crf));
  }
  if (std::find_if(kPresets.begin(), kPresets.end(),
                   [&](const char* p) { return s.preset == p; }) == kPresets.end()) {
    return make_error(ErrorKind::kUsage, "unknown x264 preset '" + s.preset +
                                             "' (expected ultrafast, superfast, veryfast, "
                                             "faster, fast, medium, slow, slower, veryslow)");
  }
  if (s.x264_threads < 0 || s.x264_threads > 64) {
    return make_error(ErrorKind::kUsage, "x264 threads must be 0..64");
  }
  if (s.audio_bitrate < 16000 || s.audio_bitrate > 512000) {
    return make_error(ErrorKind::kUsage, "AAC bit rate must be 16000..512000 bits/s");
  }
  return {};
}

}  // namespace

struct Mp4Writer::Impl {
  std::string path;
  std::string temp_path;
  Mp4Settings settings;
  OutputFormatPtr oc;
  CodecContextPtr venc;
  CodecContextPtr aenc;
  AVStream* vst = nullptr;
  AVStream* ast = nullptr;
  std::optional<detail::RgbaToYuv420> to_yuv;
  FramePtr yuv{av_frame_alloc()};
  FramePtr aframe{av_frame_alloc()};
  PacketPtr pkt{av_packet_alloc()};
  std::unique_ptr<AudioReader> audio;
  int64_t frames = 0;      // video frames sent to the encoder
  int64_t audio_pos = 0;   // audio samples placed in the stream (sent + staged)
  int audio_fill = 0;      // samples staged in `aframe`
  bool audio_eof = false;  // the audio file is exhausted
  bool finished = false;
  bool failed = false;

  ~Impl() {
    if (!finished) {
      oc.reset();
      if (!temp_path.empty()) remove_quietly(temp_path);
    }
  }

  Error fail(ErrorKind kind, const std::string& what, int err = 0) {
    failed = true;
    std::string msg = what;
    if (err < 0) msg += " (FFmpeg: " + av_error_string(err) + ")";
    return make_error(kind, std::move(msg), file_location(path));
  }

  Status open() {
    quiet_ffmpeg_logs();
    if (!yuv || !aframe || !pkt) return fail(ErrorKind::kIo, "out of memory");
    if (!settings.audio_path.empty()) {
      AudioReaderSettings as;
      as.format = SampleFormat::kFloatPlanar;
      as.choose = [](const AudioInfo& file, AudioReaderSettings& out) {
        out.sample_rate = file.sample_rate == 44100 ? 44100 : 48000;
        out.channels = std::min(file.channels, 2);
      };
      Result<std::unique_ptr<AudioReader>> reader = AudioReader::open(settings.audio_path, as);
      if (!reader) return reader.error();
      audio = std::move(*reader);
      step("audio input");
    }
    Result<std::string> tmp = create_temp_beside(path);
    if (!tmp) return tmp.error();
    temp_path = std::move(*tmp);
    const std::string url = "file:" + temp_path;
    AVFormatContext* raw = nullptr;
    int r = avformat_alloc_output_context2(&raw, nullptr, "mp4", url.c_str());
    if (r < 0 || !raw) return fail(ErrorKind::kIo, "cannot set up the MP4 muxer", r);
    oc.reset(raw);
    if (Status s = open_video(); !s) return s;
    step("video encoder");
    if (audio) {
      if (Status s = open_audio(); !s) return s;
      step("audio encoder");
    }
    AVDictionary* io_opts = nullptr;
    av_dict_set(&io_opts, "protocol_whitelist", "file", 0);
    r = avio_open2(&oc->pb, url.c_str(), AVIO_FLAG_WRITE, nullptr, &io_opts);
    av_dict_free(&io_opts);
    if (r < 0) return fail(ErrorKind::kIo, "cannot open the temporary output " + temp_path, r);
    AVDictionary* mux_opts = nullptr;
    av_dict_set(&mux_opts, "movflags", "+faststart", 0);
    r = avformat_write_header(oc.get(), &mux_opts);
    av_dict_free(&mux_opts);
    if (r < 0) return fail(ErrorKind::kIo, "cannot write the MP4 header", r);
    step("muxer");
    return {};
  }

  void step(const char* name) const {
    if (settings.on_open_step) settings.on_open_step(name);
  }

  Status open_video() {
    const AVCodec* codec = avcodec_find_encoder_by_name("libx264");
    if (!codec) return fail(ErrorKind::kUnsupported, "this FFmpeg has no libx264 encoder");
    venc.reset(avcodec_alloc_context3(codec));
    if (!venc) return fail(ErrorKind::kIo, "out of memory");
    const FrameFormat& f = settings.frame;
    AVCodecContext* c = venc.get();
    c->width = f.width;
    c->height = f.height;
    c->pix_fmt = AV_PIX_FMT_YUV420P;
    c->time_base = AVRational{settings.fps_den, settings.fps_num};
    c->framerate = AVRational{settings.fps_num, settings.fps_den};
    c->sample_aspect_ratio = AVRational{1, 1};
    c->thread_count = settings.x264_threads;
    // The colour conversion (color_convert.h) is BT.601 into limited range: say so, or
    // players assume BT.709 for HD sizes and shift the colours.
    c->colorspace = AVCOL_SPC_SMPTE170M;
    c->color_primaries = AVCOL_PRI_SMPTE170M;
    c->color_trc = AVCOL_TRC_SMPTE170M;
    c->color_range = AVCOL_RANGE_MPEG;
    if (oc->oformat->flags & AVFMT_GLOBALHEADER) c->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
    av_opt_set(c->priv_data, "preset", settings.preset.c_str(), 0);
    av_opt_set_int(c->priv_data, "crf", settings.crf, 0);
    int r = avcodec_open2(c, codec, nullptr);
    if (r < 0) return fail(ErrorKind::kUnsupported, "cannot open the libx264 encoder", r);
    vst = avformat_new_stream(oc.get(), nullptr);
    if (!vst) return fail(ErrorKind::kIo, "out of memory");
    r = avcodec_parameters_from_context(vst->codecpar, c);
    if (r < 0) return fail(ErrorKind::kIo, "cannot set the video stream parameters", r);
    vst->time_base = c->time_base;
    vst->avg_frame_rate = c->framerate;

    yuv->format = AV_PIX_FMT_YUV420P;
    yuv->width = f.width;
    yuv->height = f.height;
    r = av_frame_get_buffer(yuv.get(), 0);
    if (r < 0) return fail(ErrorKind::kIo, "out of memory", r);
    auto conv = detail::RgbaToYuv420::create(f);
    if (!conv) return fail(ErrorKind::kUnsupported, conv.error().message);
    to_yuv.emplace(std::move(*conv));
    return {};
  }

  Status open_audio() {
    const AVCodec* codec = avcodec_find_encoder(AV_CODEC_ID_AAC);
    if (!codec) return fail(ErrorKind::kUnsupported, "this FFmpeg has no AAC encoder");
    aenc.reset(avcodec_alloc_context3(codec));
    if (!aenc) return fail(ErrorKind::kIo, "out of memory");
    AVCodecContext* c = aenc.get();
    c->sample_fmt = AV_SAMPLE_FMT_FLTP;
    c->sample_rate = audio->sample_rate();
    av_channel_layout_default(&c->ch_layout, audio->channels());
    c->bit_rate = settings.audio_bitrate;
    c->time_base = AVRational{1, c->sample_rate};
    if (oc->oformat->flags & AVFMT_GLOBALHEADER) c->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
    int r = avcodec_open2(c, codec, nullptr);
    if (r < 0) return fail(ErrorKind::kUnsupported, "cannot open the AAC encoder", r);
    ast = avformat_new_stream(oc.get(), nullptr);
    if (!ast) return fail(ErrorKind::kIo, "out of memory");
    r = avcodec_parameters_from_context(ast->codecpar, c);
    if (r < 0) return fail(ErrorKind::kIo, "cannot set the audio stream parameters", r);
    ast->time_base = c->time_base;

    aframe->format = c->sample_fmt;
    aframe->sample_rate = c->sample_rate;
    aframe->nb_samples = c->frame_size;
    r = av_channel_layout_copy(&aframe->ch_layout, &c->ch_layout);
    if (r < 0) return fail(ErrorKind::kIo, "out of memory", r);
    r = av_frame_get_buffer(aframe.get(), 0);
    if (r < 0) return fail(ErrorKind::kIo, "out of memory", r);
    return {};
  }

  // End of the video so far, in audio samples.
  int64_t video_end_samples() const {
    return av_rescale(frames, static_cast<int64_t>(aenc->sample_rate) * settings.fps_den,
                      settings.fps_num);
  }

  Status drain(AVCodecContext* c, AVStream* st) {
    for (;;) {
      int r = avcodec_receive_packet(c, pkt.get());
      if (r == AVERROR(EAGAIN) || r == AVERROR_EOF) return {};
      if (r < 0) return fail(ErrorKind::kIo, "encoding failed", r);
      // libx264 leaves durations at 0; the MP4 muxer would then give the last frame no
      // length and players would drop it.
      if (c == venc.get() && pkt->duration == 0) pkt->duration = 1;
      av_packet_rescale_ts(pkt.get(), c->time_base, st->time_base);
      pkt->stream_index = st->index;
      r = av_interleaved_write_frame(oc.get(), pkt.get());
      if (r < 0) return fail(ErrorKind::kIo, "writing the MP4 failed", r);
    }
  }

  Status send_video() {
    yuv->pts = frames;
    int r = avcodec_send_frame(venc.get(), yuv.get());
    if (r < 0) return fail(ErrorKind::kIo, "video encoding failed", r);
    ++frames;
    return drain(venc.get(), vst);
  }

  Status send_audio_frame(int nb_samples) {
    aframe->nb_samples = nb_samples;
    aframe->pts = audio_pos - audio_fill;
    int r = avcodec_send_frame(aenc.get(), aframe.get());
    if (r < 0) return fail(ErrorKind::kIo, "audio encoding failed", r);
    audio_fill = 0;
    if (Status s = drain(aenc.get(), ast); !s) return s;
    aframe->nb_samples = aenc->frame_size;
    r = av_frame_make_writable(aframe.get());
    if (r < 0) return fail(ErrorKind::kIo, "out of memory", r);
    return {};
  }

  // Places samples of the audio file into the stream until `target` samples are there or
  // the file ends. Only whole encoder frames are sent; the rest stays staged.
  Status feed_audio(int64_t target) {
    const int frame_size = aenc->frame_size;
    while (!audio_eof && audio_pos < target) {
      const int want =
          static_cast<int>(std::min<int64_t>(frame_size - audio_fill, target - audio_pos));
      std::array<void*, 2> planes{};
      for (int ch = 0; ch < audio->channels(); ++ch) {
        planes[ch] = reinterpret_cast<float*>(aframe->data[ch]) + audio_fill;
      }
      Result<int> got = audio->read(planes.data(), want);
      if (!got) {
        failed = true;
        return got.error();
      }
      audio_fill += *got;
      audio_pos += *got;
      if (*got < want) audio_eof = true;
      if (audio_fill == frame_size) {
        if (Status s = send_audio_frame(frame_size); !s) return s;
      }
    }
    return {};
  }

  // Adds silence until `target` samples are in the stream.
  Status pad_audio(int64_t target) {
    const int frame_size = aenc->frame_size;
    while (audio_pos < target) {
      const int n =
          static_cast<int>(std::min<int64_t>(frame_size - audio_fill, target - audio_pos));
      for (int ch = 0; ch < audio->channels(); ++ch) {
        std::memset(reinterpret_cast<float*>(aframe->data[ch]) + audio_fill, 0,
                    sizeof(float) * static_cast<size_t>(n));
      }
      audio_fill += n;
      audio_pos += n;
      if (audio_fill == frame_size) {
        if (Status s = send_audio_frame(frame_size); !s) return s;
      }
    }
    return {};
  }

  Status write_frame(const uint8_t* rgba) {
    if (finished || failed) return fail(ErrorKind::kUsage, "write_frame after finish or an error");
    int r = av_frame_make_writable(yuv.get());
    if (r < 0) return fail(ErrorKind::kIo, "out of memory", r);
    to_yuv->convert(rgba, yuv->data, yuv->linesize);
    if (Status s = send_video(); !s) return s;
    if (audio) return feed_audio(video_end_samples());
    return {};
  }

  Status finish() {
    if (finished || failed) return fail(ErrorKind::kUsage, "finish after finish or an error");
    if (frames == 0) return fail(ErrorKind::kUsage, "no video frames were written");
    if (audio) {
      if (settings.audio_tail == AudioTail::kHoldLastFrame) {
        // The frame buffer still holds the last picture: repeat it while audio remains.
        // Reading one sample past the video's end tells whether any remains.
        for (;;) {
          if (settings.cancel && settings.cancel->load(std::memory_order_relaxed)) {
            failed = true;
            return make_error(ErrorKind::kIo, "cancelled; the partial output was removed");
          }
          if (Status s = feed_audio(video_end_samples() + 1); !s) return s;
          if (audio_pos <= video_end_samples()) break;
          if (Status s = send_video(); !s) return s;
        }
      }
      if (Status s = pad_audio(video_end_samples()); !s) return s;
      if (audio_fill > 0) {
        if (Status s = send_audio_frame(audio_fill); !s) return s;
      }
      int r = avcodec_send_frame(aenc.get(), nullptr);
      if (r < 0) return fail(ErrorKind::kIo, "audio encoder flush failed", r);
      if (Status s = drain(aenc.get(), ast); !s) return s;
    }
    int r = avcodec_send_frame(venc.get(), nullptr);
    if (r < 0) return fail(ErrorKind::kIo, "video encoder flush failed", r);
    if (Status s = drain(venc.get(), vst); !s) return s;
    r = av_write_trailer(oc.get());
    if (r < 0) return fail(ErrorKind::kIo, "cannot finish the MP4", r);
    r = avio_closep(&oc->pb);
    if (r < 0) return fail(ErrorKind::kIo, "cannot close the MP4", r);
    if (Status s = rename_into_place(temp_path, path); !s) {
      failed = true;
      return s;
    }
    finished = true;
    return {};
  }
};

Mp4Writer::Mp4Writer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Mp4Writer::~Mp4Writer() = default;

Result<std::unique_ptr<Mp4Writer>> Mp4Writer::open(const std::string& path,
                                                   const Mp4Settings& settings) {
  if (Status s = check_settings(settings); !s) {
    Error e = s.error();
    e.where.file = path;
    return e;
  }
  auto impl = std::make_unique<Impl>();
  impl->path = path;
  impl->settings = settings;
  if (Status s = impl->open(); !s) return s.error();
  return std::unique_ptr<Mp4Writer>(new Mp4Writer(std::move(impl)));
}

Status Mp4Writer::write_frame(const uint8_t* rgba) {
  return impl_->write_frame(rgba);
}
Status Mp4Writer::finish() {
  return impl_->finish();
}
const FrameFormat& Mp4Writer::format() const {
  return impl_->settings.frame;
}
int64_t Mp4Writer::frames_written() const {
  return impl_->frames;
}
const AudioInfo* Mp4Writer::audio_info() const {
  return impl_->audio ? &impl_->audio->info() : nullptr;
}
int Mp4Writer::audio_corrupt_packets() const {
  return impl_->audio ? impl_->audio->corrupt_packets() : 0;
}

}  // namespace m4face::video
