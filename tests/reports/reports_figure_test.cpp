// A figure's Pareto front over several studies: which points no other point beats on both time
// and error, with truth-limited and failed points left out.

#include "reports/suite/study.h"

#include <gtest/gtest.h>

namespace cl {
namespace {

StudyPoint point(double seconds, double rmse) {
    StudyPoint p;
    p.seconds.median = seconds;
    p.rmse = rmse;
    return p;
}

TEST(Figure, ParetoFrontKeepsOnlyUndominatedPoints) {
    StudyOutcome a, b;
    a.points = {point(1, 0.1), point(4, 0.05), point(16, 0.025)};
    b.points = {point(0.5, 0.2), point(2, 0.04), point(8, 0.03)};
    const std::vector<FigureMember> members{{"a", &a}, {"b", &b}};
    const auto front = pareto_front(members);
    // By time: b0 (0.5 s), a0 (1 s, better than 0.2), b1 (2 s, 0.04), a2 (16 s, 0.025).
    // a1 (4 s, 0.05) is beaten by b1 (2 s, 0.04); b2 (8 s, 0.03) is not beaten: 0.03 < 0.04.
    ASSERT_EQ(front.size(), 5u);
    const std::vector<std::pair<size_t, size_t>> want{{1, 0}, {0, 0}, {1, 1}, {1, 2}, {0, 2}};
    for (size_t i = 0; i < front.size(); ++i) {
        EXPECT_EQ(front[i].member, want[i].first) << i;
        EXPECT_EQ(front[i].point, want[i].second) << i;
    }
}

TEST(Figure, ParetoFrontLeavesOutTruthLimitedAndFailedPoints) {
    StudyOutcome a;
    a.points = {point(1, 0.1), point(2, 0.001), point(3, 0.05)};
    a.points[1].truth_limited = true; // its error is the truth's: it must not win the front
    StudyPoint failed = point(0.1, NAN);
    failed.error = "render failed";
    a.points.push_back(failed);
    const auto front = pareto_front({{"a", &a}});
    ASSERT_EQ(front.size(), 2u);
    EXPECT_EQ(front[0].point, 0u);
    EXPECT_EQ(front[1].point, 2u);
    const std::string html = figure_html("f", {{"a", &a}});
    EXPECT_NE(html.find("truth-limited"), std::string::npos);
    EXPECT_NE(html.find("Pareto front"), std::string::npos);
}

} // namespace
} // namespace cl
