#pragma once
/// Model, view and projection transforms in the OpenGL convention (right-handed eye space,
/// camera looking down -Z, clip space with w = -z_eye), plus normal transforms and viewport.

#include "core/math/mat.h"

namespace cl {

Mat4 translate(const Vec3& t);
Mat4 scale(const Vec3& s);
Mat4 rotate_x(double degrees);
Mat4 rotate_y(double degrees);
Mat4 rotate_z(double degrees);

/// Model transform of scenes/FORMAT.md: scale, then rotate about X, then Y, then Z, then
/// translate: M = T * Rz * Ry * Rx * S.
Mat4 model_matrix(const Vec3& translation, const Vec3& rotation_degrees, const Vec3& scaling);

/// World -> eye. Eye at the origin looking down -Z with +Y up (gluLookAt).
Mat4 look_at(const Vec3& eye, const Vec3& target, const Vec3& up);

/// Eye -> clip for a vertical field of view (degrees), aspect = width/height (gluPerspective).
/// Depth maps near -> -1, far -> +1 in NDC.
Mat4 perspective(double fov_y_degrees, double aspect, double near, double far);

/// Eye -> clip, orthographic, full vertical extent `height` (glOrtho symmetric).
Mat4 orthographic(double height, double aspect, double near, double far);

/// NDC -> window: x in [-1,1] -> [0,width], y in [-1,1] -> [height,0] (row 0 at the top, as
/// the scene format's pixel (i, j) says), z in [-1,1] -> [0,1].
Mat4 viewport(int width, int height);

/// The matrix that transforms normals: inverse transpose of the upper 3x3 of m.
/// Returns false when m is singular (a zero scale).
bool normal_matrix(const Mat4& m, Mat4& out);

/// Camera basis of a look-at camera: right, up, and forward (toward target), orthonormal.
struct CameraFrame {
    Vec3 right, up, forward;
};
CameraFrame camera_frame(const Vec3& eye, const Vec3& target, const Vec3& up);

} // namespace cl
