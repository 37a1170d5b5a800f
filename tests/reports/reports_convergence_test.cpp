// Convergence fits: the order and its interval are right on known curves, and a fit is
// refused (with its reason) on curves where a straight line would mislead.

#include "reports/suite/convergence.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace cl;

namespace {

std::vector<CurvePoint> power_law(double c, double order, std::vector<double> xs,
                                  double noise = 0.0) {
    std::vector<CurvePoint> v;
    int k = 0;
    for (double x : xs) {
        // Deterministic +-noise wiggle (alternating sign) on log error.
        const double wiggle = noise * ((k++ % 2) ? 1.0 : -1.0);
        v.push_back({x, c * std::pow(x, order) * std::exp(wiggle), 0.0, false});
    }
    return v;
}

} // namespace

TEST(StudentT, TableAndExpansionMeet) {
    EXPECT_DOUBLE_EQ(student_t_975(1), 12.706);
    EXPECT_DOUBLE_EQ(student_t_975(10), 2.228);
    // The expansion continues the table: within its 3 printed decimals at 30 -> 31.
    EXPECT_NEAR(student_t_975(31), 2.040, 1e-3);
    EXPECT_NEAR(student_t_975(100000), 1.95996, 1e-4);
    EXPECT_TRUE(std::isnan(student_t_975(0)));
}

TEST(FitOrder, ExactPowerLawHasAZeroWidthInterval) {
    const OrderFit f = fit_order(power_law(2.0, -0.5, {1, 4, 16, 64, 256}));
    ASSERT_TRUE(f.fitted()) << f.reason;
    EXPECT_NEAR(f.order, -0.5, 1e-12); // exact data: slope recovered to rounding
    EXPECT_NEAR(f.lo, -0.5, 1e-9);
    EXPECT_NEAR(f.hi, -0.5, 1e-9);
    EXPECT_EQ(f.points, 5);
    EXPECT_NEAR(time_to_error(f, 2.0 * std::pow(100.0, -0.5)), 100.0, 1e-9);
}

TEST(FitOrder, NoisyPowerLawIntervalCoversTheTruthAndWidensWithNoise) {
    const OrderFit a = fit_order(power_law(1.0, -1.0, {1, 2, 4, 8, 16, 32}, 0.02));
    const OrderFit b = fit_order(power_law(1.0, -1.0, {1, 2, 4, 8, 16, 32}, 0.2));
    ASSERT_TRUE(a.fitted() && b.fitted());
    EXPECT_LT(a.lo, -1.0);
    EXPECT_GT(a.hi, -1.0);
    EXPECT_GT(b.hi - b.lo, a.hi - a.lo);
}

TEST(FitOrder, TwoPointsGiveNoOrder) {
    const OrderFit f = fit_order(power_law(1.0, -1.0, {1, 2}));
    EXPECT_FALSE(f.fitted());
    EXPECT_NE(f.reason.find("3 or more"), std::string::npos);
}

TEST(FitOrder, FlatCurveIsFlaggedNotFitted) {
    // A radiosity tolerance sweep whose error does not move: 0.0301, 0.0300, 0.0300.
    std::vector<CurvePoint> v = {
        {1e-2, 0.0301, 0, false}, {1e-3, 0.0300, 0, false}, {1e-4, 0.0300, 0, false}};
    const OrderFit f = fit_order(v);
    EXPECT_FALSE(f.fitted());
    EXPECT_NE(f.reason.find("flat"), std::string::npos) << f.reason;
}

TEST(FitOrder, ChangeWithinSeedNoiseIsFlat) {
    // 30% apart, but each point's seed spread is 0.1: not a real change.
    std::vector<CurvePoint> v = {
        {1, 0.30, 0.1, false}, {2, 0.25, 0.1, false}, {4, 0.23, 0.1, false}};
    EXPECT_NE(fit_order(v).reason.find("flat"), std::string::npos);
}

TEST(FitOrder, NonMonotoneCurveIsFlagged) {
    std::vector<CurvePoint> v = {
        {1, 1.0, 0, false}, {2, 0.5, 0, false}, {4, 0.8, 0, false}, {8, 0.2, 0, false}};
    const OrderFit f = fit_order(v);
    EXPECT_FALSE(f.fitted());
    EXPECT_NE(f.reason.find("not monotone"), std::string::npos) << f.reason;
}

TEST(FitOrder, TruthLimitedPointsAreLeftOut) {
    // The last two points sit on the truth's noise floor; with them the slope would bend to 0.
    auto v = power_law(1.0, -1.0, {1, 2, 4, 8, 16});
    v.push_back({32, 1.0 / 16, 0, true});
    v.push_back({64, 1.0 / 16, 0, true});
    const OrderFit f = fit_order(v);
    ASSERT_TRUE(f.fitted()) << f.reason;
    EXPECT_NEAR(f.order, -1.0, 1e-12);
    EXPECT_EQ(f.points, 5);
    for (auto& p : v)
        p.truth_limited = false;
    // The same points not marked: the fit is bent (this is what marking prevents).
    const OrderFit bent = fit_order(v);
    ASSERT_TRUE(bent.fitted()) << bent.reason;
    EXPECT_GT(bent.order, -0.9);
}

TEST(Increasing, TimeAxisMustGrowWithTheKnob) {
    EXPECT_TRUE(increasing({0.1, 0.2, 0.4}));
    EXPECT_FALSE(increasing({0.1, 0.3, 0.2})); // 4 spp took longer than 16 spp
}

TEST(Summaries, MedianMinMaxAndSpread) {
    const TimeSummary t = summarize_times({0.3, 0.1, 0.2, NAN});
    EXPECT_DOUBLE_EQ(t.median, 0.2);
    EXPECT_DOUBLE_EQ(t.min, 0.1);
    EXPECT_DOUBLE_EQ(t.max, 0.3);
    EXPECT_EQ(t.runs.size(), 4u);
    const MeanSpread m = mean_spread({1.0, 3.0});
    EXPECT_DOUBLE_EQ(m.mean, 2.0);
    EXPECT_DOUBLE_EQ(m.spread, std::sqrt(2.0));
}
