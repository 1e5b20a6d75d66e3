// The coefficient cache: saved, reused, verified.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include <sys/stat.h>
#include <unistd.h>

#include "coefficient_cache.h"
#include "test_helpers.h"

namespace m4face::deform {
namespace {

namespace fs = std::filesystem;

fs::path fresh_dir(const char* name) {
  const fs::path dir = fs::path(M4FACE_BINARY_DIR) / "tests" / "deform" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::vector<float> frame(Deformer& def, const ControlPointDesign& d) {
  std::mt19937 rng(2);
  const std::vector<double> disp = test::random_displacements(d, 3, rng);
  std::vector<float> out(test::procedural_head().positions.size());
  def.apply(disp, {}, out, {});
  return out;
}

TEST(Cache, SavedThenReusedWithIdenticalResults) {
  const fs::path dir = fresh_dir("cache_reuse");
  const face::FaceModel& f = test::procedural_head();
  const ControlPointDesign& d = test::procedural_design();
  DeformSettings s;
  s.cache_dir = dir.string();
  auto first = test::make_deformer(f, d, s);
  EXPECT_FALSE(first->loaded_from_cache());
  const fs::path file = cache_path(s.cache_dir, coefficient_key(f, d, false));
  ASSERT_TRUE(fs::exists(file));
  EXPECT_FALSE(fs::exists(file.string() + ".tmp"));
  auto second = test::make_deformer(f, d, s);
  EXPECT_TRUE(second->loaded_from_cache());
  EXPECT_EQ(frame(*first, d), frame(*second, d));
}

TEST(Cache, KeyChangesWithTheFaceAndTheDesign) {
  const face::FaceModel& f = test::procedural_head();
  const ControlPointDesign& d = test::procedural_design();
  const uint64_t k = coefficient_key(f, d, false);
  EXPECT_EQ(k, coefficient_key(f, d, false));
  EXPECT_NE(k, coefficient_key(f, d, true));
  ControlPointDesign d2 = d;
  d2.points[3].weight *= 1.5;
  EXPECT_NE(k, coefficient_key(f, d2, false));
  face::FaceModel g = f;
  g.positions[10] += 0.01f;
  EXPECT_NE(k, coefficient_key(g, d, false));
}

TEST(Cache, CorruptOrForeignFilesAreRecomputed) {
  const fs::path dir = fresh_dir("cache_corrupt");
  const face::FaceModel& f = test::procedural_head();
  const ControlPointDesign& d = test::procedural_design();
  DeformSettings s;
  s.cache_dir = dir.string();
  auto clean = test::make_deformer(f, d, s);
  const std::vector<float> expected = frame(*clean, d);
  const fs::path file = cache_path(s.cache_dir, coefficient_key(f, d, false));
  std::vector<char> bytes(fs::file_size(file));
  std::ifstream(file, std::ios::binary)
      .read(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  auto plans = plan_regions(f, d, false);
  ASSERT_TRUE(plans.ok());
  const uint64_t key = coefficient_key(f, d, false);
  const std::span<const uint8_t> good(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
  ASSERT_TRUE(parse_coefficients(good, key, plans.value(), d).ok());
  // Every truncation, a flipped byte in the middle, another key: all rejected.
  for (size_t n = 0; n < bytes.size(); n += std::max<size_t>(1, bytes.size() / 97)) {
    ASSERT_FALSE(parse_coefficients(good.first(n), key, plans.value(), d).ok()) << n;
  }
  std::vector<uint8_t> flipped(good.begin(), good.end());
  flipped[flipped.size() / 2] ^= 0x40;
  EXPECT_FALSE(parse_coefficients(flipped, key, plans.value(), d).ok());
  EXPECT_FALSE(parse_coefficients(good, key + 1, plans.value(), d).ok());
  // A corrupted file on disk: create() recomputes, rewrites, and gives the same frame.
  {
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(flipped.data()),
              static_cast<std::streamsize>(flipped.size()));
  }
  auto again = test::make_deformer(f, d, s);
  EXPECT_FALSE(again->loaded_from_cache());
  // Recomputed coefficients agree to rounding, not bit for bit: CGAL's natural-neighbour
  // code sums the Voronoi volumes over a std::set of cells ordered by address, so the
  // heap's state decides the order of the additions.
  const std::vector<float> recomputed = frame(*again, d);
  ASSERT_EQ(recomputed.size(), expected.size());
  const double tol = 1e-6 * test::head_size(f);
  for (size_t i = 0; i < expected.size(); ++i) ASSERT_NEAR(recomputed[i], expected[i], tol) << i;
  auto third = test::make_deformer(f, d, s);
  EXPECT_TRUE(third->loaded_from_cache());
}

TEST(Cache, FolderNextToTheFace) {
  face::FaceModel f;
  EXPECT_EQ(cache_dir_next_to(f), "");
  f.source = "/data/faces/anna.json";
  EXPECT_EQ(cache_dir_next_to(f), "/data/faces");
  f.source = "anna.json";
  EXPECT_EQ(cache_dir_next_to(f), ".");
}

TEST(Cache, UnwritableFolderStillWorks) {
  // A folder under a regular file cannot be created by anyone, root included (a path such
  // as /nonexistent/... can be, and then holds a cache from the last run as root).
  const std::filesystem::path blocker = std::filesystem::temp_directory_path() /
                                        ("m4face_cache_blocker_" + std::to_string(::getpid()));
  std::ofstream(blocker) << "not a folder\n";
  DeformSettings s;
  s.cache_dir = (blocker / "m4face" / "cache").string();
  for (int run = 0; run < 2; ++run) {  // the second run finds no cache either
    auto def = test::make_deformer(test::procedural_head(), test::procedural_design(), s);
    ASSERT_NE(def, nullptr);
    EXPECT_FALSE(def->loaded_from_cache());
  }
  EXPECT_TRUE(std::filesystem::is_regular_file(blocker));
  std::filesystem::remove(blocker);
}

TEST(Cache, AFifoOrAnOversizedFileIsRefusedUnread) {
  const fs::path dir = fresh_dir("cache_fifo");
  const face::FaceModel& f = test::procedural_head();
  const ControlPointDesign& d = test::procedural_design();
  DeformSettings s;
  s.cache_dir = dir.string();
  // A FIFO where the cache file goes: opening it would wait for a writer forever.
  const fs::path file = cache_path(s.cache_dir, coefficient_key(f, d, false));
  ASSERT_EQ(::mkfifo(file.c_str(), 0600), 0);
  auto r = read_cache_file(file.string());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("not a regular file"), std::string::npos) << r.error().message;
  auto def = test::make_deformer(f, d, s);  // recomputes; returns instead of blocking
  ASSERT_NE(def, nullptr);
  EXPECT_FALSE(def->loaded_from_cache());
  // A regular file over the limit is refused by its size, before reading.
  const fs::path big = dir / "big.bin";
  std::ofstream(big, std::ios::binary) << std::string(4096, 'x');
  auto over = read_cache_file(big.string(), 4095);
  ASSERT_FALSE(over.ok());
  EXPECT_EQ(over.error().kind, ErrorKind::kLimitExceeded);
  EXPECT_NE(over.error().message.find("4096 bytes"), std::string::npos) << over.error().message;
  auto fits = read_cache_file(big.string(), 4096);
  ASSERT_TRUE(fits.ok());
  EXPECT_EQ(fits.value().size(), 4096u);
}

}  // namespace
}  // namespace m4face::deform
