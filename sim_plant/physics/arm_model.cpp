#include "arm_model.hpp"

#include <cmath>
#include <cstdio>
#include <vector>

#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

namespace varimp {
namespace {

Eigen::Isometry3d to_iso(const urdf::Pose &p)
{
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.translate(Eigen::Vector3d(p.position.x, p.position.y, p.position.z));
    t.rotate(Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z));
    return t;
}

// Adds body b (inertia in a frame at T relative to the link) to the accumulated link inertia.
void merge(LinkInertia &acc, const LinkInertia &b, const Eigen::Isometry3d &T)
{
    if (b.mass_kg <= 0.0) return;
    const Eigen::Vector3d c_b = T * b.com_m;
    const double m = acc.mass_kg + b.mass_kg;
    const Eigen::Vector3d c = (acc.mass_kg * acc.com_m + b.mass_kg * c_b) / m;
    auto shift = [](double mass, const Eigen::Vector3d &d) {
        return mass * (d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose());
    };
    const Eigen::Matrix3d I_b = T.linear() * b.inertia_kgm2 * T.linear().transpose();
    acc.inertia_kgm2 = acc.inertia_kgm2 + shift(acc.mass_kg, acc.com_m - c) + I_b + shift(b.mass_kg, c_b - c);
    acc.com_m = c;
    acc.mass_kg = m;
}

bool link_inertia(const urdf::Link &l, LinkInertia &out, std::string &why)
{
    out = LinkInertia{};
    if (!l.inertial) return true;
    const urdf::Inertial &in = *l.inertial;
    const Eigen::Matrix3d I =
        (Eigen::Matrix3d() << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz).finished();
    if (!(in.mass >= 0.0) || !std::isfinite(in.mass) || !I.allFinite()) {
        why = "link '" + l.name + "': <inertial> mass or inertia is not a finite non-negative number";
        return false;
    }
    if (in.mass > 0.0 && Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(I).eigenvalues().minCoeff() <= 0.0) {
        why = "link '" + l.name + "': <inertia> is not positive definite";
        return false;
    }
    out.mass_kg = in.mass;
    const Eigen::Isometry3d T = to_iso(in.origin);
    out.com_m = T.translation();
    out.inertia_kgm2 = T.linear() * I * T.linear().transpose();
    return true;
}

// Merges every fixed-joint descendant of link into acc (T: link frame -> descendant's frame); finds tcp.
bool merge_fixed(const urdf::Link &link, const Eigen::Isometry3d &T, LinkInertia &acc, const char *tcp_link,
                 bool &tcp_found, Eigen::Isometry3d &T_tcp, urdf::LinkConstSharedPtr &next_moving, std::string &why)
{
    for (const auto &child : link.child_links) {
        const urdf::JointSharedPtr j = child->parent_joint;
        if (!j) continue;
        if (j->type == urdf::Joint::FIXED) {
            const Eigen::Isometry3d Tc = T * to_iso(j->parent_to_joint_origin_transform);
            LinkInertia li;
            if (!link_inertia(*child, li, why)) return false;
            merge(acc, li, Tc);
            if (child->name == tcp_link) {
                tcp_found = true;
                T_tcp = Tc;
            }
            if (!merge_fixed(*child, Tc, acc, tcp_link, tcp_found, T_tcp, next_moving, why)) return false;
        } else if (j->type == urdf::Joint::REVOLUTE || j->type == urdf::Joint::CONTINUOUS) {
            if (next_moving) {
                why = "joint '" + j->name + "': the arm must be a serial chain, but link '" + link.name +
                      "' has two moving child joints";
                return false;
            }
            if (!T.isApprox(Eigen::Isometry3d::Identity())) {
                why = "joint '" + j->name + "': moving joints below fixed joints are not supported";
                return false;
            }
            next_moving = child;
        } else {
            why = "joint '" + j->name + "': only revolute, continuous and fixed joints are supported";
            return false;
        }
    }
    return true;
}

// urdfdom reports some malformed elements (a <mass> that is not a number, a bad <origin>) through
// console_bridge and goes on without them; such errors, caught here, refuse the file instead (all of them:
// the first names the value, a later one the link or joint).
class UrdfErrors : public console_bridge::OutputHandler {
public:
    std::string all;
    void log(const std::string &text, console_bridge::LogLevel level, const char *, int) override
    {
        if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR) all += (all.empty() ? "" : "; ") + text;
    }
};

urdf::ModelInterfaceSharedPtr parse_urdf(const char *path, std::string &urdfdom_error)
{
    UrdfErrors errors;
    console_bridge::useOutputHandler(&errors);
    urdf::ModelInterfaceSharedPtr model = urdf::parseURDFFile(path);
    console_bridge::restorePreviousOutputHandler();
    urdfdom_error = errors.all;
    return model;
}

}  // namespace

bool load_arm(const char *path, const char *tcp_link, ArmModel &arm, std::string &error)
{
    auto fail = [&](const std::string &why) {
        error = std::string(path) + ": " + why;
        return false;
    };
    FILE *probe = std::fopen(path, "r");
    if (!probe) return fail("cannot open the URDF");
    std::fclose(probe);
    std::string urdfdom_error;
    urdf::ModelInterfaceSharedPtr model = parse_urdf(path, urdfdom_error);
    if (!urdfdom_error.empty()) return fail("not a valid URDF: " + urdfdom_error);
    if (!model) return fail("not a valid URDF (urdfdom refused it)");
    arm = ArmModel{};
    urdf::LinkConstSharedPtr link = model->getRoot();
    if (!link) return fail("no root link");
    std::string why;
    // the root link is the fixed base (its inertia moves nothing, but a bad one is a bad file); walk the chain
    // of moving joints
    LinkInertia base;
    if (!link_inertia(*link, base, why)) return fail(why);
    bool tcp_found = false;
    Eigen::Isometry3d T_tcp = Eigen::Isometry3d::Identity();
    urdf::LinkConstSharedPtr next;
    if (!merge_fixed(*link, Eigen::Isometry3d::Identity(), base, "", tcp_found, T_tcp, next, why)) return fail(why);
    while (next) {
        if (arm.dof == kMaxJoints) return fail("more than 7 moving joints");
        const urdf::JointConstSharedPtr j = next->parent_joint;
        const int i = arm.dof++;
        arm.joint_name[i] = j->name;
        arm.origin[i] = to_iso(j->parent_to_joint_origin_transform);
        arm.axis[i] = Eigen::Vector3d(j->axis.x, j->axis.y, j->axis.z);
        if (!(std::fabs(arm.axis[i].norm() - 1.0) < 1e-9))
            return fail("joint '" + j->name + "': <axis> is not a unit vector");
        if (!j->limits) return fail("joint '" + j->name + "': <limit> is missing");
        arm.q_min_rad[i] = j->type == urdf::Joint::CONTINUOUS ? -HUGE_VAL : j->limits->lower;
        arm.q_max_rad[i] = j->type == urdf::Joint::CONTINUOUS ? HUGE_VAL : j->limits->upper;
        arm.dq_max_rad_s[i] = j->limits->velocity;
        arm.tau_max_Nm[i] = j->limits->effort;
        if (!(arm.q_max_rad[i] > arm.q_min_rad[i]) || !(arm.dq_max_rad_s[i] > 0) || !(arm.tau_max_Nm[i] > 0))
            return fail("joint '" + j->name + "': <limit> needs lower < upper and positive effort and velocity");
        if (!link_inertia(*next, arm.link[i], why)) return fail(why);
        urdf::LinkConstSharedPtr below;
        bool found_here = false;
        Eigen::Isometry3d T_here = Eigen::Isometry3d::Identity();
        if (!merge_fixed(*next, Eigen::Isometry3d::Identity(), arm.link[i], tcp_link, found_here, T_here, below, why))
            return fail(why);
        if (next->name == tcp_link) {
            found_here = true;
            T_here = Eigen::Isometry3d::Identity();
        }
        if (found_here) {
            tcp_found = true;
            T_tcp = T_here;
        }
        if (!(arm.link[i].mass_kg > 0.0))
            return fail("link '" + next->name + "': a moving link needs a positive <mass>");
        next = below;
    }
    if (arm.dof == 0) return fail("no revolute joint below the root link");
    if (!tcp_found) return fail(std::string("no link named '") + tcp_link + "' fixed to the last moving link");
    arm.last_T_tcp = T_tcp;
    return true;
}

void arm_fk(const ArmModel &arm, const double *q_rad, Eigen::Isometry3d *O_T_joint, Eigen::Isometry3d &O_T_tcp)
{
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    for (int i = 0; i < arm.dof; ++i) {
        T = T * arm.origin[i] * Eigen::AngleAxisd(q_rad[i], arm.axis[i]);
        O_T_joint[i] = T;
    }
    O_T_tcp = T * arm.last_T_tcp;
}

void arm_gravity(const ArmModel &arm, const double *q_rad, double g_m_s2, double *tau_Nm)
{
    Eigen::Isometry3d T[kMaxJoints], tcp;
    arm_fk(arm, q_rad, T, tcp);
    arm_gravity_at(arm, T, g_m_s2, tau_Nm);
}

void arm_gravity_at(const ArmModel &arm, const Eigen::Isometry3d *T, double g_m_s2, double *tau_Nm)
{
    const Eigen::Vector3d g(0.0, 0.0, -g_m_s2);
    // the torque that holds the arm: minus gravity's moment about each axis from every link below it
    for (int i = 0; i < arm.dof; ++i) {
        const Eigen::Vector3d axis = T[i].linear() * arm.axis[i], o = T[i].translation();
        double tau = 0.0;
        for (int k = i; k < arm.dof; ++k) {
            const Eigen::Vector3d c = T[k] * arm.link[k].com_m;
            tau -= axis.dot((c - o).cross(arm.link[k].mass_kg * g));
        }
        tau_Nm[i] = tau;
    }
}

void arm_tcp_twist(const ArmModel &arm, const Eigen::Isometry3d *T, const Eigen::Vector3d &p, const double *dq,
                   Eigen::Vector3d &v, Eigen::Vector3d &w)
{
    v.setZero();
    w.setZero();
    for (int i = 0; i < arm.dof; ++i) {
        const Eigen::Vector3d z = T[i].linear() * arm.axis[i];
        v += z.cross(p - T[i].translation()) * dq[i];
        w += z * dq[i];
    }
}

}  // namespace varimp
