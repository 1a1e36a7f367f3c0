#include "robot/panda_kinematics.h"

#include <cmath>

#include <Eigen/Dense>

namespace {

using Mat3 = Eigen::Matrix3d;
using Vec3 = Eigen::Vector3d;
using Iso3 = Eigen::Isometry3d;
using RowMat3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;

struct DhRow {
    double a_m, d_m, cos_alpha, sin_alpha;  // alpha(i-1) as its cosine and sine (exact for 0, +-pi/2)
};

// Craig DH of Franka's documentation: a(i-1), d(i), alpha(i-1) for joints 1..7.
constexpr double kPi = 3.14159265358979323846;
constexpr DhRow kDh[VI_PANDA_DOF] = {
    {0.0, 0.333, 1, 0},      {0.0, 0.0, 0, -1}, {0.0, 0.316, 0, 1}, {0.0825, 0.0, 0, 1},
    {-0.0825, 0.384, 0, -1}, {0.0, 0.0, 0, 1},  {0.088, 0.0, 0, 1},
};
constexpr double kFlangeD_m = 0.107;
constexpr double kHandYaw_rad = -kPi / 4;
constexpr double kTcpD_m = 0.1034;

// RotX(alpha) TransX(a) RotZ(q) TransZ(d), written out (the loop runs it 7 times per step)
Iso3 dh_transform(const DhRow &row, double q)
{
    const double ct = std::cos(q), st = std::sin(q), ca = row.cos_alpha, sa = row.sin_alpha;
    Iso3 t;
    t.matrix() << ct, -st, 0.0, row.a_m, st * ca, ct * ca, -sa, -row.d_m * sa, st * sa, ct * sa, ca, row.d_m * ca, 0.0,
        0.0, 0.0, 1.0;
    return t;
}

Iso3 end_transform(vi_panda_frame frame)
{
    Iso3 t = Iso3::Identity();
    t.translate(Vec3(0, 0, kFlangeD_m));
    if (frame == VI_PANDA_TCP) {
        t.rotate(Eigen::AngleAxisd(kHandYaw_rad, Vec3::UnitZ()));
        t.translate(Vec3(0, 0, kTcpD_m));
    }
    return t;
}

// Joint frames O_T_i (i = 1..7, z_i is joint i's axis) and the end frame.
void chain(const double *q, vi_panda_frame frame, Iso3 (&O_T_joint)[VI_PANDA_DOF], Iso3 &O_T_end)
{
    Iso3 t = Iso3::Identity();
    for (int i = 0; i < VI_PANDA_DOF; ++i) {
        t = t * dh_transform(kDh[i], q[i]);
        O_T_joint[i] = t;
    }
    O_T_end = t * end_transform(frame);
}

}  // namespace

namespace {

void pose_out(const Iso3 &end, double O_p_m[3], double O_R[9])
{
    Eigen::Map<Vec3> p_out(O_p_m);
    Eigen::Map<RowMat3> R_out(O_R);
    p_out = end.translation();
    R_out = end.linear();
}

void jacobian_out(const Iso3 (&joints)[VI_PANDA_DOF], const Iso3 &end, double O_J[6 * VI_PANDA_DOF])
{
    Eigen::Map<Eigen::Matrix<double, 6, VI_PANDA_DOF, Eigen::RowMajor>> J(O_J);
    const Vec3 p_end = end.translation();
    for (int i = 0; i < VI_PANDA_DOF; ++i) {
        const Vec3 z = joints[i].linear().col(2);
        J.block<3, 1>(0, i) = z.cross(p_end - joints[i].translation());
        J.block<3, 1>(3, i) = z;
    }
}

}  // namespace

extern "C" void vi_panda_fk(const double q_rad[VI_PANDA_DOF], vi_panda_frame frame, double O_p_m[3], double O_R[9])
{
    Iso3 joints[VI_PANDA_DOF], end;
    chain(q_rad, frame, joints, end);
    pose_out(end, O_p_m, O_R);
}

extern "C" void vi_panda_jacobian(const double q_rad[VI_PANDA_DOF], vi_panda_frame frame, double O_J[6 * VI_PANDA_DOF])
{
    Iso3 joints[VI_PANDA_DOF], end;
    chain(q_rad, frame, joints, end);
    jacobian_out(joints, end, O_J);
}

extern "C" void vi_panda_fk_jacobian(const double q_rad[VI_PANDA_DOF], vi_panda_frame frame, double O_p_m[3],
                                     double O_R[9], double O_J[6 * VI_PANDA_DOF])
{
    Iso3 joints[VI_PANDA_DOF], end;
    chain(q_rad, frame, joints, end);
    pose_out(end, O_p_m, O_R);
    jacobian_out(joints, end, O_J);
}

extern "C" void vi_panda_joint_frames(const double q_rad[VI_PANDA_DOF], double O_p_joint_m[3 * VI_PANDA_DOF],
                                      double O_R_joint[9 * VI_PANDA_DOF])
{
    Iso3 joints[VI_PANDA_DOF], end;
    chain(q_rad, VI_PANDA_FLANGE, joints, end);
    for (int i = 0; i < VI_PANDA_DOF; ++i) pose_out(joints[i], O_p_joint_m + 3 * i, O_R_joint + 9 * i);
}

extern "C" void vi_orientation_error(const double O_R_d[9], const double O_R_e[9], double o[3])
{
    const Mat3 Rd = Eigen::Map<const RowMat3>(O_R_d);
    const Mat3 Re = Eigen::Map<const RowMat3>(O_R_e);
    const Mat3 R = Rd * Re.transpose();
    // r sin(theta) is the axial vector of the skew-symmetric part of R
    o[0] = 0.5 * (R(2, 1) - R(1, 2));
    o[1] = 0.5 * (R(0, 2) - R(2, 0));
    o[2] = 0.5 * (R(1, 0) - R(0, 1));
}
