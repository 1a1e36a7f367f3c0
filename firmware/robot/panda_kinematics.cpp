#include "robot/panda_kinematics.h"

#include <Eigen/Dense>

namespace {

using Mat3 = Eigen::Matrix3d;
using Vec3 = Eigen::Vector3d;
using Iso3 = Eigen::Isometry3d;
using RowMat3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;

struct DhRow {
    double a_m, d_m, alpha_rad;
};

// Craig DH of Franka's documentation: a(i-1), d(i), alpha(i-1) for joints 1..7.
constexpr double kPi = 3.14159265358979323846;
constexpr DhRow kDh[VI_PANDA_DOF] = {
    {0.0, 0.333, 0.0},        {0.0, 0.0, -kPi / 2},   {0.0, 0.316, kPi / 2}, {0.0825, 0.0, kPi / 2},
    {-0.0825, 0.384, -kPi / 2}, {0.0, 0.0, kPi / 2}, {0.088, 0.0, kPi / 2},
};
constexpr double kFlangeD_m = 0.107;
constexpr double kHandYaw_rad = -kPi / 4;
constexpr double kTcpD_m = 0.1034;

Iso3 dh_transform(const DhRow &row, double q)
{
    Iso3 t = Iso3::Identity();
    t.rotate(Eigen::AngleAxisd(row.alpha_rad, Vec3::UnitX()));
    t.translate(Vec3(row.a_m, 0, 0));
    t.rotate(Eigen::AngleAxisd(q, Vec3::UnitZ()));
    t.translate(Vec3(0, 0, row.d_m));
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

extern "C" void vi_panda_fk(const double q_rad[VI_PANDA_DOF], vi_panda_frame frame, double O_p_m[3], double O_R[9])
{
    Iso3 joints[VI_PANDA_DOF], end;
    chain(q_rad, frame, joints, end);
    Eigen::Map<Vec3> p_out(O_p_m);
    Eigen::Map<RowMat3> R_out(O_R);
    p_out = end.translation();
    R_out = end.linear();
}

extern "C" void vi_panda_jacobian(const double q_rad[VI_PANDA_DOF], vi_panda_frame frame, double O_J[6 * VI_PANDA_DOF])
{
    Iso3 joints[VI_PANDA_DOF], end;
    chain(q_rad, frame, joints, end);
    Eigen::Map<Eigen::Matrix<double, 6, VI_PANDA_DOF, Eigen::RowMajor>> J(O_J);
    const Vec3 p_end = end.translation();
    for (int i = 0; i < VI_PANDA_DOF; ++i) {
        const Vec3 z = joints[i].linear().col(2);
        J.block<3, 1>(0, i) = z.cross(p_end - joints[i].translation());
        J.block<3, 1>(3, i) = z;
    }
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
