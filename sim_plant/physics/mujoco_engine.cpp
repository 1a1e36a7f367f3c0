#include "mujoco_engine.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <mutex>
#include <sstream>
#include <vector>

#include <mujoco/mujoco.h>

namespace varimp {
namespace {

// MuJoCo's messages to stderr, never a MUJOCO_LOG.TXT in the working directory nor stdout (the plant's JSON);
// an error there is fatal by MuJoCo's contract (the handler must not return)
void log_to_stderr(const mjLogMessage *msg)
{
    if (msg->level < mjLOG_WARNING) return;  // info and debug: timings, not for the plant's log
    std::fprintf(stderr, "MuJoCo %s: %s\n", msg->level == mjLOG_ERROR ? "error" : "warning", msg->subject);
    if (msg->level == mjLOG_ERROR) std::exit(EXIT_FAILURE);
}

void install_log_handler()
{
    static std::once_flag once;
    std::call_once(once, [] { mju_setLogHandler(log_to_stderr); });
}

std::string num(double x)
{
    char b[32];
    std::snprintf(b, sizeof b, "%.17g", x);
    return b;
}

std::string vec(const Eigen::Vector3d &v) { return num(v.x()) + " " + num(v.y()) + " " + num(v.z()); }

std::string inertial(const Eigen::Vector3d &com, double mass, const Eigen::Matrix3d &I)
{
    return "<inertial pos=\"" + vec(com) + "\" mass=\"" + num(mass) + "\" fullinertia=\"" + num(I(0, 0)) + " " +
           num(I(1, 1)) + " " + num(I(2, 2)) + " " + num(I(0, 1)) + " " + num(I(0, 2)) + " " + num(I(1, 2)) + "\"/>";
}

// stiff constraint rows: the shortest time constant MuJoCo takes at step h, and an impedance near 1
std::string stiff(const char *ref, const char *imp, double h)
{
    return std::string(" ") + ref + "=\"" + num(2.0 * h) + " 1\" " + imp + "=\"0.9999 0.9999 0.001 0.5 2\"";
}

// The world as MJCF: the arm's bodies nested at their q = 0 poses, the hinged body beside it, the grasp sites.
std::string world_mjcf(const ArmModel &arm, const Eigen::Vector3d &hand_site_m, double dt, double g, const WorldSpec &w)
{
    std::ostringstream x;
    x << "<mujoco model=\"varimp\">\n<compiler angle=\"radian\" inertiafromgeom=\"false\" autolimits=\"true\"/>\n"
      << "<option timestep=\"" << num(dt) << "\" gravity=\"0 0 " << num(-g) << "\" integrator=\"Euler\">"
      << "<flag contact=\"disable\"/></option>\n<worldbody>\n";
    for (int i = 0; i < arm.dof; ++i) {
        const Eigen::Quaterniond r(arm.origin[i].linear());
        x << "<body name=\"link" << i + 1 << "\" pos=\"" << vec(arm.origin[i].translation()) << "\" quat=\""
          << num(r.w()) << " " << num(r.x()) << " " << num(r.y()) << " " << num(r.z()) << "\">"
          << inertial(arm.link[i].com_m, arm.link[i].mass_kg, arm.link[i].inertia_kgm2) << "<joint name=\""
          << arm.joint_name[i] << "\" type=\"hinge\" axis=\"" << vec(arm.axis[i]) << "\" limited=\"false\""
          << stiff("solreffriction", "solimpfriction", dt) << "/>\n";
    }
    if (w.grasped) x << "<site name=\"grasp_hand\" pos=\"" << vec(hand_site_m) << "\"/>";
    for (int i = 0; i < arm.dof; ++i) x << "</body>";
    x << "\n";
    if (w.hinged_body) {
        const HingedBody &b = w.body;
        x << "<body name=\"hinged\" pos=\"" << vec(b.hinge_m) << "\">"
          << inertial(b.com_m - b.hinge_m, b.mass_kg, b.inertia_kgm2) << "<joint name=\"hinge\" type=\"hinge\" axis=\""
          << vec(b.axis) << "\" range=\"" << num(b.lo_rad) << " " << num(b.hi_rad) << "\" frictionloss=\""
          << num(b.friction_Nm) << "\"" << stiff("solreffriction", "solimpfriction", dt)
          << stiff("solreflimit", "solimplimit", dt) << "/>";
        if (w.grasped) x << "<site name=\"grasp_body\" pos=\"" << vec(w.grasp.point_m - b.hinge_m) << "\"/>";
        x << "</body>\n";
    }
    x << "</worldbody>\n";
    if (w.grasped && !w.grasp.compliant)
        x << "<equality><connect site1=\"grasp_hand\" site2=\"grasp_body\"" << stiff("solref", "solimp", dt)
          << "/></equality>\n";
    x << "</mujoco>\n";
    return x.str();
}

bool bad_numbers(const mjData *d)
{
    return d->warning[mjWARN_BADQACC].number > 0 || d->warning[mjWARN_BADQVEL].number > 0 ||
           d->warning[mjWARN_BADQPOS].number > 0;
}

}  // namespace

MujocoEngine::~MujocoEngine()
{
    if (d_) mj_deleteData(d_);
    if (m_) mj_deleteModel(m_);
}

bool MujocoEngine::init(const ArmModel &arm, const double *q0_rad, double dt_s, double g_m_s2, const WorldSpec &world,
                        std::string &error)
{
    if (!engine_step_ok(dt_s, error)) return false;
    install_log_handler();
    arm_ = arm;
    world_ = world;
    Eigen::Isometry3d T[kMaxJoints], tcp;
    arm_fk(arm, q0_rad, T, tcp);
    const Eigen::Vector3d hand_site = T[arm.dof - 1].inverse() * world.grasp.point_m;
    mjcf_ = world_mjcf(arm, hand_site, dt_s, g_m_s2, world);
    char err[1000] = "";
    mjSpec *spec = mj_parseXMLString(mjcf_.c_str(), nullptr, err, sizeof err);
    if (!spec) {
        error = std::string("MuJoCo refuses the world it was given: ") + err;
        return false;
    }
    m_ = mj_compile(spec, nullptr);
    if (!m_) error = std::string("MuJoCo cannot compile the world: ") + mjs_getError(spec);
    mj_deleteSpec(spec);
    if (!m_) return false;
    d_ = mj_makeData(m_);
    for (int i = 0; i < arm.dof; ++i) d_->qpos[i] = q0_rad[i];
    hand_body_ = mj_name2id(m_, mjOBJ_BODY, ("link" + std::to_string(arm.dof)).c_str());
    if (world.hinged_body) {
        const int j = mj_name2id(m_, mjOBJ_JOINT, "hinge");
        panel_dof_ = m_->jnt_dofadr[j];
        panel_qpos_ = m_->jnt_qposadr[j];
    }
    if (world.grasped) {
        hand_site_ = mj_name2id(m_, mjOBJ_SITE, "grasp_hand");
        panel_site_ = mj_name2id(m_, mjOBJ_SITE, "grasp_body");
    }
    mj_step1(m_, d_);
    return !(world.grasped && world.grasp.compliant) || check_grasp_step(dt_s, error);
}

bool MujocoEngine::check_grasp_step(double h, std::string &error)
{
    // the least effective mass of the relative motion of the two grasp points: 1 / lambda_max(J M^-1 J^T)
    const int nv = static_cast<int>(m_->nv);
    std::vector<mjtNum> jh(3 * nv), jb(3 * nv), minv_jt(3 * nv);
    mj_jacSite(m_, d_, jh.data(), nullptr, hand_site_);
    mj_jacSite(m_, d_, jb.data(), nullptr, panel_site_);
    for (int k = 0; k < 3 * nv; ++k) jh[k] -= jb[k];
    mj_solveM(m_, d_, minv_jt.data(), jh.data(), 3);
    Eigen::Matrix3d A;
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) A(r, c) = mju_dot(jh.data() + r * nv, minv_jt.data() + c * nv, nv);
    const double m_least = 1.0 / Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(A).eigenvalues().maxCoeff();
    const double k = world_.grasp.stiffness_N_m, c = world_.grasp.damping_Ns_m;
    const double load = h * h * k / m_least + 2.0 * h * c / m_least;
    if (load < 2.0) return true;
    error = "door.grasp_stiffness_N_m = " + num(k) + ", door.grasp_damping_Ns_m = " + num(c) +
            ": the MuJoCo engine's explicit grasp spring is unstable at this step for the least effective mass at "
            "the grasp, " +
            num(m_least) + " kg (h^2 k/m + 2 h c/m = " + num(load) +
            ", must be below 2): lower them, take a shorter step or --engine ode";
    return false;
}

void MujocoEngine::add_hand_wrench(const Eigen::Vector3d &f, const Eigen::Vector3d &at, const Eigen::Vector3d &t)
{
    mj_applyFT(m_, d_, f.data(), t.data(), at.data(), hand_body_, d_->qfrc_applied);
}

void MujocoEngine::add_hinge_torque(double tau_Nm)
{
    if (panel_dof_ >= 0) d_->qfrc_applied[panel_dof_] += tau_Nm;
}

void MujocoEngine::spring_grasp()
{
    mjtNum vh[6], vb[6];
    mj_objectVelocity(m_, d_, mjOBJ_SITE, hand_site_, vh, 0);
    mj_objectVelocity(m_, d_, mjOBJ_SITE, panel_site_, vb, 0);
    const Eigen::Map<const Eigen::Vector3d> ph(d_->site_xpos + 3 * hand_site_), pb(d_->site_xpos + 3 * panel_site_);
    const Eigen::Vector3d rel_v(vh[3] - vb[3], vh[4] - vb[4], vh[5] - vb[5]);
    grasp_force_N_ = -world_.grasp.stiffness_N_m * (ph - pb) - world_.grasp.damping_Ns_m * rel_v;
    const Eigen::Vector3d on_body = -grasp_force_N_;
    mj_applyFT(m_, d_, grasp_force_N_.data(), nullptr, ph.data(), hand_body_, d_->qfrc_applied);
    mj_applyFT(m_, d_, on_body.data(), nullptr, pb.data(), m_->site_bodyid[panel_site_], d_->qfrc_applied);
}

void MujocoEngine::read_connect_force()
{
    // the connect's rows: residual site1 - site2 in O, so its force acts on site1 (the hand) as it stands
    int r = 0;
    for (int i = 0; i < d_->nefc && r < 3; ++i)
        if (d_->efc_type[i] == mjCNSTR_EQUALITY && d_->efc_id[i] == 0) grasp_force_N_[r++] = d_->efc_force[i];
}

void MujocoEngine::step(const double *tau_Nm)
{
    if (diverged_) return;
    for (int i = 0; i < arm_.dof; ++i) d_->qfrc_applied[i] += tau_Nm[i];
    if (world_.grasped && world_.grasp.compliant) spring_grasp();
    mj_step2(m_, d_);
    if (world_.grasped && !world_.grasp.compliant) read_connect_force();
    mju_zero(d_->qfrc_applied, static_cast<int>(m_->nv));
    mj_step1(m_, d_);
    // MuJoCo resets the state after a bad number and goes on: here the arm is lost instead, as on ODE
    diverged_ = bad_numbers(d_);
}

void MujocoEngine::brake(bool on, const double *tau_max_Nm)
{
    for (int i = 0; i < arm_.dof; ++i) m_->dof_frictionloss[i] = on ? tau_max_Nm[i] : 0.0;
}

void MujocoEngine::state(double *q_rad, double *dq_rad_s) const
{
    const double nan = std::numeric_limits<double>::quiet_NaN();
    for (int i = 0; i < arm_.dof; ++i) {
        if (q_rad) q_rad[i] = diverged_ ? nan : d_->qpos[i];
        if (dq_rad_s) dq_rad_s[i] = diverged_ ? nan : d_->qvel[i];
    }
}

double MujocoEngine::hinge_angle_rad() const { return panel_dof_ >= 0 ? d_->qpos[panel_qpos_] : 0.0; }
double MujocoEngine::hinge_rate_rad_s() const { return panel_dof_ >= 0 ? d_->qvel[panel_dof_] : 0.0; }
Eigen::Vector3d MujocoEngine::grasp_force_on_hand_N() const { return grasp_force_N_; }

double MujocoEngine::kinetic_energy_J() const
{
    // from each link's Jacobian at its centre of mass (mj_objectVelocity's XBODY velocity is not there)
    constexpr int kMaxDofs = kMaxJoints + 1;
    mjtNum jp[3 * kMaxDofs], jr[3 * kMaxDofs];
    const int nv = static_cast<int>(m_->nv);
    double ke = 0.0;
    for (int b = 1; b <= arm_.dof; ++b) {
        mj_jac(m_, d_, jp, jr, d_->xipos + 3 * b, b);
        Eigen::Vector3d lin = Eigen::Vector3d::Zero(), w = Eigen::Vector3d::Zero();
        for (int r = 0; r < 3; ++r) {
            lin[r] = mju_dot(jp + r * nv, d_->qvel, nv);
            w[r] = mju_dot(jr + r * nv, d_->qvel, nv);
        }
        const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> R(d_->ximat + 9 * b);
        const Eigen::Vector3d I(m_->body_inertia + 3 * b);
        ke += 0.5 * m_->body_mass[b] * lin.squaredNorm() + 0.5 * (R.transpose() * w).cwiseAbs2().dot(I);
    }
    return ke;
}

double MujocoEngine::potential_energy_J() const
{
    double pe = 0.0;
    for (int b = 1; b <= arm_.dof; ++b) pe += m_->body_mass[b] * -m_->opt.gravity[2] * d_->xipos[3 * b + 2];
    return pe;
}

}  // namespace varimp
