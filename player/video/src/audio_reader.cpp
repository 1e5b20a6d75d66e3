#include "m4face/video/audio_reader.h"

#include <algorithm>
#include <mutex>
#include <utility>

#include "ffmpeg_util.h"

extern "C" {
#include <libavutil/channel_layout.h>
#include <libavutil/log.h>
#include <libavutil/samplefmt.h>
}

namespace m4face::video {

using namespace detail;

void detail::quiet_ffmpeg_logs() {
  static std::once_flag once;
  std::call_once(once, [] { av_log_set_level(AV_LOG_QUIET); });
}

namespace {

AVSampleFormat to_av(SampleFormat f) {
  switch (f) {
    case SampleFormat::kFloatPlanar:
      return AV_SAMPLE_FMT_FLTP;
    case SampleFormat::kS16Interleaved:
      return AV_SAMPLE_FMT_S16;
    case SampleFormat::kFloatInterleaved:
      break;
  }
  return AV_SAMPLE_FMT_FLT;
}

}  // namespace

struct AudioReader::Impl {
  AudioInfo info;
  InputFormatPtr fmt;
  CodecContextPtr dec;
  int stream = -1;
  FramePtr frame{av_frame_alloc()};
  PacketPtr pkt{av_packet_alloc()};
  int64_t last_packet_pos = -1;
  bool demux_eof = false;
  bool pending_frame = false;  // `frame` holds decoded samples not yet resampled
  bool finished = false;       // decoder and resampler drained
  int corrupt_packets = 0;
  int max_corrupt_packets = 0;  // probing is strict until setup_output says otherwise

  // Output side.
  SampleFormat format = SampleFormat::kFloatInterleaved;
  int out_rate = 0;
  int out_channels = 0;
  AVChannelLayout out_layout{};
  AVChannelLayout in_layout{};
  int in_format = -1;
  int in_rate = 0;
  SwrPtr swr;
  AudioFifoPtr fifo;
  uint8_t** convert_buf = nullptr;  // av_samples_alloc_array_and_samples, grown on demand
  int convert_capacity = 0;

  ~Impl() {
    if (convert_buf) av_freep(&convert_buf[0]);
    av_freep(&convert_buf);
    av_channel_layout_uninit(&out_layout);
    av_channel_layout_uninit(&in_layout);
  }

  Error fail(ErrorKind kind, const std::string& what, int err = 0) const {
    std::string msg = what;
    if (err < 0) msg += " (FFmpeg: " + av_error_string(err) + ")";
    Location where{info.path, -1, -1, -1, {}};
    if (last_packet_pos >= 0) where.bit = last_packet_pos * 8;
    return make_error(kind, std::move(msg), std::move(where));
  }

  Status open_input(const std::string& path) {
    quiet_ffmpeg_logs();
    info.path = path;
    if (!frame || !pkt) return fail(ErrorKind::kIo, "out of memory");
    // "file:" plus a protocol whitelist: a user's path is always a local file, never a URL
    // (a name with a colon stays a file name, and nothing reaches the network).
    AVDictionary* opts = nullptr;
    av_dict_set(&opts, "protocol_whitelist", "file", 0);
    AVFormatContext* raw = nullptr;
    const std::string url = "file:" + path;
    int r = avformat_open_input(&raw, url.c_str(), nullptr, &opts);
    av_dict_free(&opts);
    if (r < 0) {
      if (r == AVERROR(ENOENT) || r == AVERROR(EACCES) || r == AVERROR(EISDIR) ||
          r == AVERROR(EIO)) {
        return fail(ErrorKind::kIo, "cannot open audio file", r);
      }
      return fail(ErrorKind::kBadHeader,
                  "not an audio file FFmpeg can read (expected WAV, MP3, AAC, FLAC, Ogg, ...)", r);
    }
    fmt.reset(raw);
    info.container = fmt->iformat->name;
    // The stream parameters come from the first packets; FFmpeg's default reads up to 5 MB
    // for them, and for PCM in WAV it probes that much data for a compressed codec
    // mislabelled as PCM: 10 to 25 ms of a render's start-up for a WAV file, against 2 to 4
    // ms with 32 kB, which still holds several frames of any compressed codec.
    fmt->probesize = 32 << 10;
    r = avformat_find_stream_info(fmt.get(), nullptr);
    if (r < 0) return fail(ErrorKind::kBadHeader, "cannot read the stream parameters", r);
    const AVCodec* codec = nullptr;
    r = av_find_best_stream(fmt.get(), AVMEDIA_TYPE_AUDIO, -1, -1, &codec, 0);
    if (r == AVERROR_STREAM_NOT_FOUND) {
      return fail(ErrorKind::kMissing, "no audio stream in this " + info.container + " file");
    }
    if (r == AVERROR_DECODER_NOT_FOUND || !codec) {
      AVCodecID id = AV_CODEC_ID_NONE;
      for (unsigned i = 0; i < fmt->nb_streams; ++i) {
        if (fmt->streams[i]->codecpar->codec_type == AVMEDIA_TYPE_AUDIO) {
          id = fmt->streams[i]->codecpar->codec_id;
          break;
        }
      }
      return fail(ErrorKind::kUnsupported,
                  std::string("no decoder for audio codec '") + avcodec_get_name(id) + "'");
    }
    if (r < 0) return fail(ErrorKind::kBadHeader, "cannot select an audio stream", r);
    stream = r;
    for (unsigned i = 0; i < fmt->nb_streams; ++i) {
      if (static_cast<int>(i) != stream) fmt->streams[i]->discard = AVDISCARD_ALL;
    }
    dec.reset(avcodec_alloc_context3(codec));
    if (!dec) return fail(ErrorKind::kIo, "out of memory");
    AVStream* st = fmt->streams[stream];
    r = avcodec_parameters_to_context(dec.get(), st->codecpar);
    if (r < 0) return fail(ErrorKind::kBadHeader, "bad audio codec parameters", r);
    dec->pkt_timebase = st->time_base;
    r = avcodec_open2(dec.get(), codec, nullptr);
    if (r < 0) {
      return fail(ErrorKind::kUnsupported,
                  std::string("cannot open the ") + codec->name + " decoder", r);
    }
    info.codec = codec->name;
    if (st->duration != AV_NOPTS_VALUE && st->duration > 0) {
      info.duration = static_cast<double>(st->duration) * av_q2d(st->time_base);
    } else if (fmt->duration != AV_NOPTS_VALUE && fmt->duration > 0) {
      info.duration = static_cast<double>(fmt->duration) / AV_TIME_BASE;
    }
    // Decode one frame now so that a file that opens but does not decode fails here,
    // before any rendering or encoding starts.
    Result<bool> got = decode_next();
    if (!got) return got.error();
    if (!*got) return fail(ErrorKind::kTruncated, "the audio stream holds no decodable samples");
    pending_frame = true;
    info.sample_rate = frame->sample_rate;
    info.channels = frame->ch_layout.nb_channels;
    if (info.sample_rate <= 0 || info.channels <= 0) {
      return fail(ErrorKind::kBadHeader, "the audio stream has no sample rate or no channels");
    }
    return {};
  }

  // Decodes the next frame into `frame`: true when one is there, false at the end.
  Result<bool> decode_next() {
    for (;;) {
      int r = avcodec_receive_frame(dec.get(), frame.get());
      if (r == 0) return true;
      if (r == AVERROR_EOF) return false;
      if (r == AVERROR_INVALIDDATA && tolerate_corrupt_packet()) continue;
      if (r != AVERROR(EAGAIN)) return fail(ErrorKind::kSyntax, "audio decoding failed", r);
      if (demux_eof) return false;
      r = av_read_frame(fmt.get(), pkt.get());
      if (r == AVERROR_EOF) {
        demux_eof = true;
        r = avcodec_send_packet(dec.get(), nullptr);
        if (r < 0 && r != AVERROR_EOF) {
          return fail(ErrorKind::kSyntax, "audio decoder flush failed", r);
        }
        continue;
      }
      if (r < 0) return fail(ErrorKind::kIo, "reading the audio file failed", r);
      if (pkt->stream_index != stream) {
        av_packet_unref(pkt.get());
        continue;
      }
      last_packet_pos = pkt->pos;
      r = avcodec_send_packet(dec.get(), pkt.get());
      av_packet_unref(pkt.get());
      if (r == AVERROR_INVALIDDATA && tolerate_corrupt_packet()) continue;
      if (r < 0 && r != AVERROR(EAGAIN)) {
        return fail(ErrorKind::kSyntax,
                    "corrupt audio packet (" + std::to_string(corrupt_packets) +
                        " skipped before it, at most " + std::to_string(max_corrupt_packets) +
                        " allowed)",
                    r);
      }
    }
  }

  bool tolerate_corrupt_packet() {
    if (corrupt_packets >= max_corrupt_packets) return false;
    ++corrupt_packets;
    return true;
  }

  Status setup_output(const AudioReaderSettings& s) {
    if (s.sample_rate != 0 && (s.sample_rate < 1000 || s.sample_rate > 384000)) {
      return make_error(ErrorKind::kUsage, "audio output rate must be 1000..384000 Hz, got " +
                                               std::to_string(s.sample_rate));
    }
    if (s.channels < 0 || s.channels > 8) {
      return make_error(ErrorKind::kUsage,
                        "audio output channels must be 1..8, got " + std::to_string(s.channels));
    }
    if (s.max_corrupt_packets < 0) {
      return make_error(ErrorKind::kUsage, "max_corrupt_packets must not be negative");
    }
    format = s.format;
    max_corrupt_packets = s.max_corrupt_packets;
    out_rate = s.sample_rate ? s.sample_rate : info.sample_rate;
    out_channels = s.channels ? s.channels : std::min(info.channels, 8);
    av_channel_layout_default(&out_layout, out_channels);
    fifo.reset(av_audio_fifo_alloc(to_av(format), out_channels, 4096));
    if (!fifo) return fail(ErrorKind::kIo, "out of memory");
    return init_resampler();
  }

  // (Re)configures libswresample for the decoded frame's format. A WAV file without a
  // channel mask decodes with an unordered layout; it is read as the default layout for
  // its channel count.
  Status init_resampler() {
    av_channel_layout_uninit(&in_layout);
    if (frame->ch_layout.order == AV_CHANNEL_ORDER_UNSPEC) {
      av_channel_layout_default(&in_layout, frame->ch_layout.nb_channels);
    } else {
      int r = av_channel_layout_copy(&in_layout, &frame->ch_layout);
      if (r < 0) return fail(ErrorKind::kIo, "out of memory", r);
    }
    in_format = frame->format;
    in_rate = frame->sample_rate;
    SwrContext* raw = nullptr;
    int r = swr_alloc_set_opts2(&raw, &out_layout, to_av(format), out_rate, &in_layout,
                                static_cast<AVSampleFormat>(in_format), in_rate, 0, nullptr);
    swr.reset(raw);
    if (r < 0 || !swr) return fail(ErrorKind::kUnsupported, "cannot set up the audio resampler", r);
    r = swr_init(swr.get());
    if (r < 0) return fail(ErrorKind::kUnsupported, "cannot set up the audio resampler", r);
    return {};
  }

  bool frame_format_changed() const {
    return frame->format != in_format || frame->sample_rate != in_rate ||
           frame->ch_layout.nb_channels != in_layout.nb_channels;
  }

  // Resamples `in_count` samples (nullptr to drain) into the FIFO.
  Status convert(const uint8_t** in, int in_count) {
    const int need = swr_get_out_samples(swr.get(), in_count);
    if (need < 0) return fail(ErrorKind::kSyntax, "audio resampling failed", need);
    if (need > convert_capacity) {
      if (convert_buf) av_freep(&convert_buf[0]);
      av_freep(&convert_buf);
      int linesize = 0;
      int r = av_samples_alloc_array_and_samples(&convert_buf, &linesize, out_channels, need,
                                                 to_av(format), 0);
      if (r < 0) return fail(ErrorKind::kIo, "out of memory", r);
      convert_capacity = need;
    }
    const int got = swr_convert(swr.get(), convert_buf, convert_capacity, in, in_count);
    if (got < 0) return fail(ErrorKind::kSyntax, "audio resampling failed", got);
    if (got > 0 &&
        av_audio_fifo_write(fifo.get(), reinterpret_cast<void**>(convert_buf), got) < got) {
      return fail(ErrorKind::kIo, "out of memory");
    }
    return {};
  }

  Result<int> read(void* const* planes, int max_frames) {
    if (max_frames < 0) return make_error(ErrorKind::kUsage, "negative frame count");
    while (av_audio_fifo_size(fifo.get()) < max_frames && !finished) {
      if (pending_frame) {
        pending_frame = false;
        if (frame_format_changed()) {
          // Drain what the old configuration still holds, then switch.
          if (Status s = convert(nullptr, 0); !s) return s.error();
          if (Status s = init_resampler(); !s) return s.error();
        }
        Status s = convert(const_cast<const uint8_t**>(frame->extended_data), frame->nb_samples);
        av_frame_unref(frame.get());
        if (!s) return s.error();
        continue;
      }
      Result<bool> got = decode_next();
      if (!got) return got.error();
      if (*got) {
        pending_frame = true;
      } else {
        if (Status s = convert(nullptr, 0); !s) return s.error();
        finished = true;
      }
    }
    const int n = std::min(max_frames, av_audio_fifo_size(fifo.get()));
    if (n == 0) return 0;
    const int r = av_audio_fifo_read(fifo.get(), const_cast<void**>(planes), n);
    if (r < 0) return fail(ErrorKind::kIo, "audio buffer read failed", r);
    return r;
  }
};

Result<AudioInfo> probe_audio(const std::string& path) {
  AudioReader::Impl impl;
  if (Status s = impl.open_input(path); !s) return s.error();
  return impl.info;
}

AudioReader::AudioReader(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
AudioReader::~AudioReader() = default;

Result<std::unique_ptr<AudioReader>> AudioReader::open(const std::string& path,
                                                       const AudioReaderSettings& settings) {
  auto impl = std::make_unique<Impl>();
  if (Status s = impl->open_input(path); !s) return s.error();
  if (settings.choose) {
    AudioReaderSettings chosen = settings;
    chosen.choose = nullptr;
    settings.choose(impl->info, chosen);
    if (Status s = impl->setup_output(chosen); !s) return s.error();
  } else if (Status s = impl->setup_output(settings); !s) {
    return s.error();
  }
  return std::unique_ptr<AudioReader>(new AudioReader(std::move(impl)));
}

const AudioInfo& AudioReader::info() const {
  return impl_->info;
}
int AudioReader::corrupt_packets() const {
  return impl_->corrupt_packets;
}
int AudioReader::sample_rate() const {
  return impl_->out_rate;
}
int AudioReader::channels() const {
  return impl_->out_channels;
}
SampleFormat AudioReader::format() const {
  return impl_->format;
}

Result<int> AudioReader::read(void* const* planes, int max_frames) {
  return impl_->read(planes, max_frames);
}

Result<int> AudioReader::read(void* interleaved, int max_frames) {
  if (impl_->format == SampleFormat::kFloatPlanar && impl_->out_channels > 1) {
    return make_error(ErrorKind::kUsage, "planar audio needs one buffer per channel");
  }
  void* planes[1] = {interleaved};
  return impl_->read(planes, max_frames);
}

}  // namespace m4face::video
