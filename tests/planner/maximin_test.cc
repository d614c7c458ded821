#include "planner/maximin.h"

#include <gtest/gtest.h>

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
  const std::vector<double> floors = SampleFloors(st, town_->threshold);
  size_t weak = 0;
  for (size_t s = 0; s < floors.size(); ++s) weak += floors[s] < town_->threshold;
  const Step1Counts c = MinimizeRedundancy(&st, floors, 1e-9);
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

}  // namespace
}  // namespace offsite
