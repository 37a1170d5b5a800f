#pragma once
/// Closed-form configuration factors from Howell's catalogue (thermalradiation.net), in long
/// double, written from the formulas (scenes/stress/STIFF-CASES.md "Radiosity" lists them with numbers).

#include <cmath>
#include <numbers>

namespace cl::testing {

/// C-11: directly opposed parallel rectangles a x b at separation c.
inline long double howell_c11(long double a, long double b, long double c) {
    const long double X = a / c, Y = b / c;
    const long double X2 = X * X, Y2 = Y * Y;
    const long double t1 = std::log(std::sqrt((1 + X2) * (1 + Y2) / (1 + X2 + Y2)));
    const long double t2 = X * std::sqrt(1 + Y2) * std::atan(X / std::sqrt(1 + Y2));
    const long double t3 = Y * std::sqrt(1 + X2) * std::atan(Y / std::sqrt(1 + X2));
    const long double t4 = X * std::atan(X) + Y * std::atan(Y);
    return 2.0L / (std::numbers::pi_v<long double> * X * Y) * (t1 + t2 + t3 - t4);
}

/// C-14: perpendicular rectangles with a common edge of length l; plate 1 (the emitter) has
/// width w, plate 2 height h. F from plate 1 to plate 2.
inline long double howell_c14(long double l, long double w, long double h) {
    const long double W = w / l, H = h / l;
    const long double W2 = W * W, H2 = H * H, S = W2 + H2;
    const long double a =
        W * std::atan(1 / W) + H * std::atan(1 / H) - std::sqrt(S) * std::atan(1 / std::sqrt(S));
    const long double l1 = std::log((1 + W2) * (1 + H2) / (1 + S));
    const long double l2 = W2 * std::log(W2 * (1 + S) / ((1 + W2) * S));
    const long double l3 = H2 * std::log(H2 * (1 + S) / ((1 + H2) * S));
    return (a + 0.25L * (l1 + l2 + l3)) / (std::numbers::pi_v<long double> * W);
}

/// C-41: coaxial parallel disks, radius r1 (emitter) and r2, separation h.
inline long double howell_c41(long double r1, long double r2, long double h) {
    const long double R1 = r1 / h, R2 = r2 / h;
    const long double X = 1 + (1 + R2 * R2) / (R1 * R1);
    return 0.5L * (X - std::sqrt(X * X - 4 * (R2 / R1) * (R2 / R1)));
}

/// RAD-4: differential area on the axis of a disk of radius r at height h.
inline long double point_to_disk(long double r, long double h) {
    return r * r / (r * r + h * h);
}

/// The unit cube's two distinct factors (RAD-3): opposite faces (C-11, X = Y = 1) and
/// adjacent faces (C-14, W = H = 1).
inline long double cube_opposite() {
    return howell_c11(1, 1, 1);
}
inline long double cube_adjacent() {
    return howell_c14(1, 1, 1);
}

} // namespace cl::testing
