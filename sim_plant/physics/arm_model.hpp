// The arm as the plant simulates it, read from a URDF through urdfdom: a serial chain of revolute joints
// from the root link; every fixed-joint descendant of a moving link is merged into it (mass, centre of
// mass, inertia by the parallel-axis theorem). Frames: joint i's frame is its child link's frame.
#pragma once

#include <string>

#include <Eigen/Dense>
#include <Eigen/Geometry>

#include "robot/panda_declared.h"

namespace varimp {

constexpr int kMaxJoints = VI_PANDA_DOF;  // the longest chain a URDF may hold

struct LinkInertia {
    double mass_kg = 0.0;
    Eigen::Vector3d com_m = Eigen::Vector3d::Zero();         // in the link frame
    Eigen::Matrix3d inertia_kgm2 = Eigen::Matrix3d::Zero();  // about the COM, link axes
};

struct ArmModel {
    int dof = 0;
    std::string joint_name[kMaxJoints];
    Eigen::Isometry3d origin[kMaxJoints];  // parent link frame -> joint frame at q = 0
    Eigen::Vector3d axis[kMaxJoints];      // unit axis in the joint frame
    double q_min_rad[kMaxJoints], q_max_rad[kMaxJoints], dq_max_rad_s[kMaxJoints], tau_max_Nm[kMaxJoints];
    LinkInertia link[kMaxJoints];  // moving link i (child of joint i), fixed descendants merged
    Eigen::Isometry3d last_T_tcp;  // last moving link -> TCP frame (the frame named tcp_link)
};

// Loads path; tcp_link names the TCP frame (a fixed descendant of the last moving link).
// Returns false and a message naming the file and the element at fault.
bool load_arm(const char *path, const char *tcp_link, ArmModel &arm, std::string &error);

// World pose of every joint frame at q, and of the TCP.
void arm_fk(const ArmModel &arm, const double *q_rad, Eigen::Isometry3d *O_T_joint, Eigen::Isometry3d &O_T_tcp);

// Generalised gravity g(q): the joint torques that hold the arm still [Nm] (gravity along -z, g_m_s2).
void arm_gravity(const ArmModel &arm, const double *q_rad, double g_m_s2, double *tau_Nm);
// The same from the joint frames of arm_fk (one kinematics pass per step serves both).
void arm_gravity_at(const ArmModel &arm, const Eigen::Isometry3d *O_T_joint, double g_m_s2, double *tau_Nm);
// TCP twist in O from the joint frames of arm_fk, the TCP position and the joint velocities.
void arm_tcp_twist(const ArmModel &arm, const Eigen::Isometry3d *O_T_joint, const Eigen::Vector3d &O_p_tcp_m,
                   const double *dq_rad_s, Eigen::Vector3d &v_m_s, Eigen::Vector3d &w_rad_s);

}  // namespace varimp
