#pragma once
/// The report's one plotter: log-log SVG frames and series plot_colours, shared by the studies'
/// plots (study.cpp) and the break-point sweeps (breakpoint.cpp).

#include "reports/suite/junit.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <string>

namespace cl {

/// Series plot_colours of every study plot, in order.
inline constexpr const char* plot_colours[] = {"#1565c0", "#c62828", "#2e7d32", "#6a1b9a",
                                               "#ef6c00", "#00838f", "#4e342e"};

/// A log-log SVG frame over [x0, x1] x [y0, y1] (log10 units), padded to whole decades so the
/// axes read as powers of ten, with its grid and axis labels.
struct LogFrame {
    static constexpr double W = 560, H = 360, L = 60, B = 40;
    double x0, x1, y0, y1;
    LogFrame(double lx0, double lx1, double ly0, double ly1)
        : x0(std::floor(lx0)), x1(std::max(std::ceil(lx1), std::floor(lx0) + 1)),
          y0(std::floor(ly0)), y1(std::max(std::ceil(ly1), std::floor(ly0) + 1)) {}
    double px(double lx) const { return L + (lx - x0) / (x1 - x0) * (W - L - 10); }
    double py(double ly) const { return H - B - (ly - y0) / (y1 - y0) * (H - B - 10); }
    /// The opening tag, the grid and the labels; the caller closes with "</svg>".
    std::string open(const std::string& x_label, const std::string& y_label = "RMSE") const {
        std::string s = fmt::format("<svg width={} height={} xmlns='http://www.w3.org/2000/svg' "
                                    "style='background:#fff;border:1px solid #ccc'>",
                                    W, H);
        for (double d = x0; d <= x1; d += 1)
            s += fmt::format(
                "<line x1={0} x2={0} y1=10 y2={1} stroke='#eee'/><text x={0} y={2} font-size=11 "
                "text-anchor=middle>1e{3}</text>",
                px(d), H - B, H - B + 15, int(d));
        for (double d = y0; d <= y1; d += 1)
            s += fmt::format(
                "<line x1={0} x2={1} y1={2} y2={2} stroke='#eee'/><text x={3} y={2} font-size=11 "
                "text-anchor=end>1e{4}</text>",
                L, W - 10, py(d), L - 4, int(d));
        s += fmt::format("<text x={} y={} font-size=12 text-anchor=middle>{}</text>", (L + W) / 2,
                         H - 5, xml_escape(x_label));
        s += fmt::format("<text x=12 y={0} font-size=12 transform='rotate(-90 12 {0})' "
                         "text-anchor=middle>{1}</text>",
                         H / 2, xml_escape(y_label));
        return s;
    }
};

} // namespace cl
