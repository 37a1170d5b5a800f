#include "core/math/transform.h"

#include <numbers>

namespace cl {

namespace {
double radians(double d) {
    return d * (std::numbers::pi / 180.0);
}
} // namespace

bool Mat4::inverse(Mat4& out) const {
    // Cofactor expansion with 2x2 sub-determinants (as in the MESA gluInvertMatrix layout).
    const auto& a = m;
    const double s0 = a[0][0] * a[1][1] - a[1][0] * a[0][1];
    const double s1 = a[0][0] * a[1][2] - a[1][0] * a[0][2];
    const double s2 = a[0][0] * a[1][3] - a[1][0] * a[0][3];
    const double s3 = a[0][1] * a[1][2] - a[1][1] * a[0][2];
    const double s4 = a[0][1] * a[1][3] - a[1][1] * a[0][3];
    const double s5 = a[0][2] * a[1][3] - a[1][2] * a[0][3];
    const double c5 = a[2][2] * a[3][3] - a[3][2] * a[2][3];
    const double c4 = a[2][1] * a[3][3] - a[3][1] * a[2][3];
    const double c3 = a[2][1] * a[3][2] - a[3][1] * a[2][2];
    const double c2 = a[2][0] * a[3][3] - a[3][0] * a[2][3];
    const double c1 = a[2][0] * a[3][2] - a[3][0] * a[2][2];
    const double c0 = a[2][0] * a[3][1] - a[3][0] * a[2][1];
    const double det = s0 * c5 - s1 * c4 + s2 * c3 + s3 * c2 - s4 * c1 + s5 * c0;
    if (det == 0.0 || !std::isfinite(det)) return false;
    const double k = 1.0 / det;
    Mat4 r;
    r.m[0][0] = (a[1][1] * c5 - a[1][2] * c4 + a[1][3] * c3) * k;
    r.m[0][1] = (-a[0][1] * c5 + a[0][2] * c4 - a[0][3] * c3) * k;
    r.m[0][2] = (a[3][1] * s5 - a[3][2] * s4 + a[3][3] * s3) * k;
    r.m[0][3] = (-a[2][1] * s5 + a[2][2] * s4 - a[2][3] * s3) * k;
    r.m[1][0] = (-a[1][0] * c5 + a[1][2] * c2 - a[1][3] * c1) * k;
    r.m[1][1] = (a[0][0] * c5 - a[0][2] * c2 + a[0][3] * c1) * k;
    r.m[1][2] = (-a[3][0] * s5 + a[3][2] * s2 - a[3][3] * s1) * k;
    r.m[1][3] = (a[2][0] * s5 - a[2][2] * s2 + a[2][3] * s1) * k;
    r.m[2][0] = (a[1][0] * c4 - a[1][1] * c2 + a[1][3] * c0) * k;
    r.m[2][1] = (-a[0][0] * c4 + a[0][1] * c2 - a[0][3] * c0) * k;
    r.m[2][2] = (a[3][0] * s4 - a[3][1] * s2 + a[3][3] * s0) * k;
    r.m[2][3] = (-a[2][0] * s4 + a[2][1] * s2 - a[2][3] * s0) * k;
    r.m[3][0] = (-a[1][0] * c3 + a[1][1] * c1 - a[1][2] * c0) * k;
    r.m[3][1] = (a[0][0] * c3 - a[0][1] * c1 + a[0][2] * c0) * k;
    r.m[3][2] = (-a[3][0] * s3 + a[3][1] * s1 - a[3][2] * s0) * k;
    r.m[3][3] = (a[2][0] * s3 - a[2][1] * s1 + a[2][2] * s0) * k;
    out = r;
    return true;
}

Mat4 translate(const Vec3& t) {
    Mat4 r = Mat4::identity();
    r(0, 3) = t.x;
    r(1, 3) = t.y;
    r(2, 3) = t.z;
    return r;
}

Mat4 scale(const Vec3& s) {
    Mat4 r = Mat4::identity();
    r(0, 0) = s.x;
    r(1, 1) = s.y;
    r(2, 2) = s.z;
    return r;
}

namespace {

/// A rotation by `degrees` in the plane of axes (a, b), turning a toward b.
Mat4 rotate_in_plane(int a, int b, double degrees) {
    const double c = std::cos(radians(degrees)), s = std::sin(radians(degrees));
    Mat4 r = Mat4::identity();
    r(a, a) = c;
    r(a, b) = -s;
    r(b, a) = s;
    r(b, b) = c;
    return r;
}

} // namespace

Mat4 rotate_x(double degrees) {
    return rotate_in_plane(1, 2, degrees);
}

Mat4 rotate_y(double degrees) {
    return rotate_in_plane(2, 0, degrees);
}

Mat4 rotate_z(double degrees) {
    return rotate_in_plane(0, 1, degrees);
}

Mat4 model_matrix(const Vec3& translation, const Vec3& rotation_degrees, const Vec3& scaling) {
    return translate(translation) * rotate_z(rotation_degrees.z) * rotate_y(rotation_degrees.y) *
           rotate_x(rotation_degrees.x) * scale(scaling);
}

CameraFrame camera_frame(const Vec3& eye, const Vec3& target, const Vec3& up) {
    const Vec3 f = normalize(target - eye);
    const Vec3 r = normalize(cross(f, up));
    return {r, cross(r, f), f};
}

Mat4 look_at(const Vec3& eye, const Vec3& target, const Vec3& up) {
    const CameraFrame c = camera_frame(eye, target, up);
    Mat4 v = Mat4::identity();
    for (int j = 0; j < 3; ++j) {
        v(0, j) = c.right[j];
        v(1, j) = c.up[j];
        v(2, j) = -c.forward[j];
    }
    v(0, 3) = -dot(c.right, eye);
    v(1, 3) = -dot(c.up, eye);
    v(2, 3) = dot(c.forward, eye);
    return v;
}

Mat4 perspective(double fov_y_degrees, double aspect, double near, double far) {
    const double f = 1.0 / std::tan(radians(fov_y_degrees) * 0.5);
    Mat4 p;
    p(0, 0) = f / aspect;
    p(1, 1) = f;
    p(2, 2) = (far + near) / (near - far);
    p(2, 3) = 2.0 * far * near / (near - far);
    p(3, 2) = -1.0;
    return p;
}

Mat4 orthographic(double height, double aspect, double near, double far) {
    const double t = height * 0.5, r = t * aspect;
    Mat4 p = Mat4::identity();
    p(0, 0) = 1.0 / r;
    p(1, 1) = 1.0 / t;
    p(2, 2) = -2.0 / (far - near);
    p(2, 3) = -(far + near) / (far - near);
    return p;
}

Mat4 viewport(int width, int height) {
    Mat4 v = Mat4::identity();
    v(0, 0) = 0.5 * width;
    v(0, 3) = 0.5 * width;
    v(1, 1) = -0.5 * height;
    v(1, 3) = 0.5 * height;
    v(2, 2) = 0.5;
    v(2, 3) = 0.5;
    return v;
}

bool normal_matrix(const Mat4& m, Mat4& out) {
    Mat4 upper = m;
    for (int i = 0; i < 3; ++i)
        upper(i, 3) = upper(3, i) = 0.0;
    upper(3, 3) = 1.0;
    Mat4 inv;
    if (!upper.inverse(inv)) return false;
    out = inv.transposed();
    return true;
}

} // namespace cl
