#include "media_check.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>

#include <unistd.h>

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/imgutils.h>
#include <libswscale/swscale.h>
}

namespace m4face::video::testing {

namespace fs = std::filesystem;

TempDir::TempDir(const std::string& name) {
  path_ = fs::path(M4FACE_BINARY_DIR) / "tests" / "video" / "tmp" /
          (name + "_" + std::to_string(::getpid()));
  fs::remove_all(path_);
  fs::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ec;
  fs::remove_all(path_, ec);
}

std::vector<std::string> TempDir::entries() const {
  return entries_of(path_.string());
}

std::vector<std::string> TempDir::entries_of(const std::string& folder) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(folder))
    names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

namespace {

void put16(std::ofstream& o, uint16_t v) {
  const char b[2] = {static_cast<char>(v & 0xff), static_cast<char>(v >> 8)};
  o.write(b, 2);
}
void put32(std::ofstream& o, uint32_t v) {
  put16(o, static_cast<uint16_t>(v & 0xffff));
  put16(o, static_cast<uint16_t>(v >> 16));
}

}  // namespace

void write_wav_pcm(const std::string& path, int rate, int channels,
                   const std::vector<int16_t>& samples) {
  const auto data_bytes = static_cast<uint32_t>(samples.size() * 2);
  std::ofstream o(path, std::ios::binary);
  o.write("RIFF", 4);
  put32(o, 36 + data_bytes);
  o.write("WAVEfmt ", 8);
  put32(o, 16);
  put16(o, 1);
  put16(o, static_cast<uint16_t>(channels));
  put32(o, static_cast<uint32_t>(rate));
  put32(o, static_cast<uint32_t>(rate * channels * 2));
  put16(o, static_cast<uint16_t>(channels * 2));
  put16(o, 16);
  o.write("data", 4);
  put32(o, data_bytes);
  for (int16_t v : samples) put16(o, static_cast<uint16_t>(v));
}

void write_wav(const std::string& path, int rate, int channels, double seconds, double hz) {
  const auto frames = static_cast<size_t>(std::lround(seconds * rate));
  std::vector<int16_t> samples;
  samples.reserve(frames * static_cast<size_t>(channels));
  for (size_t i = 0; i < frames; ++i) {
    const double v = 0.5 * std::sin(2 * M_PI * hz * static_cast<double>(i) / rate);
    for (int c = 0; c < channels; ++c)
      samples.push_back(static_cast<int16_t>(std::lround(v * 32767)));
  }
  write_wav_pcm(path, rate, channels, samples);
}

void make_frame(const FrameFormat& f, int64_t index, uint8_t* rgba) {
  const int box = std::max(8, f.height / 6);
  const int bx = static_cast<int>((index * 5) % std::max(1, f.width - box));
  const int by = static_cast<int>((index * 3) % std::max(1, f.height - box));
  for (int y = 0; y < f.height; ++y) {
    const int mem_row = f.rows == RowOrder::kTopDown ? y : f.height - 1 - y;
    uint8_t* row = rgba + mem_row * f.stride();
    for (int x = 0; x < f.width; ++x) {
      uint8_t* p = row + 4 * x;
      const bool in_box = x >= bx && x < bx + box && y >= by && y < by + box;
      p[0] = static_cast<uint8_t>(((x + index * 4) * 255 / f.width) & 0xff);
      p[1] = static_cast<uint8_t>(y * 255 / f.height);
      p[2] = in_box ? 230 : 60;
      p[3] = 255;
    }
  }
}

void make_textured_frame(const FrameFormat& f, int64_t index, uint8_t* rgba) {
  make_frame(f, index, rgba);
  for (int y = 0; y < f.height; ++y) {
    const int mem_row = f.rows == RowOrder::kTopDown ? y : f.height - 1 - y;
    uint8_t* row = rgba + mem_row * f.stride();
    for (int x = 0; x < f.width; ++x) {
      auto h =
          static_cast<uint32_t>((x + index * 4) * 73856093) ^ static_cast<uint32_t>(y * 19349663);
      h = (h ^ (h >> 13)) * 0x5bd1e995u;
      const int noise = static_cast<int>((h >> 24) & 31) - 16;
      for (int c = 0; c < 3; ++c) {
        row[4 * x + c] = static_cast<uint8_t>(std::clamp(row[4 * x + c] + noise, 0, 255));
      }
    }
  }
}

void make_head_like_frame(const FrameFormat& f, int64_t index, uint8_t* rgba) {
  const double t = static_cast<double>(index) / 25.0;
  const double cx = f.width * (0.5 + 0.02 * std::sin(2 * M_PI * 0.3 * t));
  const double cy = f.height * 0.5;
  const double rx = f.width * 0.22;
  const double ry = f.height * 0.38;
  const double mouth_h = f.height * (0.01 + 0.04 * (0.5 + 0.5 * std::sin(2 * M_PI * 3.0 * t)));
  for (int y = 0; y < f.height; ++y) {
    const int mem_row = f.rows == RowOrder::kTopDown ? y : f.height - 1 - y;
    uint8_t* row = rgba + mem_row * f.stride();
    for (int x = 0; x < f.width; ++x) {
      uint8_t* p = row + 4 * x;
      const double u = (x - cx) / rx;
      const double v = (y - cy) / ry;
      const double r2 = u * u + v * v;
      double r = 40 + 30.0 * y / f.height, g = 50 + 30.0 * y / f.height,
             b = 70 + 40.0 * y / f.height;
      if (r2 < 1) {
        const double shade = 0.55 + 0.45 * std::sqrt(1 - r2) * (0.8 - 0.2 * u - 0.1 * v);
        r = 235 * shade;
        g = 180 * shade;
        b = 150 * shade;
        const double mu = (x - cx) / (rx * 0.35);
        const double mv = (y - (cy + ry * 0.45)) / mouth_h;
        if (mu * mu + mv * mv < 1) {
          r = 90;
          g = 30;
          b = 35;
        }
      }
      p[0] = static_cast<uint8_t>(std::clamp(r, 0.0, 255.0));
      p[1] = static_cast<uint8_t>(std::clamp(g, 0.0, 255.0));
      p[2] = static_cast<uint8_t>(std::clamp(b, 0.0, 255.0));
      p[3] = 255;
    }
  }
}

std::vector<uint8_t> yuv420_round_trip(const uint8_t* rgba, int width, int height) {
  SwsContext* to = sws_getContext(width, height, AV_PIX_FMT_RGBA, width, height, AV_PIX_FMT_YUV420P,
                                  SWS_BILINEAR, nullptr, nullptr, nullptr);
  SwsContext* back = sws_getContext(width, height, AV_PIX_FMT_YUV420P, width, height,
                                    AV_PIX_FMT_RGBA, SWS_BILINEAR, nullptr, nullptr, nullptr);
  std::vector<uint8_t> yuv(static_cast<size_t>(width) * height * 3 / 2);
  uint8_t* planes[3] = {yuv.data(), yuv.data() + width * height,
                        yuv.data() + width * height * 5 / 4};
  const int strides[3] = {width, width / 2, width / 2};
  const uint8_t* src[1] = {rgba};
  const int src_stride[1] = {width * 4};
  sws_scale(to, src, src_stride, 0, height, planes, strides);
  std::vector<uint8_t> out(static_cast<size_t>(width) * height * 4);
  uint8_t* dst[1] = {out.data()};
  const int dst_stride[1] = {width * 4};
  sws_scale(back, planes, strides, 0, height, dst, dst_stride);
  sws_freeContext(to);
  sws_freeContext(back);
  return out;
}

std::vector<uint8_t> make_frame(const FrameFormat& f, int64_t index) {
  std::vector<uint8_t> v(f.bytes());
  make_frame(f, index, v.data());
  return v;
}

double psnr_rgb(const uint8_t* a, const uint8_t* b, int width, int height) {
  double se = 0;
  const int64_t n = static_cast<int64_t>(width) * height;
  for (int64_t i = 0; i < n; ++i) {
    for (int c = 0; c < 3; ++c) {
      const double d = static_cast<double>(a[4 * i + c]) - b[4 * i + c];
      se += d * d;
    }
  }
  const double mse = se / static_cast<double>(n * 3);
  return mse == 0 ? 99.0 : 10 * std::log10(255.0 * 255.0 / mse);
}

bool have_ffmpeg_cli() {
  return std::system("ffmpeg -hide_banner -version >/dev/null 2>&1") == 0;
}

namespace {

struct Decoder {
  AVCodecContext* ctx = nullptr;
  int index = -1;
  ~Decoder() { avcodec_free_context(&ctx); }
};

bool open_decoder(AVFormatContext* fmt, AVMediaType type, Decoder& d, StreamCheck& sc) {
  const AVCodec* codec = nullptr;
  d.index = av_find_best_stream(fmt, type, -1, -1, &codec, 0);
  if (d.index < 0) return true;
  AVStream* st = fmt->streams[d.index];
  sc.codec = avcodec_get_name(st->codecpar->codec_id);
  sc.frame_rate = av_q2d(st->avg_frame_rate);
  sc.width = st->codecpar->width;
  sc.height = st->codecpar->height;
  sc.sample_rate = st->codecpar->sample_rate;
  sc.channels = st->codecpar->ch_layout.nb_channels;
  sc.duration = st->duration == AV_NOPTS_VALUE
                    ? -1
                    : static_cast<double>(st->duration) * av_q2d(st->time_base);
  sc.start = st->start_time == AV_NOPTS_VALUE
                 ? 0
                 : static_cast<double>(st->start_time) * av_q2d(st->time_base);
  d.ctx = avcodec_alloc_context3(codec);
  avcodec_parameters_to_context(d.ctx, st->codecpar);
  d.ctx->pkt_timebase = st->time_base;
  return avcodec_open2(d.ctx, codec, nullptr) == 0;
}

}  // namespace

MediaCheck check_media(const std::string& path, const std::vector<int64_t>& keep_frames,
                       bool keep_audio) {
  MediaCheck mc;
  av_log_set_level(AV_LOG_QUIET);
  AVFormatContext* fmt = nullptr;
  if (avformat_open_input(&fmt, path.c_str(), nullptr, nullptr) < 0) {
    mc.error = "cannot open " + path;
    return mc;
  }
  avformat_find_stream_info(fmt, nullptr);
  mc.container = fmt->iformat->name;
  Decoder vd, ad;
  if (!open_decoder(fmt, AVMEDIA_TYPE_VIDEO, vd, mc.video) ||
      !open_decoder(fmt, AVMEDIA_TYPE_AUDIO, ad, mc.audio)) {
    mc.error = "cannot open a decoder";
    avformat_close_input(&fmt);
    return mc;
  }
  mc.frames.resize(keep_frames.size());
  AVPacket* pkt = av_packet_alloc();
  AVFrame* frame = av_frame_alloc();
  SwsContext* sws = nullptr;
  auto take = [&](Decoder& d, bool video) {
    while (avcodec_receive_frame(d.ctx, frame) == 0) {
      if (video) {
        for (size_t k = 0; k < keep_frames.size(); ++k) {
          if (keep_frames[k] != mc.video.decoded_frames) continue;
          sws = sws_getCachedContext(sws, frame->width, frame->height,
                                     static_cast<AVPixelFormat>(frame->format), frame->width,
                                     frame->height, AV_PIX_FMT_RGBA, SWS_BILINEAR, nullptr, nullptr,
                                     nullptr);
          std::vector<uint8_t>& out = mc.frames[k];
          out.assign(static_cast<size_t>(frame->width) * frame->height * 4, 0);
          uint8_t* dst[1] = {out.data()};
          int dst_stride[1] = {frame->width * 4};
          sws_scale(sws, frame->data, frame->linesize, 0, frame->height, dst, dst_stride);
        }
        ++mc.video.decoded_frames;
      } else {
        if (keep_audio && frame->format == AV_SAMPLE_FMT_FLTP) {
          const auto* s = reinterpret_cast<const float*>(frame->extended_data[0]);
          mc.audio_samples.insert(mc.audio_samples.end(), s, s + frame->nb_samples);
        }
        mc.audio.decoded_frames += frame->nb_samples;
      }
      av_frame_unref(frame);
    }
  };
  while (av_read_frame(fmt, pkt) >= 0) {
    Decoder* d = pkt->stream_index == vd.index   ? &vd
                 : pkt->stream_index == ad.index ? &ad
                                                 : nullptr;
    if (d) {
      avcodec_send_packet(d->ctx, pkt);
      take(*d, d == &vd);
    }
    av_packet_unref(pkt);
  }
  for (Decoder* d : {&vd, &ad}) {
    if (d->ctx) {
      avcodec_send_packet(d->ctx, nullptr);
      take(*d, d == &vd);
    }
  }
  sws_freeContext(sws);
  av_frame_free(&frame);
  av_packet_free(&pkt);
  avformat_close_input(&fmt);
  return mc;
}

}  // namespace m4face::video::testing
