// Sibson coordinates (CGAL) and the per-region weighted DFFD coefficients.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <thread>

#include "region_plan.h"
#include "sibson.h"
#include "test_helpers.h"

namespace m4face::deform {
namespace {

// Checks u >= 0, sum u = 1 and sum u_k p_k = q within tol, for every row.
void expect_sibson_properties(const std::vector<double>& sites, const std::vector<double>& queries,
                              const SparseRows& u, double tol) {
  ASSERT_EQ(u.rows(), queries.size() / 3);
  for (size_t q = 0; q < u.rows(); ++q) {
    double sum = 0, rx = 0, ry = 0, rz = 0;
    for (uint32_t e = u.offsets[q]; e < u.offsets[q + 1]; ++e) {
      const double w = u.weights[e];
      ASSERT_GE(w, 0.0) << "query " << q;
      sum += w;
      rx += w * sites[3 * u.indices[e]];
      ry += w * sites[3 * u.indices[e] + 1];
      rz += w * sites[3 * u.indices[e] + 2];
    }
    ASSERT_NEAR(sum, 1.0, 1e-12) << "query " << q;
    const double err =
        std::hypot(rx - queries[3 * q], ry - queries[3 * q + 1], rz - queries[3 * q + 2]);
    ASSERT_LE(err, tol) << "query " << q;
  }
}

TEST(Sibson, RandomSitesInABox) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<double> sites;
  for (int c = 0; c < 8; ++c) {
    sites.insert(sites.end(), {c & 1 ? 1.0 : -1.0, c & 2 ? 1.0 : -1.0, c & 4 ? 1.0 : -1.0});
  }
  for (int i = 0; i < 3 * 22; ++i) sites.push_back(u(rng));
  std::vector<double> queries;
  for (int i = 0; i < 3 * 500; ++i) queries.push_back(0.99 * u(rng));
  SparseRows rows;
  ASSERT_TRUE(sibson_coordinates(sites, queries, rows).ok());
  expect_sibson_properties(sites, queries, rows, 1e-9 * 2 * std::sqrt(3.0));
}

// Each row lists its neighbours in the order of the sites (not in the order of CGAL's
// vertex addresses, which changes from run to run and thread to thread), and the same
// sites and queries give the same rows, also when computed on several threads at once.
TEST(Sibson, RowsAreInSiteOrderAndTheSameOnEveryThread) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<double> sites;
  for (int c = 0; c < 8; ++c) {
    sites.insert(sites.end(), {c & 1 ? 1.0 : -1.0, c & 2 ? 1.0 : -1.0, c & 4 ? 1.0 : -1.0});
  }
  // A regular grid of sites (cospherical, degenerate) and random ones.
  for (int i = 0; i < 27; ++i)
    sites.insert(sites.end(), {0.5 * (i % 3 - 1), 0.5 * (i / 3 % 3 - 1), 0.5 * (i / 9 - 1)});
  for (int i = 0; i < 3 * 20; ++i) sites.push_back(u(rng));
  std::vector<double> queries;
  for (int i = 0; i < 3 * 400; ++i) queries.push_back(0.99 * u(rng));
  SparseRows a;
  ASSERT_TRUE(sibson_coordinates(sites, queries, a).ok());
  for (size_t q = 0; q < a.rows(); ++q)
    for (uint32_t e = a.offsets[q] + 1; e < a.offsets[q + 1]; ++e)
      ASSERT_LT(a.indices[e - 1], a.indices[e]) << "query " << q;
  SparseRows b[2];
  bool ok[2] = {false, false};
  {
    std::jthread t([&] { ok[1] = sibson_coordinates(sites, queries, b[1]).ok(); });
    ok[0] = sibson_coordinates(sites, queries, b[0]).ok();
  }
  for (int k = 0; k < 2; ++k) {
    ASSERT_TRUE(ok[k]);
    EXPECT_EQ(b[k].offsets, a.offsets);
    EXPECT_EQ(b[k].indices, a.indices);
    ASSERT_EQ(b[k].weights.size(), a.weights.size());
    EXPECT_EQ(b[k].weights, a.weights);  // bit for bit
  }
}

// The weights depend on the sites' positions alone: the same sites given in another order
// (so CGAL inserts them in another order and keeps its cells elsewhere in memory) give the
// same weight for each site, bit for bit. CGAL's own routine summed each neighbour's
// volume in the order of its cells' addresses and failed this in the last bits.
TEST(Sibson, WeightsAreTheSameBitForBitWhateverTheSitesOrder) {
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<double> sites;
  for (int c = 0; c < 8; ++c) {
    sites.insert(sites.end(), {c & 1 ? 1.0 : -1.0, c & 2 ? 1.0 : -1.0, c & 4 ? 1.0 : -1.0});
  }
  for (int i = 0; i < 3 * 60; ++i) sites.push_back(u(rng));
  std::vector<double> queries;
  for (int i = 0; i < 3 * 300; ++i) queries.push_back(0.99 * u(rng));
  const size_t ns = sites.size() / 3;
  std::vector<uint32_t> order(ns);
  for (size_t s = 0; s < ns; ++s) order[s] = static_cast<uint32_t>(s);
  std::shuffle(order.begin(), order.end(), rng);
  std::vector<double> shuffled(sites.size());
  for (size_t s = 0; s < ns; ++s)
    for (int k = 0; k < 3; ++k) shuffled[3 * s + k] = sites[3 * order[s] + k];
  SparseRows a, b;
  ASSERT_TRUE(sibson_coordinates(sites, queries, a).ok());
  ASSERT_TRUE(sibson_coordinates(shuffled, queries, b).ok());
  ASSERT_EQ(a.offsets, b.offsets);
  size_t differ = 0;
  for (size_t q = 0; q < a.rows(); ++q) {
    std::vector<std::pair<uint32_t, double>> ra, rb;
    for (uint32_t e = a.offsets[q]; e < a.offsets[q + 1]; ++e)
      ra.emplace_back(a.indices[e], a.weights[e]);
    for (uint32_t e = b.offsets[q]; e < b.offsets[q + 1]; ++e)
      rb.emplace_back(order[b.indices[e]], b.weights[e]);
    std::sort(rb.begin(), rb.end());
    ASSERT_EQ(ra.size(), rb.size()) << "query " << q;
    for (size_t k = 0; k < ra.size(); ++k) {
      ASSERT_EQ(ra[k].first, rb[k].first) << "query " << q;
      if (ra[k].second != rb[k].second) ++differ;
    }
  }
  EXPECT_EQ(differ, 0u) << "weights that differ in some bit, of " << a.weights.size();
}

TEST(Sibson, QueryOnASiteHasOneNeighbour) {
  std::vector<double> sites;
  for (int c = 0; c < 8; ++c) {
    sites.insert(sites.end(), {c & 1 ? 1.0 : -1.0, c & 2 ? 1.0 : -1.0, c & 4 ? 1.0 : -1.0});
  }
  sites.insert(sites.end(), {0.1, 0.2, 0.3, -0.4, 0.1, 0.0});
  const std::vector<double> queries{0.1, 0.2, 0.3};
  SparseRows rows;
  ASSERT_TRUE(sibson_coordinates(sites, queries, rows).ok());
  ASSERT_EQ(rows.offsets[1], 1u);
  EXPECT_EQ(rows.indices[0], 8u);
  EXPECT_EQ(rows.weights[0], 1.0);
}

TEST(Sibson, CoincidentSitesShareTheirCoordinate) {
  std::vector<double> sites;
  for (int c = 0; c < 8; ++c) {
    sites.insert(sites.end(), {c & 1 ? 1.0 : -1.0, c & 2 ? 1.0 : -1.0, c & 4 ? 1.0 : -1.0});
  }
  sites.insert(sites.end(), {0.2, 0.2, 0.2, 0.2, 0.2, 0.2});
  const std::vector<double> queries{0.2, 0.2, 0.2};
  SparseRows rows;
  ASSERT_TRUE(sibson_coordinates(sites, queries, rows).ok());
  ASSERT_EQ(rows.offsets[1], 2u);
  EXPECT_DOUBLE_EQ(rows.weights[0], 0.5);
  EXPECT_DOUBLE_EQ(rows.weights[1], 0.5);
}

TEST(Sibson, RejectsOutsideHullAndDegenerateSites) {
  std::vector<double> sites;
  for (int c = 0; c < 8; ++c) {
    sites.insert(sites.end(), {c & 1 ? 1.0 : -1.0, c & 2 ? 1.0 : -1.0, c & 4 ? 1.0 : -1.0});
  }
  SparseRows rows;
  const std::vector<double> outside{3, 0, 0};
  const Status s = sibson_coordinates(sites, outside, rows);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().kind, ErrorKind::kInvalid);
  const std::vector<double> flat{0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0};
  EXPECT_FALSE(sibson_coordinates(flat, std::vector<double>{0.5, 0.5, 0}, rows).ok());
  EXPECT_FALSE(sibson_coordinates(std::vector<double>{0, 0, 0}, outside, rows).ok());
  const std::vector<double> nan_query{std::nan(""), 0, 0};
  EXPECT_FALSE(sibson_coordinates(sites, nan_query, rows).ok());
}

// Every vertex of every region of the procedural head: Sibson coordinates with respect to
// the region's control points and box corners are non-negative, sum to 1 and reproduce
// the vertex within 1e-9 of the region size.
TEST(Sibson, ProceduralHeadRegionsHaveLinearPrecision) {
  const face::FaceModel& f = test::procedural_head();
  const ControlPointDesign& d = test::procedural_design();
  auto plans = plan_regions(f, d, false);
  ASSERT_TRUE(plans.ok()) << plans.error().to_string();
  ASSERT_GE(plans->size(), 8u);
  std::vector<double> cp(3 * d.points.size());
  for (size_t c = 0; c < d.points.size(); ++c) {
    for (size_t k = 0; k < 3; ++k) cp[3 * c + k] = d.points[c].position[k];
  }
  for (const RegionPlan& p : plans.value()) {
    SCOPED_TRACE(std::string(face::region_name(p.region)));
    const std::vector<double> sites = sibson_sites(p, cp, p.box_lo, p.box_hi);
    std::vector<double> queries;
    for (uint32_t v : p.vertices)
      queries.insert(queries.end(), &f.positions[3 * v], &f.positions[3 * v] + 3);
    for (uint32_t c : p.outgoing) queries.insert(queries.end(), &cp[3 * c], &cp[3 * c] + 3);
    SparseRows u;
    ASSERT_TRUE(sibson_coordinates(sites, queries, u).ok());
    expect_sibson_properties(sites, queries, u, 1e-9 * p.size);
  }
}

TEST(RegionCoefficients, WeightedRowsSumToAtMostOneAndBoxCornersStay) {
  const face::FaceModel& f = test::procedural_head();
  const ControlPointDesign& d = test::procedural_design();
  auto plans = plan_regions(f, d, false);
  ASSERT_TRUE(plans.ok());
  std::vector<double> cp(3 * d.points.size());
  for (size_t c = 0; c < d.points.size(); ++c) {
    for (size_t k = 0; k < 3; ++k) cp[3 * c + k] = d.points[c].position[k];
  }
  for (const RegionPlan& p : plans.value()) {
    // A query at each of the 8 box corners: its row holds no moving point, so the DFFD
    // never moves a box point.
    const std::vector<double> sites = sibson_sites(p, cp, p.box_lo, p.box_hi);
    const std::vector<double> corners(sites.end() - 24, sites.end());
    for (size_t q = 0; q < 8; ++q) {
      for (size_t k = 0; k < 3; ++k) {
        EXPECT_TRUE(corners[3 * q + k] < p.box_lo[k] || corners[3 * q + k] > p.box_hi[k]);
      }
    }
    SparseRows rows;
    ASSERT_TRUE(region_coefficients(p, d, cp, corners, p.box_lo, p.box_hi, rows).ok());
    for (size_t q = 0; q < 8; ++q)
      EXPECT_EQ(rows.offsets[q + 1], rows.offsets[q]) << "corner " << q;
    // Weighted coefficients of the vertices: in [0, 1], summing to at most 1.
    std::vector<double> queries;
    for (uint32_t v : p.vertices)
      queries.insert(queries.end(), &f.positions[3 * v], &f.positions[3 * v] + 3);
    ASSERT_TRUE(region_coefficients(p, d, cp, queries, p.box_lo, p.box_hi, rows).ok());
    for (size_t q = 0; q < rows.rows(); ++q) {
      double sum = 0;
      for (uint32_t e = rows.offsets[q]; e < rows.offsets[q + 1]; ++e) {
        EXPECT_GE(rows.weights[e], 0.0);
        EXPECT_NE(d.points[rows.indices[e]].role, CpRole::kBorder);
        sum += rows.weights[e];
      }
      EXPECT_LE(sum, 1.0 + 1e-12);
    }
  }
}

TEST(RegionPlan, DriversComeBeforeTheRegionsTheyDrive) {
  const face::FaceModel& f = test::procedural_head();
  const ControlPointDesign& d = test::procedural_design();
  auto plans = plan_regions(f, d, false);
  ASSERT_TRUE(plans.ok());
  std::vector<int> position(face::kNumRegions, -1);
  for (size_t i = 0; i < plans->size(); ++i)
    position[static_cast<size_t>((*plans)[i].region)] = static_cast<int>(i);
  int passives = 0;
  for (const ControlPoint& cp : d.points) {
    if (cp.role != CpRole::kPassive) continue;
    ++passives;
    ASSERT_GE(position[static_cast<size_t>(cp.driver)], 0) << cp.name;
    ASSERT_GE(position[static_cast<size_t>(cp.region)], 0) << cp.name;
    EXPECT_LT(position[static_cast<size_t>(cp.driver)], position[static_cast<size_t>(cp.region)])
        << cp.name;
  }
  EXPECT_GE(passives, 4);
}

TEST(RegionPlan, RejectsACycleOfPassivePoints) {
  const face::FaceModel& f = test::procedural_head();
  ControlPointDesign d = test::procedural_design();
  ControlPoint a;
  a.name = "cycle.a";
  a.role = CpRole::kPassive;
  a.region = face::Region::kForehead;
  a.driver = face::Region::kNose;
  a.position = {0, 0, 0};
  ControlPoint b = a;
  b.name = "cycle.b";
  b.region = face::Region::kNose;
  b.driver = face::Region::kForehead;
  d.points.push_back(a);
  d.points.push_back(b);
  auto plans = plan_regions(f, d, false);
  ASSERT_FALSE(plans.ok());
  EXPECT_EQ(plans.error().kind, ErrorKind::kInvalid);
  EXPECT_NE(plans.error().message.find("cycle"), std::string::npos);
}

}  // namespace
}  // namespace m4face::deform
