// Throughput of `m4face render` on the default head, 25 fps stream, by stage and whole,
// side by side with the PNG + ffmpeg workaround:
//   BM_RenderOnly    sample + drive + deform + GL draw + readback (one thread, the GL one;
//                    llvmpipe rasterises on it, as in `m4face render`)
//   BM_RenderOnePass the same at 640x480 with the renderer's triangles in the face's own
//                    order (RendererSettings::front_faces_first off)
//   BM_EncodeOnly    Mp4Writer on frames rendered beforehand (colour conversion + x264)
//   BM_M4faceRender  the whole `m4face render STREAM -o out.mp4 --quiet` (process run);
//                    BM_M4faceRenderBefore another build's (M4FACE_BENCH_BEFORE=PATH)
//   BM_PngFfmpeg     `m4face render --png-dir` then `ffmpeg -i frame_%06d.png` (same CRF and
//                    preset as m4face's defaults)
//
//   build/bench/bench_render_mp4 --benchmark_repetitions=5
//       --benchmark_enable_random_interleaving=true --benchmark_report_aggregates_only=true
// or tools/bench_render.sh. items_per_second is frames per second of wall time;
// cpu_ms_per_frame is the CPU of this process and its children per frame.
#include <benchmark/benchmark.h>

#include <sys/resource.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <string_view>
#include <thread>
#include <utility>
#include <vector>

#include "m4face/codec/stream.h"
#include "m4face/drive/driver.h"
#include "m4face/drive/timing.h"
#include "m4face/face/face_loader.h"
#include "m4face/render/offscreen.h"
#include "m4face/render/renderer.h"
#include "m4face/video/mp4_writer.h"
#include "media_check.h"

namespace m4face {
namespace {

constexpr int kStreamFrames = 400;  // 16 s at 25 fps, as in issue 18
constexpr double kFps = 25;

double cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  rusage ru{};
  getrusage(RUSAGE_CHILDREN, &ru);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9 +
         static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
         static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec) * 1e-6;
}

// Whether LP_NUM_THREADS came from the caller's environment (then the m4face processes
// run with it too) rather than from the tuning below (then they choose their own).
const bool g_lp_threads_given = std::getenv("LP_NUM_THREADS") != nullptr;

// The same process settings as `m4face render` (allocator, llvmpipe on the drawing
// thread), made before main starts any thread.
[[maybe_unused]] const bool g_tuned = [] {
  render::tune_process_for_offscreen_frames(0);
  return true;
}();

// A scratch folder in the build tree for the benchmark's files, removed at exit.
struct WorkDir {
  std::filesystem::path path = std::filesystem::path(M4FACE_BINARY_DIR) / "bench_tmp" /
                               ("render_mp4_" + std::to_string(getpid()));
  WorkDir() { std::filesystem::create_directories(path); }
  ~WorkDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
};
const WorkDir g_work;
const std::filesystem::path& work_dir() {
  return g_work.path;
}

// A talking-head-like stream: jaw, lip corners, lip raise and a slow head turn on sines.
const std::string& stream_path() {
  static const std::string path = [] {
    const std::string p = (work_dir() / "talk.fap").string();
    std::ofstream f(p);
    f << "2.1 bench " << kFps << " " << kStreamFrames << "\n";
    for (int k = 0; k < kStreamFrames; ++k) {
      for (int fap = 1; fap <= 68; ++fap)
        f << (fap == 3 || fap == 5 || fap == 6 || fap == 7 || fap == 49 ? 1 : 0)
          << (fap < 68 ? " " : "\n");
      const double s = std::sin(2 * M_PI * k / 11.0), h = std::sin(2 * M_PI * k / 90.0);
      f << k << " " << std::lround(500 * (0.5 + 0.5 * s)) << " " << std::lround(-150 * s) << " "
        << std::lround(200 * s) << " " << std::lround(200 * s) << " " << std::lround(30000 * h)
        << "\n";
    }
    return p;
  }();
  return path;
}

// 16 s of a 220 Hz tone, 16 kHz mono 16-bit PCM WAV: the stream's length, so that the
// whole command muxes audio as a user's run does (no frames held for the audio).
const std::string& audio_path() {
  static const std::string path = [] {
    const std::string p = (work_dir() / "talk.wav").string();
    constexpr int kRate = 16000;
    const auto samples = static_cast<uint32_t>(kRate * kStreamFrames / kFps);
    std::ofstream f(p, std::ios::binary);
    auto u32 = [&f](uint32_t v) { f.write(reinterpret_cast<const char*>(&v), 4); };
    auto u16 = [&f](uint16_t v) { f.write(reinterpret_cast<const char*>(&v), 2); };
    f.write("RIFF", 4);
    u32(36 + 2 * samples);
    f.write("WAVEfmt ", 8);
    u32(16);
    u16(1);  // PCM
    u16(1);  // mono
    u32(kRate);
    u32(2 * kRate);
    u16(2);
    u16(16);
    f.write("data", 4);
    u32(2 * samples);
    for (uint32_t i = 0; i < samples; ++i)
      u16(static_cast<uint16_t>(static_cast<int16_t>(8000 * std::sin(2 * M_PI * 220 * i / kRate))));
    return p;
  }();
  return path;
}

// A one-frame stream: its whole command is the start-up (and the end) of `m4face render`.
const std::string& one_frame_path() {
  static const std::string path = [] {
    const std::string p = (work_dir() / "one.fap").string();
    std::ofstream f(p);
    f << "2.1 one " << kFps << " 1\n";
    for (int fap = 1; fap <= 68; ++fap) f << (fap == 3 ? 1 : 0) << (fap < 68 ? " " : "\n");
    f << "0 300\n";
    return p;
  }();
  return path;
}

const face::FaceModel& default_face() {
  static const face::FaceModel face = [] {
    // M4FACE_BENCH_FACE=face.json: another face (an older default head, to compare).
    const char* other = std::getenv("M4FACE_BENCH_FACE");
    auto f = other && *other ? face::load_face(other) : face::load_default_face();
    if (!f.ok()) {
      std::fprintf(stderr, "bench_render_mp4: %s\n", f.error().to_string().c_str());
      std::exit(1);
    }
    return std::move(*f);
  }();
  return face;
}

// The GL entry points the next FrameSource's renderer gets (BM_RasterFloor's interposer),
// or null for the context's own.
render::GetProcAddressFn g_renderer_proc = nullptr;
render::GetProcAddressFn g_context_proc = nullptr;  // the context's, for the interposer

// Renders frames of the stream at kFps, as `m4face render` does.
class FrameSource {
 public:
  static std::unique_ptr<FrameSource> create(int w, int h, benchmark::State& state,
                                             int samples = 1,  // m4face render's default
                                             bool front_faces_first = true,
                                             bool cull = true,  // as `m4face render`
                                             bool reuse_order = true) {
    auto src = std::unique_ptr<FrameSource>(new FrameSource());
    auto ctx = render::OffscreenContext::create(w, h);
    if (!ctx.ok()) return state.SkipWithError(ctx.error().to_string().c_str()), nullptr;
    src->ctx_ = std::make_unique<render::OffscreenContext>(std::move(*ctx));
    render::RendererSettings rs;
    rs.samples = samples;
    rs.front_faces_first = front_faces_first;
    rs.cull_back_faces = cull;
    rs.vertex_reuse_order = reuse_order;
    g_context_proc = src->ctx_->get_proc_address();
    auto r = render::Renderer::create(
        g_renderer_proc ? g_renderer_proc : src->ctx_->get_proc_address(), rs);
    if (!r.ok()) return state.SkipWithError(r.error().to_string().c_str()), nullptr;
    src->renderer_ = std::make_unique<render::Renderer>(std::move(*r));
    if (Status st = src->renderer_->set_face(default_face()); !st.ok())
      return state.SkipWithError(st.error().to_string().c_str()), nullptr;
    auto d = drive::Driver::create(default_face());
    if (!d.ok()) return state.SkipWithError(d.error().to_string().c_str()), nullptr;
    src->driver_ = std::move(*d);
    src->positions_.resize(default_face().positions.size());
    src->rewind();
    return src;
  }
  void rewind() {
    auto s = codec::open_fap_stream(stream_path());
    stream_ = std::move(*s);
    sampler_ = std::make_unique<drive::FapSampler>(*stream_);
    next_ = 0;
  }
  // The next frame into rgba (w * h * 4 bytes), cycling through the stream.
  void render(uint8_t* rgba, size_t bytes) {
    drive();
    draw();
    (void)ctx_->read_pixels({rgba, bytes});
  }
  // The stages: sample + drive + deform (CPU), then GL drawing (finished by the readback).
  void drive() {
    if (next_ == kStreamFrames) rewind();
    (void)sampler_->sample(static_cast<double>(next_++) / kFps, values_);
    driver_->apply(values_, positions_, {});
  }
  void draw() { (void)renderer_->draw(positions_, {}, options_, ctx_->target()); }
  // A picture behind the face (DrawOptions::background_image; kept alive by the caller).
  void set_background(const render::Image* image) { options_.background_image = image; }
  Status read(uint8_t* rgba, size_t bytes) { return ctx_->read_pixels({rgba, bytes}); }
  // How many times llvmpipe runs the vertex shader for one draw of the next frame
  // (GL_ARB_pipeline_statistics_query), or -1 when the context cannot say.
  double vertex_shader_invocations() {
    using GenQueries = void (*)(int, unsigned*);
    using Query = void (*)(unsigned, unsigned);
    using EndQuery = void (*)(unsigned);
    using GetResult = void (*)(unsigned, unsigned, uint64_t*);
    using DeleteQueries = void (*)(int, const unsigned*);
    const auto proc = ctx_->get_proc_address();
    const auto gen = reinterpret_cast<GenQueries>(proc("glGenQueries"));
    const auto begin = reinterpret_cast<Query>(proc("glBeginQuery"));
    const auto end = reinterpret_cast<EndQuery>(proc("glEndQuery"));
    const auto get = reinterpret_cast<GetResult>(proc("glGetQueryObjectui64v"));
    const auto del = reinterpret_cast<DeleteQueries>(proc("glDeleteQueries"));
    if (!gen || !begin || !end || !get || !del) return -1;
    constexpr unsigned kVertexShaderInvocations = 0x82F0, kQueryResult = 0x8866;
    unsigned q = 0;
    gen(1, &q);
    drive();
    begin(kVertexShaderInvocations, q);
    draw();
    end(kVertexShaderInvocations);
    uint64_t n = 0;
    get(q, kQueryResult, &n);
    del(1, &q);
    return n > 0 ? static_cast<double>(n) : -1;
  }

 private:
  FrameSource() = default;
  std::unique_ptr<render::OffscreenContext> ctx_;
  std::unique_ptr<render::Renderer> renderer_;
  std::unique_ptr<drive::Driver> driver_;
  std::unique_ptr<codec::FapStream> stream_;
  std::unique_ptr<drive::FapSampler> sampler_;
  drive::FapValues values_;
  render::DrawOptions options_;
  std::vector<float> positions_;
  int next_ = 0;
};

// Renders and reads back one w x h frame per iteration; reports CPU ms per frame.
void time_renders(benchmark::State& state, FrameSource& src, int w, int h) {
  std::vector<uint8_t> rgba(static_cast<size_t>(w) * h * 4);
  const double cpu0 = cpu_seconds();
  for (auto _ : state) {
    src.render(rgba.data(), rgba.size());
    benchmark::DoNotOptimize(rgba.data());
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["cpu_ms_per_frame"] =
      1000 * (cpu_seconds() - cpu0) / static_cast<double>(state.iterations());
}

bool g_no_cull = false;                       // BM_RenderStagesNoCull
bool g_no_reuse = false;                      // BM_RenderStagesNoReuse
const render::Image* g_background = nullptr;  // BM_RenderStagesBackground

double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);  // llvmpipe runs on this thread
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

// Where a rendered frame's time goes, on the GL thread (llvmpipe with LP_NUM_THREADS=0,
// as in `m4face render`): drive_ms (sample + drive + deform), submit_ms (Renderer::draw:
// normals, upload, and llvmpipe's vertex shading, clipping and binning, which run inside
// the draw calls), raster_ms (the first readback: rasterising and shading the bins, then
// the copy), copy_ms (a second readback of the same frame: the copy alone) and vs_runs
// (vertex shader runs in one frame's draw: a count, the same on a busy machine).
void BM_RenderStages(benchmark::State& state) {
  const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
  auto src = FrameSource::create(w, h, state, 1, true, !g_no_cull, !g_no_reuse);
  if (!src) return;
  src->set_background(g_background);
  std::vector<uint8_t> rgba(static_cast<size_t>(w) * h * 4);
  double drive = 0, submit = 0, raster = 0, copy = 0;
  for (auto _ : state) {
    const double t0 = thread_cpu_s();
    src->drive();
    const double t1 = thread_cpu_s();
    src->draw();
    const double t2 = thread_cpu_s();
    (void)src->read(rgba.data(), rgba.size());
    const double t3 = thread_cpu_s();
    (void)src->read(rgba.data(), rgba.size());
    const double t4 = thread_cpu_s();
    drive += t1 - t0;
    submit += t2 - t1;
    raster += t3 - t2;
    copy += t4 - t3;
    benchmark::DoNotOptimize(rgba.data());
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["drive_ms"] = 1000 * drive / n;
  state.counters["submit_ms"] = 1000 * submit / n;
  state.counters["raster_ms"] = 1000 * raster / n;
  state.counters["copy_ms"] = 1000 * copy / n;
  state.counters["vs_runs"] = src->vertex_shader_invocations();
  state.SetItemsProcessed(state.iterations());
}

// BM_RenderStages/640/480 with every back face drawn (RendererSettings::cull_back_faces
// off, the renderer's default; `m4face render` culls those of the outward shells).
void BM_RenderStagesNoCull(benchmark::State& state) {
  g_no_cull = true;
  BM_RenderStages(state);
  g_no_cull = false;
}

// BM_RenderStages/640/480 with the triangles of each part in front_faces_first's order
// alone (RendererSettings::vertex_reuse_order off): what the reordering for vertex reuse
// saves.
void BM_RenderStagesNoReuse(benchmark::State& state) {
  g_no_reuse = true;
  BM_RenderStages(state);
  g_no_reuse = false;
}

// BM_RenderStages with a picture of the frame's size behind the face: one more full-frame
// pass on llvmpipe (a textured triangle over the whole frame), the least that a colour
// conversion on the GL side would add to the render thread.
void BM_RenderStagesBackground(benchmark::State& state) {
  const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
  render::Image image(w, h);
  for (size_t i = 0; i < image.rgba.size(); ++i) image.rgba[i] = static_cast<uint8_t>(i * 7 % 251);
  g_background = &image;
  BM_RenderStages(state);
  g_background = nullptr;
}

// BM_RasterFloor: BM_RenderStages with the renderer's GL calls changed behind its back (a
// bench-only interposer on the entry points it loads; the renderer and the command are
// untouched), to split the raster time into our shading, our overdraw and llvmpipe's own
// fixed cost:
//   ours         as BM_RenderStages (the reference of the same run)
//   flat_fs      every mesh fragment shader replaced by one writing a constant colour (the
//                linker then drops the varyings too): what our fragment shading costs
//   no_depth     GL_DEPTH_TEST never enabled (the draw order decides): the depth test's cost
//   no_blend     GL_BLEND never enabled (the blended parts drawn opaque)
//   no_PART      the draws of one part left out (skin; hair = hair + hair_fringe; eyes;
//                mouth = teeth + tongue; brows = eyebrows + eyelashes)
//   empty        no mesh draw at all: clear + readback, llvmpipe's floor for a frame
//   flat_empty_z flat_fs and no_depth together (the cheapest the face's triangles can be)
namespace probe {

struct Variant {
  const char* name;
  bool flat_fs = false, no_depth = false, no_blend = false;
  std::vector<std::string> skip;  // parts (FaceModel::Part::name) not drawn
  bool skip_all = false;
};
const std::vector<Variant>& variants() {
  const std::vector<std::string> none;
  static const std::vector<Variant> v = {
      {"ours", false, false, false, none, false},
      {"flat_fs", true, false, false, none, false},
      {"no_depth", false, true, false, none, false},
      {"no_blend", false, false, true, none, false},
      {"no_skin", false, false, false, {"skin"}, false},
      {"no_hair", false, false, false, {"hair", "hair_fringe"}, false},
      {"no_eyes", false, false, false, {"eye_left", "eye_right"}, false},
      {"no_mouth", false, false, false, {"teeth_upper", "teeth_lower", "tongue"}, false},
      {"no_brows", false, false, false, {"eyebrows", "eyelashes"}, false},
      {"empty", false, false, false, none, true},
      {"flat_empty_z", true, true, false, none, false},
  };
  return v;
}

const Variant* g_variant = nullptr;
std::vector<std::pair<size_t, size_t>> g_skipped;  // [first, end) triangle ranges
std::vector<unsigned> g_fragment_shaders;

constexpr unsigned kFragmentShader = 0x8B30, kDepthTest = 0x0B71, kBlend = 0x0BE2;
using CreateShaderFn = unsigned (*)(unsigned);
using ShaderSourceFn = void (*)(unsigned, int, const char* const*, const int*);
using EnableFn = void (*)(unsigned);
using DrawElementsFn = void (*)(unsigned, int, unsigned, const void*);

// The context's entry point `name` (the same for every context of the library).
template <class Fn>
Fn real(const char* name) {
  return reinterpret_cast<Fn>(g_context_proc(name));
}

unsigned create_shader(unsigned kind) {
  const unsigned s = real<CreateShaderFn>("glCreateShader")(kind);
  if (kind == kFragmentShader) g_fragment_shaders.push_back(s);
  return s;
}
void shader_source(unsigned s, int n, const char* const* src, const int* len) {
  static const char* const kFlat =
      "#version 330 core\nout vec4 o_color;\n"
      "void main() { o_color = vec4(0.7, 0.55, 0.45, 1.0); }\n";
  const bool fragment = std::find(g_fragment_shaders.begin(), g_fragment_shaders.end(), s) !=
                        g_fragment_shaders.end();
  // The mesh programs' fragment shader (the only one reading u_material).
  if (g_variant->flat_fs && fragment && n == 1 && len == nullptr &&
      std::string_view(src[0]).find("u_material") != std::string_view::npos) {
    src = &kFlat;
  }
  real<ShaderSourceFn>("glShaderSource")(s, n, src, len);
}
void enable(unsigned cap) {
  if ((cap == kDepthTest && g_variant->no_depth) || (cap == kBlend && g_variant->no_blend)) return;
  real<EnableFn>("glEnable")(cap);
}
void draw_elements(unsigned mode, int count, unsigned type, const void* offset) {
  const size_t first = reinterpret_cast<size_t>(offset) / (3 * sizeof(uint32_t));
  if (g_variant->skip_all) return;
  for (const auto& [a, b] : g_skipped)
    if (first >= a && first < b) return;
  real<DrawElementsFn>("glDrawElements")(mode, count, type, offset);
}
void* proc(const char* name) {
  const std::string_view n(name);
  if (n == "glCreateShader") return reinterpret_cast<void*>(&create_shader);
  if (n == "glShaderSource") return reinterpret_cast<void*>(&shader_source);
  if (n == "glEnable") return reinterpret_cast<void*>(&enable);
  if (n == "glDrawElements") return reinterpret_cast<void*>(&draw_elements);
  return g_context_proc(name);
}

}  // namespace probe

void BM_RasterFloor(benchmark::State& state, const probe::Variant& v) {
  probe::g_variant = &v;
  probe::g_skipped.clear();
  probe::g_fragment_shaders.clear();
  for (const face::Part& p : default_face().parts)
    if (std::find(v.skip.begin(), v.skip.end(), p.name) != v.skip.end())
      probe::g_skipped.emplace_back(p.first_triangle, size_t{p.first_triangle} + p.triangle_count);
  if (probe::g_skipped.size() != v.skip.size())
    return state.SkipWithError("the face lacks a part the variant leaves out");
  g_renderer_proc = &probe::proc;
  BM_RenderStages(state);
  g_renderer_proc = nullptr;
}

void BM_RenderOnly(benchmark::State& state) {
  const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
  auto src = FrameSource::create(w, h, state);
  if (src) time_renders(state, *src, w, h);
}

// Render only at 640x480 in the renderer's plain reference order (one pass, part order;
// RendererSettings::front_faces_first false), to compare with BM_RenderOnly/640/480.
void BM_RenderOnePass(benchmark::State& state) {
  auto src = FrameSource::create(640, 480, state, 1, false);
  if (src) time_renders(state, *src, 640, 480);
}

// Sample + drive + deform only (no GL).
void BM_DriveOnly(benchmark::State& state) {
  auto src = FrameSource::create(64, 64, state);
  if (!src) return;
  for (auto _ : state) src->drive();
  state.SetItemsProcessed(state.iterations());
}

// Render only at 640x480 with multisampling `samples` = range(0) (m4face render: 1, off;
// the renderer's own default and m4face play: 4).
void BM_RenderSamples(benchmark::State& state) {
  auto src = FrameSource::create(640, 480, state, static_cast<int>(state.range(0)));
  if (src) time_renders(state, *src, 640, 480);
}

// Encodes kStreamFrames rendered frames (100 distinct ones, cycled) per iteration, open
// to finish, with the settings of `m4face render` (defaults, one x264 thread per core).
void BM_EncodeOnly(benchmark::State& state) {
  const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
  const size_t bytes = static_cast<size_t>(w) * h * 4;
  constexpr int kDistinct = 100;
  std::vector<uint8_t> frames(bytes * kDistinct);
  {
    auto src = FrameSource::create(w, h, state);
    if (!src) return;
    for (int i = 0; i < kDistinct; ++i) src->render(frames.data() + bytes * i, bytes);
  }
  video::Mp4Settings ms;
  ms.frame.width = w;
  ms.frame.height = h;
  ms.x264_threads = std::clamp(static_cast<int>(std::thread::hardware_concurrency()), 1, 16);
  const std::string out = (work_dir() / "encode.mp4").string();
  const double cpu0 = cpu_seconds();
  for (auto _ : state) {
    auto writer = video::Mp4Writer::open(out, ms);
    if (!writer.ok()) return state.SkipWithError(writer.error().to_string().c_str());
    for (int i = 0; i < kStreamFrames; ++i)
      (void)(*writer)->write_frame(frames.data() + bytes * (i % kDistinct));
    if (Status st = (*writer)->finish(); !st.ok())
      return state.SkipWithError(st.error().to_string().c_str());
  }
  state.SetItemsProcessed(state.iterations() * kStreamFrames);
  state.counters["cpu_ms_per_frame"] =
      1000 * (cpu_seconds() - cpu0) / static_cast<double>(state.iterations() * kStreamFrames);
}

bool run_command(const std::string& cmd, benchmark::State& state) {
  // This process's LP_NUM_THREADS=0 (g_tuned) is not the command's: it runs as a user's.
  const std::string run = g_lp_threads_given ? cmd : "env -u LP_NUM_THREADS " + cmd;
  if (std::system(run.c_str()) != 0) {
    state.SkipWithError(("failed: " + cmd).c_str());
    return false;
  }
  return true;
}

std::string size_arg(benchmark::State& state) {
  return std::to_string(state.range(0)) + "x" + std::to_string(state.range(1));
}

// The whole command, as a user runs it: the 400-frame stream with its audio; `cli` is
// this build's m4face, or another (BM_M4faceRenderBefore).
void render_whole_command(benchmark::State& state, const std::string& cli) {
  default_face();  // fails early when the head is not built
  const std::string out = (work_dir() / "render.mp4").string();
  const std::string cmd = std::string("'") + cli + "' render '" + stream_path() + "' --audio '" +
                          audio_path() + "' --quiet --size " + size_arg(state) + " -o '" + out +
                          "'";
  const double cpu0 = cpu_seconds();
  for (auto _ : state) {
    if (!run_command(cmd, state)) return;
  }
  state.SetItemsProcessed(state.iterations() * kStreamFrames);
  state.counters["cpu_ms_per_frame"] =
      1000 * (cpu_seconds() - cpu0) / static_cast<double>(state.iterations() * kStreamFrames);
}
void BM_M4faceRender(benchmark::State& state) {
  render_whole_command(state, M4FACE_CLI_PATH);
}

// Start-up: the whole command on a one-frame stream (library loading, stream, face and
// coefficient cache, encoder and audio probe, GL context, shaders, one frame, finish).
// items_per_second is runs per second; ms_per_run is the figure.
void startup(benchmark::State& state, const std::string& cli) {
  default_face();
  const std::string out = (work_dir() / "one.mp4").string();
  const std::string cmd = std::string("'") + cli + "' render '" + one_frame_path() + "' --audio '" +
                          audio_path() + "' --audio-tail cut --quiet --size " + size_arg(state) +
                          " -o '" + out + "'";
  for (auto _ : state) {
    if (!run_command(cmd, state)) return;
  }
  state.SetItemsProcessed(state.iterations());
}
void BM_Startup(benchmark::State& state) {
  startup(state, M4FACE_CLI_PATH);
}

// Library loading alone: `m4face --version` (the program and every library it links,
// before main; not libOSMesa and LLVM, which `render` loads on a thread of its own).
void BM_StartupLibraries(benchmark::State& state) {
  const std::string cmd = std::string("'") + M4FACE_CLI_PATH + "' --version >/dev/null";
  for (auto _ : state) {
    if (!run_command(cmd, state)) return;
  }
  state.SetItemsProcessed(state.iterations());
}

// 50 short streams (10 frames each, 0.4 s at 25 fps, 640x480): range(0) = 0 renders them
// with one `m4face render` process each (a shell loop), 1 with one batch process
// (`m4face render *.fap --out-dir DIR`). items_per_second is streams per second.
constexpr int kBatchStreams = 50, kBatchFrames = 10;
std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}
void BM_Batch50(benchmark::State& state) {
  default_face();
  const auto in = work_dir() / "batch_in";
  const auto out = work_dir() / "batch_out";
  std::filesystem::create_directories(in);
  for (int i = 0; i < kBatchStreams; ++i) {
    std::ofstream f(in / ("s" + std::to_string(100 + i) + ".fap"));
    f << "2.1 short " << kFps << " " << kBatchFrames << "\n";
    for (int k = 0; k < kBatchFrames; ++k) {
      for (int fap = 1; fap <= 68; ++fap) f << (fap == 3 ? 1 : 0) << (fap < 68 ? " " : "\n");
      f << k << " " << (37 * (i + k)) % 600 << "\n";
    }
  }
  const std::string cli = std::string("'") + M4FACE_CLI_PATH + "'";
  const std::string cmd =
      state.range(0) == 0
          ? "for f in '" + in.string() + "'/*.fap; do b=${f##*/}; " + cli +
                " render \"$f\" --quiet -o '" + out.string() + "'/${b%.fap}.mp4 || exit 1; done"
          : cli + " render '" + in.string() + "'/*.fap --quiet --out-dir '" + out.string() + "'";
  for (auto _ : state) {
    std::filesystem::remove_all(out);
    std::filesystem::create_directories(out);
    if (!run_command("bash -c " + shell_quote(cmd), state)) return;
  }
  state.SetItemsProcessed(state.iterations() * kBatchStreams);
}

// The workaround: PNG frames from m4face, then the ffmpeg tool with the same x264 settings.
void BM_PngFfmpeg(benchmark::State& state) {
  if (!video::testing::have_ffmpeg_cli())
    return state.SkipWithError("the ffmpeg command-line tool is not installed");
  default_face();
  const auto png = work_dir() / "png";
  const std::string out = (work_dir() / "workaround.mp4").string();
  const video::Mp4Settings defaults;
  const std::string render = std::string("'") + M4FACE_CLI_PATH + "' render '" + stream_path() +
                             "' --quiet --size " + size_arg(state) + " --png-dir '" + png.string() +
                             "'";
  const std::string encode = "ffmpeg -hide_banner -loglevel error -y -framerate 25 -i '" +
                             png.string() + "/frame_%06d.png' -c:v libx264 -preset " +
                             defaults.preset + " -crf " + std::to_string(defaults.crf) +
                             " -pix_fmt yuv420p -movflags +faststart '" + out + "'";
  const double cpu0 = cpu_seconds();
  for (auto _ : state) {
    std::filesystem::remove_all(png);
    if (!run_command(render, state) || !run_command(encode, state)) return;
  }
  state.SetItemsProcessed(state.iterations() * kStreamFrames);
  state.counters["cpu_ms_per_frame"] =
      1000 * (cpu_seconds() - cpu0) / static_cast<double>(state.iterations() * kStreamFrames);
}

void sizes(benchmark::internal::Benchmark* b) {
  b->Args({640, 480})->Args({1280, 720})->UseRealTime()->Unit(benchmark::kMillisecond);
}
BENCHMARK(BM_RenderOnly)->Apply(sizes)->MinTime(2.0);
BENCHMARK(BM_RenderStages)->Apply(sizes)->MinTime(2.0);
BENCHMARK(BM_RenderStagesBackground)->Apply(sizes)->MinTime(2.0);
BENCHMARK(BM_RenderStagesNoCull)
    ->Args({640, 480})
    ->UseRealTime()
    ->MinTime(2.0)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderStagesNoReuse)
    ->Args({640, 480})
    ->UseRealTime()
    ->MinTime(2.0)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderOnePass)->UseRealTime()->MinTime(2.0)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DriveOnly)->UseRealTime()->MinTime(1.0)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderSamples)
    ->Arg(2)
    ->Arg(4)
    ->UseRealTime()
    ->MinTime(2.0)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_EncodeOnly)->Apply(sizes)->Iterations(2);
BENCHMARK(BM_M4faceRender)->Apply(sizes)->Iterations(2);
BENCHMARK(BM_Startup)->Apply(sizes)->Iterations(5);
BENCHMARK(BM_Batch50)
    ->ArgName("batch")
    ->Arg(0)
    ->Arg(1)
    ->UseRealTime()
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_StartupLibraries)->UseRealTime()->Iterations(5)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PngFfmpeg)->Apply(sizes)->Iterations(2);

}  // namespace
}  // namespace m4face

// --write-inputs=DIR: writes the benchmark's 400-frame stream (talk.fap), its audio
// (talk.wav) and the one-frame stream (one.fap) into DIR and exits, for
// tools/bench_render.sh's M4FACE_TIMINGS runs of the same command.
int main(int argc, char** argv) {
  const std::string flag = "--write-inputs=";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a.rfind(flag, 0) != 0) continue;
    const std::filesystem::path dir = a.substr(flag.size());
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    for (const std::string* f :
         {&m4face::stream_path(), &m4face::audio_path(), &m4face::one_frame_path()})
      std::filesystem::copy_file(*f, dir / std::filesystem::path(*f).filename(),
                                 std::filesystem::copy_options::overwrite_existing, ec);
    if (ec) {
      std::fprintf(stderr, "bench_render_mp4: cannot write into %s: %s\n", dir.c_str(),
                   ec.message().c_str());
      return 1;
    }
    return 0;
  }
  // M4FACE_BENCH_BEFORE=PATH (another m4face, e.g. a copy of main's build/bin/m4face with
  // its lib/m4face beside it): BM_M4faceRenderBefore and BM_StartupBefore run that program
  // as BM_M4faceRender and BM_Startup run this build's, in the same run, interleaved.
  if (const char* before = std::getenv("M4FACE_BENCH_BEFORE"); before && *before) {
    const std::string cli = before;
    benchmark::RegisterBenchmark(
        "BM_M4faceRenderBefore",
        [cli](benchmark::State& st) { m4face::render_whole_command(st, cli); })
        ->Apply(m4face::sizes)
        ->Iterations(2);
    benchmark::RegisterBenchmark("BM_StartupBefore",
                                 [cli](benchmark::State& st) { m4face::startup(st, cli); })
        ->Apply(m4face::sizes)
        ->Iterations(5);
  }
  for (const m4face::probe::Variant& v : m4face::probe::variants())
    benchmark::RegisterBenchmark((std::string("BM_RasterFloor_") + v.name).c_str(),
                                 [&v](benchmark::State& st) { m4face::BM_RasterFloor(st, v); })
        ->Apply(m4face::sizes)
        ->MinTime(1.0);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
