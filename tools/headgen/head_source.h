// The default head's builder, shared pieces: a simple indexed mesh and the procedural
// parts added to the MakeHuman head (eyebrows, lashes, hair cap, colours; the teeth and
// the tongue are complete_face's, player/face).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "m4face/face/vec3.h"

namespace m4face::headgen {

// Vectors are player/face's (m4face/face/vec3.h), metres.
using namespace face::vec3_ops;
// normalize's fallback where a direction is asked of a zero vector.
inline constexpr Vec3 kZ{0, 0, 1};

// One part of the head: positions in metres (MPEG-4 frame), RGBA colours, optional UVs.
struct Mesh {
  std::vector<Vec3> positions;
  std::vector<std::array<float, 4>> colors;
  std::vector<std::array<float, 2>> uvs;  // empty or one per vertex
  std::vector<std::array<uint32_t, 3>> triangles;

  uint32_t add(Vec3 p, std::array<float, 4> c);
  // Adds a triangle wound so that its normal points along `outward`.
  void triangle(uint32_t a, uint32_t b, uint32_t c, Vec3 outward);
  void quad(uint32_t a, uint32_t b, uint32_t c, uint32_t d, Vec3 outward);
  // Area-weighted unit normals, (0, 0, 1) where a vertex has none: face::smooth_normals.
  std::vector<Vec3> vertex_normals() const;
  std::vector<uint32_t> flat_triangles() const;  // #T by 3
};

// The feature-point positions the procedural parts are fitted to (metres).
struct Anchors {
  Vec3 lip_upper_inner{}, lip_lower_inner{};      // 2.2, 2.3
  Vec3 lip_corner_left{}, lip_corner_right{};     // 2.4, 2.5
  std::array<Vec3, 3> brow_left{}, brow_right{};  // 4.1 4.3 4.5 / 4.2 4.4 4.6 (inner, top, outer)
  Vec3 hairline_mid{}, hairline_left{}, hairline_right{};  // 11.1, 11.3, 11.2
  Vec3 ear_top_left{}, ear_top_right{};                    // 10.1, 10.2
  Vec3 skull_back{};                                       // 11.6
};

// Keeps the part of the mesh where field >= 0 (one value per vertex), cutting triangles
// along the field's zero line so that the border is smooth. Kept vertices keep their
// order and come first (kept[v] is v's new index or -1); new vertices on cut edges follow,
// with positions and colours interpolated.
Mesh clip(const Mesh& m, const std::vector<double>& field, std::vector<int64_t>* kept = nullptr);

// Eyebrow ribbons just above the skin along 4.1-4.3-4.5 and mirror, with UVs for
// make_brow_texture (u along the brow from its inner end, v across from its lower edge)
// and white vertex colours (the texture holds the colour).
Mesh make_eyebrows(const Anchors& a, const Mesh& skin);

// An RGBA8 picture, rows top to bottom (row 0 is v = 1).
struct Image8 {
  uint32_t width = 0, height = 0;
  std::vector<uint8_t> rgba;
};
// Eyebrow hair: a few hundred strokes, rising at the brow's head and lying along it toward
// the tail, with a faint base; alpha falls off softly at every edge.
Image8 make_brow_texture();
// Upper eyelashes: dark tapered strands from the root line (v = 0) curving outward, longest
// toward the outer corner; transparent between them.
Image8 make_lash_texture();

// The eyeball's iris and cornea: the MakeHuman eye's iris is a bowl sunk 2 mm into the
// ball, whose far wall caught the key light as a large white blob on one eye. Inside the
// limbus (22 degrees from the gaze) the iris becomes a flat disc at the limbus's plane,
// each vertex where its UV puts it (the affine map the white next to the limbus follows),
// under a clear cornea added to the mesh (a polar grid on a sphere of half the ball's
// radius through the iris's rim, colour alpha 0) that carries the highlight: one small
// highlight on each iris, and a pupil that stays at the iris's centre seen from the side.
// Returns the ball's centre (a least-squares sphere fit).
Vec3 iris_under_cornea(Mesh& eye);

// The upper lid of one eye: its corners and the middle of its margin (feature points), and
// the eyeball's centre.
struct Lid {
  Vec3 inner{}, outer{}, upper{}, eye_centre{};
  const Mesh* eye = nullptr;  // the (rounded) eyeball
};
// Lash strips along the upper lid margins (where the skin hides the eyeball, seen from the
// front, from the inner to the outer corner), curving forward and up, with UVs for
// make_lash_texture (u along the lid from the inner corner, v from root to tip).
Mesh make_eyelashes(const Mesh& skin, const std::array<Lid, 2>& lids);

// A hair cap: the skin above the hairline, offset outward, thickest on top. `top` is the
// hair vertex over the top of the skull (feature point 11.5).
struct Hair {
  Mesh mesh;  // the cap, UVs for make_hair_texture, white vertex colours
  uint32_t top = 0;
  // Fine strands over the hairline on the forehead, temples and ears (make_fringe_texture, with
  // alpha: drawn blended): the cap's edge alone was a hard line.
  Mesh fringe;
};
// Hair strands over the cap's brown, opaque: wavy strands of varied lightness along v.
Image8 make_hair_texture();
// The fringe's strands: a soft base over the cap's edge and short fine strands combed down
// from it, transparent between them.
Image8 make_fringe_texture();
// The skin just below the hairline is tinted toward the hair (a soft hairline).
Hair make_hair(const Anchors& a, Mesh& skin, Vec3 skull_top);

// Skin colours: skin tone, lips (between the inner and outer lip contours), the mouth
// interior (found by flood fill from `mouth_seed` over inward-facing vertices), cheeks.
struct LipContours {
  std::vector<Vec3> upper_outer, upper_inner, lower_inner, lower_outer;  // left to right
};
// The MakeHuman lower lip is heavy (11.5 mm tall against the upper lip's 9.8 mm, and full):
// its vertices between the lower inner and outer contours come 12% closer to the slit and
// up to 1.2 mm back, fading out over 8 mm below the lip and from 30% of the way to the
// corners (further out, shift_jaw folded two triangles there); the slit
// (the inner contour) stays where it is.
void slim_lower_lip(Mesh& skin, const LipContours& lips);
void color_skin(Mesh& skin, const LipContours& lips, uint32_t mouth_seed, Vec3 head_centre,
                const std::array<Vec3, 2>& cheeks);

}  // namespace m4face::headgen
