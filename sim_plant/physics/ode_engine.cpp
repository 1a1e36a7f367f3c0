#include "ode_engine.hpp"

#include <cmath>
#include <mutex>

namespace varimp {
namespace {

void ode_init_once()
{
    static std::once_flag once;
    std::call_once(once, [] { dInitODE2(0); });
}

double wrap_pi(double a)
{
    const double two_pi = 2.0 * M_PI;
    a = std::fmod(a + M_PI, two_pi);
    if (a < 0) a += two_pi;
    return a - M_PI;
}

}  // namespace

OdeEngine::~OdeEngine()
{
    if (world_) dWorldDestroy(world_);
}

void OdeEngine::place(const double *q_rad)
{
    Eigen::Isometry3d T[kMaxJoints], tcp;
    arm_fk(arm_, q_rad, T, tcp);
    for (int i = 0; i < arm_.dof; ++i) {
        const Eigen::Vector3d c = T[i] * arm_.link[i].com_m;
        dBodySetPosition(body_[i], c.x(), c.y(), c.z());
        dMatrix3 R;
        for (int r = 0; r < 3; ++r) {
            for (int k = 0; k < 3; ++k) R[4 * r + k] = T[i].linear()(r, k);
            R[4 * r + 3] = 0.0;
        }
        dBodySetRotation(body_[i], R);
        dBodySetLinearVel(body_[i], 0, 0, 0);
        dBodySetAngularVel(body_[i], 0, 0, 0);
    }
}

bool OdeEngine::init(const ArmModel &arm, const double *q0_rad, double dt_s, double g_m_s2, const WorldSpec &world,
                     std::string &error)
{
    if (!engine_step_ok(dt_s, error)) return false;
    ode_init_once();
    arm_ = arm;
    dt_s_ = dt_s;
    g_ = g_m_s2;
    world_ = dWorldCreate();
    dWorldSetGravity(world_, 0, 0, -g_m_s2);
    dWorldSetERP(world_, 0.2);
    // rigid hinges (contacts bring their own softness): one-step accelerations then match rigid-body
    // dynamics to ~1e-9; the default 1e-10 leaves errors of ~1e-4 rad/s^2
    dWorldSetCFM(world_, 0.0);
    for (int i = 0; i < arm_.dof; ++i) {
        // build at mid-range (continuous joints at 0), so that every limited joint stays within +-pi of it
        const bool bounded = std::isfinite(arm_.q_min_rad[i]) && std::isfinite(arm_.q_max_rad[i]);
        q_build_[i] = bounded ? 0.5 * (arm_.q_min_rad[i] + arm_.q_max_rad[i]) : 0.0;
        body_[i] = dBodyCreate(world_);
        const LinkInertia &li = arm_.link[i];
        dMass m;
        dMassSetParameters(&m, li.mass_kg, 0, 0, 0, li.inertia_kgm2(0, 0), li.inertia_kgm2(1, 1), li.inertia_kgm2(2, 2),
                           li.inertia_kgm2(0, 1), li.inertia_kgm2(0, 2), li.inertia_kgm2(1, 2));
        if (!dMassCheck(&m)) {
            error = "link of joint '" + arm_.joint_name[i] + "': ODE refuses its mass/inertia";
            return false;
        }
        dBodySetMass(body_[i], &m);
        dBodySetGyroscopicMode(body_[i], 1);
    }
    place(q_build_);
    Eigen::Isometry3d T[kMaxJoints], tcp;
    arm_fk(arm_, q_build_, T, tcp);
    for (int i = 0; i < arm_.dof; ++i) {
        hinge_[i] = dJointCreateHinge(world_, nullptr);
        dJointAttach(hinge_[i], body_[i], i == 0 ? nullptr : body_[i - 1]);  // (child, parent): URDF signs
        const Eigen::Vector3d o = T[i].translation(), a = T[i].linear() * arm_.axis[i];
        dJointSetHingeAnchor(hinge_[i], o.x(), o.y(), o.z());
        dJointSetHingeAxis(hinge_[i], a.x(), a.y(), a.z());
    }
    place(q0_rad);
    for (int i = 0; i < arm_.dof; ++i) {
        q_[i] = q0_rad[i];
        last_angle_[i] = dJointGetHingeAngle(hinge_[i]);
    }
    if (world.hinged_body) build_hinged_body(world);
    return true;
}

void OdeEngine::build_hinged_body(const WorldSpec &w)
{
    const HingedBody &b = w.body;
    panel_ = dBodyCreate(world_);
    dBodySetPosition(panel_, b.com_m.x(), b.com_m.y(), b.com_m.z());
    dMass m;
    const Eigen::Matrix3d &I = b.inertia_kgm2;
    dMassSetParameters(&m, b.mass_kg, 0, 0, 0, I(0, 0), I(1, 1), I(2, 2), I(0, 1), I(0, 2), I(1, 2));
    dBodySetMass(panel_, &m);
    panel_hinge_ = dJointCreateHinge(world_, nullptr);
    dJointAttach(panel_hinge_, panel_, nullptr);
    dJointSetHingeAnchor(panel_hinge_, b.hinge_m.x(), b.hinge_m.y(), b.hinge_m.z());
    dJointSetHingeAxis(panel_hinge_, b.axis.x(), b.axis.y(), b.axis.z());
    dJointSetHingeParam(panel_hinge_, dParamVel, 0.0);
    dJointSetHingeParam(panel_hinge_, dParamFMax, b.friction_Nm);
    dJointSetHingeParam(panel_hinge_, dParamLoStop, b.lo_rad);
    dJointSetHingeParam(panel_hinge_, dParamHiStop, b.hi_rad);
    if (!w.grasped) return;
    const GraspSpec &g = w.grasp;
    grasp_ = dJointCreateBall(world_, nullptr);
    dJointAttach(grasp_, body_[arm_.dof - 1], panel_);  // feedback f1: the force on the hand
    dJointSetBallAnchor(grasp_, g.point_m.x(), g.point_m.y(), g.point_m.z());
    dJointSetFeedback(grasp_, &grasp_feedback_);
    if (g.compliant) {
        const double hk = dt_s_ * g.stiffness_N_m, c = g.damping_Ns_m;
        dJointSetBallParam(grasp_, dParamERP, hk / (hk + c));
        dJointSetBallParam(grasp_, dParamCFM, 1.0 / (hk + c));
    }
}

void OdeEngine::add_hand_wrench(const Eigen::Vector3d &f, const Eigen::Vector3d &at, const Eigen::Vector3d &t)
{
    dBodyID hand = body_[arm_.dof - 1];
    dBodyAddForceAtPos(hand, f.x(), f.y(), f.z(), at.x(), at.y(), at.z());
    dBodyAddTorque(hand, t.x(), t.y(), t.z());
}

void OdeEngine::add_hinge_torque(double tau_Nm)
{
    if (panel_hinge_) dJointAddHingeTorque(panel_hinge_, tau_Nm);
}

double OdeEngine::hinge_angle_rad() const { return panel_hinge_ ? dJointGetHingeAngle(panel_hinge_) : 0.0; }
double OdeEngine::hinge_rate_rad_s() const { return panel_hinge_ ? dJointGetHingeAngleRate(panel_hinge_) : 0.0; }

Eigen::Vector3d OdeEngine::grasp_force_on_hand_N() const
{
    return Eigen::Vector3d(grasp_feedback_.f1[0], grasp_feedback_.f1[1], grasp_feedback_.f1[2]);
}

void OdeEngine::read_angles()
{
    for (int i = 0; i < arm_.dof; ++i) {
        const double a = dJointGetHingeAngle(hinge_[i]);
        q_[i] += wrap_pi(a - last_angle_[i]);  // unwrapped: continuous through +-pi
        last_angle_[i] = a;
    }
}

void OdeEngine::step(const double *tau_Nm)
{
    for (int i = 0; i < arm_.dof; ++i) dJointAddHingeTorque(hinge_[i], tau_Nm[i]);
    dWorldStep(world_, dt_s_);
    read_angles();
}

void OdeEngine::brake(bool on, const double *tau_max_Nm)
{
    for (int i = 0; i < arm_.dof; ++i) {
        dJointSetHingeParam(hinge_[i], dParamVel, 0.0);
        dJointSetHingeParam(hinge_[i], dParamFMax, on ? tau_max_Nm[i] : 0.0);
    }
}

void OdeEngine::state(double *q_rad, double *dq_rad_s) const
{
    for (int i = 0; i < arm_.dof; ++i) {
        if (q_rad) q_rad[i] = q_[i];
        if (dq_rad_s) dq_rad_s[i] = dJointGetHingeAngleRate(hinge_[i]);
    }
}

double OdeEngine::kinetic_energy_J() const
{
    double ke = 0.0;
    for (int i = 0; i < arm_.dof; ++i) {
        const dReal *v = dBodyGetLinearVel(body_[i]), *w = dBodyGetAngularVel(body_[i]),
                    *R = dBodyGetRotation(body_[i]);
        Eigen::Matrix3d Rm;
        for (int r = 0; r < 3; ++r)
            for (int k = 0; k < 3; ++k) Rm(r, k) = R[4 * r + k];
        const Eigen::Vector3d vel(v[0], v[1], v[2]), om(w[0], w[1], w[2]);
        const Eigen::Matrix3d I = Rm * arm_.link[i].inertia_kgm2 * Rm.transpose();
        ke += 0.5 * arm_.link[i].mass_kg * vel.squaredNorm() + 0.5 * om.dot(I * om);
    }
    return ke;
}

double OdeEngine::potential_energy_J() const
{
    double pe = 0.0;
    for (int i = 0; i < arm_.dof; ++i) pe += arm_.link[i].mass_kg * g_ * dBodyGetPosition(body_[i])[2];
    return pe;
}

}  // namespace varimp
