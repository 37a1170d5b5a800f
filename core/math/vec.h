#pragma once
/// Small fixed-size vectors. Templates on the scalar so the scene model and the closed-form
/// oracles use double while hot renderer loops may use float; conversions are explicit.

#include <algorithm>
#include <cmath>
#include <ostream>

namespace cl {

template <class T> struct Vec2T {
    T x = 0, y = 0;
    constexpr Vec2T() = default;
    constexpr Vec2T(T x_, T y_) : x(x_), y(y_) {}
    template <class U> constexpr explicit Vec2T(const Vec2T<U>& o) : x(T(o.x)), y(T(o.y)) {}
    constexpr T operator[](int i) const { return i == 0 ? x : y; }
    constexpr T& operator[](int i) { return i == 0 ? x : y; }
    constexpr Vec2T operator+(const Vec2T& o) const { return {x + o.x, y + o.y}; }
    constexpr Vec2T operator-(const Vec2T& o) const { return {x - o.x, y - o.y}; }
    constexpr Vec2T operator*(T s) const { return {x * s, y * s}; }
    constexpr bool operator==(const Vec2T&) const = default;
};

template <class T> struct Vec3T {
    T x = 0, y = 0, z = 0;
    constexpr Vec3T() = default;
    constexpr explicit Vec3T(T s) : x(s), y(s), z(s) {}
    constexpr Vec3T(T x_, T y_, T z_) : x(x_), y(y_), z(z_) {}
    template <class U>
    constexpr explicit Vec3T(const Vec3T<U>& o) : x(T(o.x)), y(T(o.y)), z(T(o.z)) {}
    constexpr T operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
    constexpr T& operator[](int i) { return i == 0 ? x : (i == 1 ? y : z); }
    constexpr Vec3T operator-() const { return {-x, -y, -z}; }
    constexpr Vec3T operator+(const Vec3T& o) const { return {x + o.x, y + o.y, z + o.z}; }
    constexpr Vec3T operator-(const Vec3T& o) const { return {x - o.x, y - o.y, z - o.z}; }
    constexpr Vec3T operator*(const Vec3T& o) const { return {x * o.x, y * o.y, z * o.z}; }
    constexpr Vec3T operator/(const Vec3T& o) const { return {x / o.x, y / o.y, z / o.z}; }
    constexpr Vec3T operator*(T s) const { return {x * s, y * s, z * s}; }
    constexpr Vec3T operator/(T s) const { return {x / s, y / s, z / s}; }
    constexpr Vec3T& operator+=(const Vec3T& o) {
        x += o.x;
        y += o.y;
        z += o.z;
        return *this;
    }
    constexpr Vec3T& operator-=(const Vec3T& o) {
        x -= o.x;
        y -= o.y;
        z -= o.z;
        return *this;
    }
    constexpr Vec3T& operator*=(const Vec3T& o) {
        x *= o.x;
        y *= o.y;
        z *= o.z;
        return *this;
    }
    constexpr Vec3T& operator*=(T s) {
        x *= s;
        y *= s;
        z *= s;
        return *this;
    }
    constexpr Vec3T& operator/=(T s) {
        x /= s;
        y /= s;
        z /= s;
        return *this;
    }
    constexpr bool operator==(const Vec3T&) const = default;
};

template <class T> constexpr Vec3T<T> operator*(T s, const Vec3T<T>& v) {
    return v * s;
}

template <class T> struct Vec4T {
    T x = 0, y = 0, z = 0, w = 0;
    constexpr Vec4T() = default;
    constexpr Vec4T(T x_, T y_, T z_, T w_) : x(x_), y(y_), z(z_), w(w_) {}
    constexpr Vec4T(const Vec3T<T>& v, T w_) : x(v.x), y(v.y), z(v.z), w(w_) {}
    constexpr T operator[](int i) const { return i == 0 ? x : i == 1 ? y : i == 2 ? z : w; }
    constexpr T& operator[](int i) { return i == 0 ? x : i == 1 ? y : i == 2 ? z : w; }
    constexpr Vec3T<T> xyz() const { return {x, y, z}; }
    constexpr Vec4T operator+(const Vec4T& o) const { return {x + o.x, y + o.y, z + o.z, w + o.w}; }
    constexpr Vec4T operator-(const Vec4T& o) const { return {x - o.x, y - o.y, z - o.z, w - o.w}; }
    constexpr Vec4T operator*(T s) const { return {x * s, y * s, z * s, w * s}; }
    constexpr bool operator==(const Vec4T&) const = default;
};

using Vec2 = Vec2T<double>;
using Vec3 = Vec3T<double>;
using Vec4 = Vec4T<double>;
using Vec2f = Vec2T<float>;
using Vec3f = Vec3T<float>;
using Vec4f = Vec4T<float>;
using Rgb = Vec3T<double>; ///< linear RGB, one radiometric quantity per channel

template <class T> constexpr T dot(const Vec3T<T>& a, const Vec3T<T>& b) {
    return a.x * b.x + a.y * b.y + a.z * b.z;
}
template <class T> constexpr T dot(const Vec4T<T>& a, const Vec4T<T>& b) {
    return a.x * b.x + a.y * b.y + a.z * b.z + a.w * b.w;
}
template <class T> constexpr Vec3T<T> cross(const Vec3T<T>& a, const Vec3T<T>& b) {
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
template <class T> T length(const Vec3T<T>& v) {
    return std::sqrt(dot(v, v));
}
template <class T> constexpr T length_squared(const Vec3T<T>& v) {
    return dot(v, v);
}
template <class T> Vec3T<T> normalize(const Vec3T<T>& v) {
    return v / length(v);
}
template <class T> constexpr T max_component(const Vec3T<T>& v) {
    return std::max({v.x, v.y, v.z});
}
template <class T> constexpr T min_component(const Vec3T<T>& v) {
    return std::min({v.x, v.y, v.z});
}
template <class T> constexpr Vec3T<T> vmin(const Vec3T<T>& a, const Vec3T<T>& b) {
    return {std::min(a.x, b.x), std::min(a.y, b.y), std::min(a.z, b.z)};
}
template <class T> constexpr Vec3T<T> vmax(const Vec3T<T>& a, const Vec3T<T>& b) {
    return {std::max(a.x, b.x), std::max(a.y, b.y), std::max(a.z, b.z)};
}
template <class T> Vec3T<T> vabs(const Vec3T<T>& v) {
    return {std::abs(v.x), std::abs(v.y), std::abs(v.z)};
}
template <class T> bool is_finite(const Vec3T<T>& v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}
/// Mirror reflection of the incident direction d about normal n (both unit): d - 2(d.n)n.
template <class T> constexpr Vec3T<T> reflect(const Vec3T<T>& d, const Vec3T<T>& n) {
    return d - n * (T(2) * dot(d, n));
}

template <class T> std::ostream& operator<<(std::ostream& o, const Vec3T<T>& v) {
    return o << '(' << v.x << ", " << v.y << ", " << v.z << ')';
}

} // namespace cl
