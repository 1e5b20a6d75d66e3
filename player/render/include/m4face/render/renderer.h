// The face renderer: OpenGL 3.3 core, Blinn-Phong with a key and a fill light, smooth
// normals, vertex colour x part colour x texture, 4x multisampling, labelled markers. The
// same code draws headless (OffscreenContext) and in a window (Window). Output is
// deterministic on a given GL implementation (bit-identical frames on Mesa's llvmpipe).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "m4face/face/face_model.h"
#include "m4face/fapu/result.h"
#include "m4face/render/context.h"
#include "m4face/render/image.h"

namespace m4face::render {

// Where the camera stands before the orbit: in front of the face (on +z), at its left side
// (+x, so the profile looks to the left of the picture), 35 degrees from the front toward
// the face's left, or in front and further back (head, neck and shoulders' start: a bust).
enum class View : uint8_t { kFront, kSide, kThreeQuarter, kBust };
std::string_view view_name(View v);                     // "front", "side", "three-quarter", "bust"
std::optional<View> parse_view(std::string_view name);  // the inverse; nullopt if unknown

// An axis-aligned box in model units.
struct Box {
  std::array<float, 3> min{0, 0, 0};
  std::array<float, 3> max{0, 0, 0};
};

// Where a face's features are, for framing it as a talking-head video does (model units,
// neutral pose): from the feature points.
struct FaceFrame {
  std::array<float, 3> eyes{0, 0, 0};  // between the pupils (3.5, 3.6)
  float chin_y = 0;                    // 2.1
  float hairline_y = 0;                // 11.1, else estimated from the eyes and the chin
  float half_width = 0;                // half the face's bounding box width
  float centre_z = 0;                  // the bounding box's centre depth: the orbit's centre
};
// The face's frame, or nullopt when it lacks the chin (2.1) or a pupil (3.5, 3.6), or the
// chin is not below the eyes.
std::optional<FaceFrame> face_frame(const face::FaceModel& face);

// A perspective camera. By default it frames the face like a talking-head video when the
// face has the feature points for it (see FaceFrame): chin to hairline fill 3/4 of the
// picture's height (a bust: 1/2), the eyes a little above the middle (44% from the top;
// a bust: 36%), widened when the picture is too narrow for the head, orbiting about the
// head's centre. Otherwise (or with fit_box, or a frame box) it frames a box: the face's
// neutral bounding box, looking at its centre.
struct Camera {
  View view = View::kFront;
  float yaw_deg = 0;    // orbit about the vertical axis; positive turns toward the face's left
  float pitch_deg = 0;  // orbit up (positive: looking from above), clamped to +-89
  float zoom = 1;       // > 1 moves closer; 1 fits the box with a small margin
  float fov_y_deg = 30;
  std::optional<Box> frame;  // box to frame instead of the face's bounding box
  bool fit_box = false;      // frame the bounding box even when the face has a FaceFrame
};

// A marked 3-D point: a disc of the colour with a dark rim, and an optional label to its
// right in a built-in 5x7 bitmap font (ASCII; lower case is drawn as upper case).
struct Marker {
  std::array<float, 3> position{0, 0, 0};  // model units
  std::array<uint8_t, 4> color{255, 40, 40, 255};
  std::string_view label;  // must stay valid during draw(); may be empty
};

// Colour number i of a palette of 16 well-separated opaque colours (cycling), for pictures
// that tell parts apart, such as the functional regions.
std::array<uint8_t, 4> distinct_color(int index);

struct DrawOptions {
  Camera camera;
  std::array<float, 4> background{0.20f, 0.21f, 0.23f, 1.0f};  // RGBA in [0, 1]
  // A picture behind the face instead of the plain background (nullptr: none), scaled to
  // cover the frame and centred. Uploaded when its address or size changes: keep it alive
  // and unchanged between frames.
  const Image* background_image = nullptr;
  std::span<const Marker> markers;
  float marker_radius_px = 0;  // 0: height / 120, at least 3
  int label_scale = 0;         // screen pixels per font pixel; 0: 1 below 400 lines, else 2
  // Markers behind the surface are left out with their labels (a CPU ray test against the
  // mesh per marker, O(#T) each); the others are drawn whole, on top.
  bool hide_occluded_markers = true;
  // Empty, or #V by 4 RGBA8: replaces vertex colour, part colour and texture (still lit),
  // e.g. for the regions picture.
  std::span<const uint8_t> vertex_colors;
};

// Area-weighted smooth vertex normals of a triangle mesh, written into `normals` (#V by 3,
// unit length; (0, 0, 1) for a vertex of no or only degenerate triangles). positions is
// #V by 3, triangles #T by 3 vertex indices, each < #V (the caller's invariant; triangles
// with an index out of range are skipped). weld is empty or #V: weld[v] <= v is the vertex
// whose normal v shares (see weld_coincident_vertices), so that a mesh split along UV seams
// shades smoothly across them. Scalar, allocates nothing.
void compute_smooth_normals(std::span<const float> positions, std::span<const uint32_t> triangles,
                            std::span<float> normals, std::span<const uint32_t> weld = {});

// For each vertex, the lowest-numbered vertex at exactly the same position with the same
// part (vertex_part: empty or #V), itself when there is none. Allocates; for load time.
std::vector<uint32_t> weld_coincident_vertices(std::span<const float> positions,
                                               std::span<const uint16_t> vertex_part);

struct RendererSettings {
  int samples = 4;  // multisampling: 1 (off), 2, 4 or 8, clamped to what GL offers
  // Triangles are lit on both sides and the nearest fragment wins. true: within each
  // part, the triangles that face the front camera in the neutral pose are drawn before
  // the others, so that most back faces behind them fail the depth test before they are
  // shaded (about 10% less GL time for the default head at 640x480 on llvmpipe). false:
  // the face's own order, the plain reference. The pictures are the same except where two
  // triangles of a part lie at exactly the same depth (then the other one is drawn).
  bool front_faces_first = true;
  // true: within each part (and each of front_faces_first's two groups) the triangles are
  // reordered so that those around a vertex are drawn one after another
  // (order_for_vertex_reuse): llvmpipe shades a vertex once for the triangles near each
  // other in the draw, so it shades fewer vertices more than once. false: that order left
  // as it is. The pictures are the same except at exact depth ties, as above.
  bool vertex_reuse_order = true;
  // true: back faces are culled in the parts that are outward shells (see
  // part_is_outward_shell; on the default head every part), which llvmpipe then neither
  // sets up nor rasterises: about a quarter less GL time per frame at 640x480
  // (bench_render_mp4 BM_RenderStages against BM_RenderStagesNoCull). A back face of such
  // a part shows only at a silhouette edge, a hole or a deep fold: a few pixels of a frame,
  // within the golden-image tolerance (test_render_cull; test_cli_render_same for the
  // default head). Other parts (a flat sheet, a mesh wound inconsistently or inside out)
  // stay two-sided. `m4face render` turns it on; the default keeps every back face.
  bool cull_back_faces = false;
};

// Reorders `triangles` (#T by 3 indices below vertex_count) for vertex reuse with Tipsify
// (Sander, Nehab and Barczak, "Fast triangle reordering for vertex locality and reduced
// overdraw", 2007): fans of the triangles around one vertex after another, each next vertex
// chosen among the last fan's so that its vertices are still among the last `cache`
// vertices used. Each triangle keeps its corners in their order (its winding). Linear time;
// allocates; for load time (RendererSettings::vertex_reuse_order).
void order_for_vertex_reuse(std::span<uint32_t> triangles, size_t vertex_count, uint32_t cache);

// Whether the triangles [first, first + count) of `triangles` (#T by 3 indices into
// `positions`, #V by 3) wind consistently (no edge used twice in one direction) and face
// outward: either they close (every edge is used both ways) around a positive signed
// volume, a solid whose back faces hide behind its front faces from any camera outside it
// (the default head's teeth and tongue, whose arches face their centroid on the inside;
// a torus), or the normals point away from the part's centroid for at least 75% of the
// area (the default head's skin: 81%, with its mouth, nostrils and ears; a sphere: 100%;
// a flat sheet: 50%; inside out: 0%). Such a part hides its own back faces except at its
// silhouette, its holes and deep folds, so culling them changes a few pixels of a frame.
// Allocates; for load time.
bool part_is_outward_shell(std::span<const float> positions, std::span<const uint32_t> triangles,
                           uint32_t first, uint32_t count);

// Draws a face. Create it with a GL context current, use it only while that context is
// current (one thread), and destroy it before the context. Movable, not copyable.
class Renderer {
 public:
  // Loads GL through get_proc and compiles the mesh shaders (the marker and label ones at
  // the first draw with markers). kUnsupported when the context lacks OpenGL 3.3 or
  // glGetString(GL_VERSION) is null.
  static Result<Renderer> create(GetProcAddressFn get_proc, const RendererSettings& settings = {});

  Renderer(Renderer&&) noexcept;
  Renderer& operator=(Renderer&&) noexcept;
  ~Renderer();

  // Validates the face (array sizes, vertex indices, part ranges, texture indices and
  // sizes; kInvalid naming the item) and uploads its topology, colours, UVs and textures
  // once. Safe on any FaceModel. UV (0, 0) is the bottom-left of a texture (OpenGL/OBJ
  // convention; Texture rows are stored top to bottom). The face's own normals are not
  // used: draw() derives smooth normals unless given some, sharing them between vertices
  // at the same neutral position in the same part (UV seams).
  Status set_face(const face::FaceModel& face);

  // Renders one frame into target. positions: #V by 3 model units, or empty for the neutral
  // face. normals: #V by 3, or empty to compute smooth normals from the positions. kUsage
  // for wrong sizes or no face; kUnsupported when the marker shaders, compiled for the
  // first frame with markers, fail. Allocates nothing in steady state (marker and label
  // buffers grow to the largest count seen).
  Status draw(std::span<const float> positions, std::span<const float> normals,
              const DrawOptions& options, const Target& target);

  // The face's neutral bounding box (model units), what the camera frames by default.
  Box face_box() const;
  std::string gl_description() const;

  struct Impl;

 private:
  explicit Renderer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// One call for a still picture, headless: creates an offscreen context of width x height
// on this thread, draws the face (positions as in Renderer::draw) and reads the frame back.
// Each call creates its own context (about 0.1 s); use OffscreenContext + Renderer for
// many frames.
Result<Image> render_still(const face::FaceModel& face, std::span<const float> positions,
                           const DrawOptions& options, int width, int height);

}  // namespace m4face::render
