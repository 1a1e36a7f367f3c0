// The simulated human operator of paper 2 (eq. 2; parameters in scene.hpp, HumanParams): a target x_h
// moving along a path in task coordinates, pass after pass with seeded trial-to-trial timing, and the
// wrench of the human arm, f_h = M_h x_h'' + B_h x_h' - K_h (x - x_h) - K_hv (x' - x_h').
#pragma once

#include <vector>

#include <Eigen/Dense>

#include "scene.hpp"

namespace varimp {

struct HumanTarget {
    Eigen::Vector3d p_m, v_m_s, a_m_s2;  // task coordinates
    int pass;                             // 0-based pass, -1 before the first, iterations after the last
    bool moving;                          // within a pass's movement (not before, in a pause or after the last)
};

class HumanOperator {
public:
    // Draws the pass durations. contact: the target's z follows the surface (minus press_m).
    void init(const HumanParams &p, const ContactParams *contact, bool curved_surface);
    // The path's start point in task coordinates (the scene's default origin puts it at the start TCP).
    Eigen::Vector3d path_start_m() const;
    HumanTarget target(double t_s) const;
    Eigen::Vector3d force_N(const HumanTarget &x_h, const Eigen::Vector3d &x_m, const Eigen::Vector3d &v_m_s) const;
    const std::vector<double> &pass_durations_s() const { return pass_s_; }

private:
    HumanParams p_{};
    const ContactParams *contact_ = nullptr;
    bool curved_ = false;
    std::vector<double> pass_s_;
    // path point, first and second derivative with respect to the phase s in [0, 1]
    void path(double s, Eigen::Vector3d &p, Eigen::Vector3d &dp, Eigen::Vector3d &ddp) const;
};

}  // namespace varimp
