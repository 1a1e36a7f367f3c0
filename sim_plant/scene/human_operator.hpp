// The simulated human operator of paper 2 (eq. 2; parameters in scene.hpp, HumanParams): a target x_h
// moving along a path in task coordinates, pass after pass with seeded trial-to-trial timing, and the
// wrench of the human arm, f_h = M_h x_h'' + B_h x_h' + F_ff(g) - K_h (x - x_h) - K_hv (x' - x_h'), where a
// practised subject's K_h, K_hv (per axis) carry the co-contraction and F_ff its internal model of the
// task's forces (human_practice.hpp); an unpractised one has F_ff = 0 and the arm's own K_h, K_hv.
#pragma once

#include <vector>

#include <Eigen/Dense>

#include "scene.hpp"

namespace varimp {

struct HumanTarget {
    Eigen::Vector3d p_m, v_m_s, a_m_s2;  // task coordinates
    int pass;                            // 0-based pass, -1 before the first, iterations after the last
    bool moving;                         // within a pass's movement (not before, in a pause or after the last)
    double progress;                     // g: pass + phase (0 before the first, pass + 1 in the pause after it)
};

class HumanOperator {
public:
    // Draws the pass durations. contact: the target's z follows the surface (minus press_m). field: the virtual
    // field a practised subject co-contracts against (NULL: none).
    void init(const HumanParams &p, const ContactParams *contact, bool curved_surface, const FieldParams *field);
    // The path's start point in task coordinates (the scene's default origin puts it at the start TCP).
    Eigen::Vector3d path_start_m() const;
    HumanTarget target(double t_s) const;
    Eigen::Vector3d force_N(const HumanTarget &x_h, const Eigen::Vector3d &x_m, const Eigen::Vector3d &v_m_s) const;
    // The arm's feedback part of force_N, -K_h (x - x_h) - K_hv (x' - x_h') (what practice learns from).
    Eigen::Vector3d feedback_N(const HumanTarget &x_h, const Eigen::Vector3d &x_m, const Eigen::Vector3d &v_m_s) const;
    const std::vector<double> &pass_durations_s() const { return pass_s_; }
    // The arm's stiffness [N/m] and viscosity [Ns/m] per axis of task coordinates, co-contraction included.
    const Eigen::Vector3d &stiffness_N_m() const { return K_; }
    const Eigen::Vector3d &viscosity_Ns_m() const { return K_v_; }

private:
    HumanParams p_{};
    const ContactParams *contact_ = nullptr;
    bool curved_ = false;
    std::vector<double> pass_s_;
    Eigen::Vector3d K_ = Eigen::Vector3d::Zero(), K_v_ = Eigen::Vector3d::Zero();
    // path point, first and second derivative with respect to the phase s in [0, 1]
    void path(double s, Eigen::Vector3d &p, Eigen::Vector3d &dp, Eigen::Vector3d &ddp) const;
};

}  // namespace varimp
