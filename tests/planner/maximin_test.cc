#include "planner/maximin.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>

#include "core/random.h"
#include "plan_fixture.h"

namespace offsite {
namespace {

class MaxiMinTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { town_ = new testing::TownModel(testing::MakeTownModel()); }
  static void TearDownTestSuite() { delete town_; }
  static testing::TownModel* town_;
};
testing::TownModel* MaxiMinTest::town_ = nullptr;

TEST_F(MaxiMinTest, IncrementalStateMatchesRecomputation) {
  const VisibilityModel& m = *town_->model;
  ASSERT_GT(m.num_views(), 200u);
  ReconstructabilityState st(m, true);
  Random rng(9);
  for (int step = 0; step < 400; ++step) {
    const uint32_t v = static_cast<uint32_t>(rng.UniformInt(0, static_cast<int>(m.num_views()) - 1));
    if (st.selected(v)) st.Remove(v);
    else st.Add(v);
  }
  double total = 0;
  for (size_t s = 0; s < m.num_samples(); ++s) {
    ASSERT_NEAR(st.h(s), st.HFromScratch(s), 1e-9 * (1 + st.h(s)));
    total += st.h(s);
  }
  EXPECT_NEAR(st.H(), total, 1e-7 * (1 + total));
  // view_weight of an unselected view is the gain of adding it.
  for (uint32_t v = 0; v < m.num_views(); v += 37) {
    const double before = st.TotalExact();
    const double w = st.view_weight(v);
    if (st.selected(v)) {
      st.Remove(v);
      EXPECT_NEAR(before - st.TotalExact(), w, 1e-7 * (1 + before));
      st.Add(v);
    } else {
      st.Add(v);
      EXPECT_NEAR(st.TotalExact() - before, w, 1e-7 * (1 + before));
      st.Remove(v);
    }
  }
}

TEST_F(MaxiMinTest, Step1NeverTakesASampleBelowItsFloor) {
  const VisibilityModel& m = *town_->model;
  ReconstructabilityState st(m, true);
  const SampleFloors sample_floors = MakeSampleFloors(st, town_->threshold, MaxiMinOptions());
  const std::vector<double>& floors = sample_floors.h_floor;
  EXPECT_TRUE(sample_floors.view_floor.empty());  // min_views 0: no view floor
  const Step1Counts c = MinimizeRedundancy(&st, sample_floors, 1e-9);
  EXPECT_GT(c.removed, m.num_views() / 3);  // most candidates are redundant
  EXPECT_GT(c.kept, 0u);
  EXPECT_EQ(c.removed + c.kept, m.num_views());
  for (size_t s = 0; s < m.num_samples(); ++s) {
    ASSERT_GE(st.HFromScratch(s), floors[s] - 1e-7) << "sample " << s;
  }
  // Removing any single kept view would take some sample below its floor (step 1 is done).
  for (uint32_t v : st.SelectedViews()) {
    bool blocks = false;
    for (const uint32_t* it = m.ViewEntriesBegin(v); it != m.ViewEntriesEnd(v); ++it)
      blocks |= st.h(m.EntrySample(*it)) - st.contrib(*it) < floors[m.EntrySample(*it)] - 1e-9;
    EXPECT_TRUE(blocks) << "view " << v << " could still go";
  }
}

// The weak-sample floors: all_views keeps h(s, V), best_pair the best single pair's q (at most
// h(s, V)), none 0; samples that reach t_h keep t_h under every option.
TEST_F(MaxiMinTest, WeakFloorsFollowTheOption) {
  const VisibilityModel& m = *town_->model;
  ReconstructabilityState st(m, true);
  const double t = town_->threshold;
  MaxiMinOptions all, pair, none;
  pair.weak_floor = "best_pair";
  none.weak_floor = "none";
  const SampleFloors fa = MakeSampleFloors(st, t, all), fp = MakeSampleFloors(st, t, pair),
                     fn = MakeSampleFloors(st, t, none);
  size_t weak = 0, pair_below_all = 0;
  for (size_t s = 0; s < m.num_samples(); ++s) {
    if (st.h(s) >= t) {
      EXPECT_EQ(fa.h_floor[s], t);
      EXPECT_EQ(fp.h_floor[s], t);
      EXPECT_EQ(fn.h_floor[s], t);
      continue;
    }
    ++weak;
    EXPECT_EQ(fa.h_floor[s], st.h(s));
    EXPECT_EQ(fn.h_floor[s], 0.0);
    double best = 0;
    for (uint32_t e = m.SampleBegin(s); e < m.SampleEnd(s); ++e)
      for (uint32_t j = 0; j < m.SampleSize(s); ++j) best = std::max(best, double(m.QRow(e)[j]));
    EXPECT_NEAR(fp.h_floor[s], best, 1e-12);
    EXPECT_LE(fp.h_floor[s], fa.h_floor[s] + 1e-12);
    pair_below_all += fp.h_floor[s] < fa.h_floor[s] - 1e-9;
  }
  ASSERT_GT(weak, 0u) << "the town has no weak sample to test on";
  EXPECT_GT(pair_below_all, 0u);  // some weak sample is seen by more than one pair
  MaxiMinOptions bad;
  bad.weak_floor = "some";
  EXPECT_FALSE(bad.Check());
  bad = MaxiMinOptions();
  bad.min_views = -1;
  EXPECT_FALSE(bad.Check());
}

// A lower weak floor lets MaxiMin drop more views; every plan still keeps each floor.
TEST_F(MaxiMinTest, LowerWeakFloorsKeepFewerViews) {
  size_t previous = SIZE_MAX;
  for (const char* floor : {"all_views", "best_pair", "none"}) {
    MaxiMinOptions o;
    o.weak_floor = floor;
    const MaxiMinResult r = RunMaxiMin(*town_->model, town_->candidates.views, town_->threshold,
                                       town_->d_gsd, 0, true, o);
    EXPECT_EQ(r.step2.below_floor, 0u) << floor;
    EXPECT_LE(r.selected.size(), previous) << floor;
    previous = r.selected.size();
    ReconstructabilityState st(*town_->model, false);
    for (uint32_t v : r.selected) st.Add(v);
    for (size_t s = 0; s < town_->model->num_samples(); ++s)
      ASSERT_GE(st.HFromScratch(s), r.floors[s] - 1e-7) << floor << " sample " << s;
  }
  MaxiMinOptions all, none;
  none.weak_floor = "none";
  EXPECT_LT(RunMaxiMin(*town_->model, town_->candidates.views, town_->threshold, town_->d_gsd, 0,
                       true, none).selected.size(),
            RunMaxiMin(*town_->model, town_->candidates.views, town_->threshold, town_->d_gsd, 0,
                       true, all).selected.size());
}

// min_views k: after steps 1 and 2 every sample is seen by at least min(k, |views of V
// seeing it|) selected views, counted from scratch; a larger k keeps more views (on the town
// every sample that reaches t_h is seen by >= 4 views, so k binds from 5 on).
TEST_F(MaxiMinTest, MinViewsKeepsEverySampleSeenByEnoughViews) {
  const VisibilityModel& m = *town_->model;
  size_t previous = 0;
  for (int k : {0, 6, 10}) {
    MaxiMinOptions o;
    o.min_views = k;
    const MaxiMinResult r =
        RunMaxiMin(m, town_->candidates.views, town_->threshold, town_->d_gsd, 0, true, o);
    EXPECT_EQ(r.step2.below_floor, 0u);
    EXPECT_EQ(r.step2.below_min_views, 0u);
    std::vector<char> selected(m.num_views(), 0);
    for (uint32_t v : r.selected) selected[v] = 1;
    size_t short_samples = 0;
    for (size_t s = 0; s < m.num_samples(); ++s) {
      uint32_t seen = 0;
      for (uint32_t e = m.SampleBegin(s); e < m.SampleEnd(s); ++e) seen += selected[m.EntryView(e)];
      short_samples += seen < std::min<uint32_t>(k, m.SampleSize(s));
    }
    EXPECT_EQ(short_samples, 0u) << "k " << k;
    if (k > 0) {
      EXPECT_GT(r.selected.size(), previous) << "k " << k;
    }
    previous = r.selected.size();
  }
}

TEST_F(MaxiMinTest, Step2NeverLowersHAndKeepsTheViewCount) {
  MaxiMinOptions o;
  const MaxiMinResult r = RunMaxiMin(*town_->model, town_->candidates.views, town_->threshold,
                                     town_->d_gsd, 0, true, o);
  EXPECT_EQ(r.step2.views, r.step1.views);
  EXPECT_EQ(r.selected.size(), r.step1.views);
  EXPECT_GE(r.step2.H, r.step1.H);
  EXPECT_GT(r.step2_swaps, 0u);
  EXPECT_EQ(r.step2.below_floor, 0u);
  EXPECT_EQ(r.step1.below_floor, 0u);
  EXPECT_LE(r.step2_sweeps, o.max_sweeps);
  EXPECT_LT(r.step1.H, r.all.H);
  EXPECT_GT(r.all.views, r.step1.views);
  // Each sweep only ever swaps for a gain, so H rises monotonically.
  ReconstructabilityState st(*town_->model, false);
  for (uint32_t v : r.selected) st.Add(v);
  EXPECT_NEAR(st.TotalExact(), r.step2.H, 1e-6 * r.step2.H);
}

TEST_F(MaxiMinTest, NeighbourhoodSwapsKeepEveryFloorAndTheViewCount) {
  MaxiMinOptions seed_search, wide;
  wide.step2_search = "neighbourhood";
  const MaxiMinResult a = RunMaxiMin(*town_->model, town_->candidates.views, town_->threshold,
                                     town_->d_gsd, 0, true, seed_search);
  const MaxiMinResult b = RunMaxiMin(*town_->model, town_->candidates.views, town_->threshold,
                                     town_->d_gsd, 0, true, wide);
  EXPECT_EQ(b.step1.H, a.step1.H);  // step 1 does not depend on the search
  EXPECT_EQ(b.selected.size(), b.step1.views);
  EXPECT_GE(b.step2.H, b.step1.H);
  EXPECT_GT(b.step2_swaps, 0u);
  // Every sample keeps its floor, recomputed from scratch for the final set.
  ReconstructabilityState st(*town_->model, false);
  for (uint32_t v : b.selected) st.Add(v);
  for (size_t s = 0; s < town_->model->num_samples(); ++s)
    ASSERT_GE(st.HFromScratch(s), b.floors[s] - 1e-7) << "sample " << s;
  EXPECT_NEAR(st.TotalExact(), b.step2.H, 1e-6 * b.step2.H);
  // Its moves include the seed search's: it evaluates more swaps per seed.
  EXPECT_GT(b.step2_evaluated / b.step2_sweeps, a.step2_evaluated / a.step2_sweeps);
  MaxiMinOptions bad;
  bad.step2_search = "everything";
  EXPECT_FALSE(bad.Check());
}

TEST_F(MaxiMinTest, ViewBudgetGivesExactlyN) {
  MaxiMinOptions o;
  const MaxiMinResult base = RunMaxiMin(*town_->model, town_->candidates.views, town_->threshold,
                                        town_->d_gsd, 0, false, o);
  const int n1 = static_cast<int>(base.step1.views);
  for (int n : {n1 / 2, n1 + 25}) {
    const MaxiMinResult r = RunMaxiMin(*town_->model, town_->candidates.views, town_->threshold,
                                       town_->d_gsd, n, true, o);
    EXPECT_EQ(static_cast<int>(r.selected.size()), n);
    EXPECT_EQ(static_cast<int>(r.step2.views), n);
    EXPECT_GE(r.step2.H, r.budget.H);
    if (n < n1) {
      EXPECT_LT(r.budget.H, base.step1.H);
    }
    if (n > n1) {
      EXPECT_GT(r.budget.H, base.step1.H);
    }
  }
  EXPECT_THROW(RunMaxiMin(*town_->model, town_->candidates.views, town_->threshold, town_->d_gsd,
                          static_cast<int>(town_->model->num_views()) + 1, true, o),
               Error);
}

// Fixed views stay through step 1, a budget cut and step 2 (both searches); the others are
// selected around them: every floor holds, and fewer free views are needed than without
// them (the fixed views already give part of what the samples need).
TEST_F(MaxiMinTest, FixedViewsStayAndTheRestIsSelectedAroundThem) {
  const VisibilityModel& m = *town_->model;
  FixedViews fixed(m.num_views(), 0);
  size_t num_fixed = 0;
  for (uint32_t v = 0; v < m.num_views(); v += 5) {
    fixed[v] = 1;
    ++num_fixed;
  }
  MaxiMinOptions o;
  const MaxiMinResult free_run = RunMaxiMin(m, town_->candidates.views, town_->threshold,
                                            town_->d_gsd, 0, true, o);
  for (const char* search : {"seed", "neighbourhood"}) {
    o.step2_search = search;
    const MaxiMinResult r =
        RunMaxiMin(m, town_->candidates.views, town_->threshold, town_->d_gsd, 0, true, o, fixed);
    std::vector<char> selected(m.num_views(), 0);
    for (uint32_t v : r.selected) selected[v] = 1;
    for (uint32_t v = 0; v < m.num_views(); ++v) {
      if (fixed[v]) ASSERT_TRUE(selected[v]) << search << ": fixed view " << v << " left";
    }
    EXPECT_EQ(r.step2.below_floor, 0u) << search;
    EXPECT_GT(r.selected.size(), num_fixed) << search;  // the fixed views alone fall short
    EXPECT_LT(r.selected.size() - num_fixed, free_run.selected.size()) << search;
    ReconstructabilityState st(m, false);
    for (uint32_t v : r.selected) st.Add(v);
    for (size_t s = 0; s < m.num_samples(); ++s)
      ASSERT_GE(st.HFromScratch(s), r.floors[s] - 1e-7) << search << ": sample " << s;
  }
  // A budget cut never takes a fixed view, and cannot go below their number.
  o.step2_search = "seed";
  const int n = static_cast<int>(num_fixed) + 3;
  const MaxiMinResult cut =
      RunMaxiMin(m, town_->candidates.views, town_->threshold, town_->d_gsd, n, true, o, fixed);
  EXPECT_EQ(static_cast<int>(cut.selected.size()), n);
  size_t kept_fixed = 0;
  for (uint32_t v : cut.selected) kept_fixed += fixed[v];
  EXPECT_EQ(kept_fixed, num_fixed);
  EXPECT_THROW(RunMaxiMin(m, town_->candidates.views, town_->threshold, town_->d_gsd,
                          static_cast<int>(num_fixed) - 1, true, o, fixed),
               Error);
}

}  // namespace
}  // namespace offsite
