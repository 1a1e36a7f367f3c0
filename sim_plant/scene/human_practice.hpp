// What practice gives the simulated operator of paper 2 (scene [human] practised = true), as the
// motor-control literature describes the adaptation of subjects who "practiced the task. Recording began
// when the subject felt confident" (paper 2, Section V):
//
//  - an internal model of the task's forces: a feedforward force F_ff(g) over the task's progress g (pass i
//    at phase s: g = i + s; standing before the first pass g = 0, in the pause after pass i g = i + 1),
//    learned trial by trial by feedback-error learning (Kawato, Furukawa, Suzuki, Biol. Cybern. 57, 1987;
//    the feedforward update of Franklin, Burdet et al., J. Neurosci. 28(44), 2008) in the state-space form of
//    trial-by-trial adaptation (Thoroughman, Shadmehr, Nature 407, 2000; Smith, Ghazizadeh, Shadmehr, PLoS
//    Biol. 4(6), 2006): after a trial, each node keeps a fraction `retention` of what it held and takes over a
//    fraction `rate` of the arm's mean feedback force there,
//        F_ff,k+1(g_j) = retention F_ff,k(g_j) + rate mean F_fb,k(g_j),   F_fb = -K_h (x - x_h) - K_hv (x' - x_h').
//    Retention below 1 is why adaptation stops short of the whole force: with retention 0.8 and rate 0.6
//    (defaults) a subject compensates rate / (1 - retention + rate) = 75 % of a force felt through its arm
//    alone, the asymptote of Smith et al.'s two-state fit (A_f 0.59, B_f 0.21, A_s 0.992, B_s 0.02: S / (1 + S)
//    with S = B_f / (1 - A_f) + B_s / (1 - A_s)), reached within 4 trials (their subjects take longer; ours
//    practise 4 trials per condition). A practised subject, not a perfect one: paper 2 reports the control-off
//    trials "largely affected" by the disturbance.
//    in the task plane (x, y; in z the hand presses on the surface, which stops it, so a z error never
//    shrinks and is no model of a force). What a trial teaches at one place generalises to its neighbours
//    (Donchin, Francis, Shadmehr, J. Neurosci. 23(27), 2003): the mean is a Gaussian kernel average over the
//    nodes, of width `spread` in progress (0.05 of a pass: 3 cm of paper 2's 63 cm circle). That is also what
//    keeps trial-by-trial learning from building up an oscillation of the closed loop it saw (the low-pass
//    "Q filter" of iterative learning control). The environment and the robot's law enter only through what
//    the arm felt, so a subject practised under one condition has learned that condition's forces;
//  - impedance tuned to the instability (Burdet, Osu, Franklin, Milner, Kawato, Nature 414, 2001: after
//    practice in a divergent field the endpoint stiffness rises along the direction of instability; Tee,
//    Burdet, Chew, Milner, Biol. Cybern. 90, 2004, model it as stiffness increased to compensate the
//    environment's instability): per axis j, the largest divergence of the virtual field along the path,
//    max(0, dd_j/dx_j) and max(0, dd_j/dx'_j), is added to K_h and K_hv, times `cocontraction` (1: the net
//    stiffness and viscosity of arm and field are at least the arm's own, the smallest increase that keeps the
//    practised subject's hand as stable in the field as without it; the size is our reading: the papers give
//    the direction, not a gain).
// The profile file (scene key human.feedforward_file, written by varimp_plant --practice-out): CSV with the
// header `progress,F_x_N,F_y_N`, progress strictly increasing from 0 to the scene's iterations.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Dense>

namespace varimp {

struct FeedforwardProfile {
    std::vector<double> progress;      // nodes g_j, strictly increasing, 0 .. passes
    std::vector<Eigen::Vector2d> F_N;  // F_ff at each node, task plane (x, y)
    bool empty() const { return progress.empty(); }
    // F_ff(g) by linear interpolation between nodes (the end nodes' values beyond them); zero when empty.
    Eigen::Vector2d at(double g) const;
};

// A zero profile of nodes_per_pass nodes per pass over passes passes (nodes at g = j / nodes_per_pass).
FeedforwardProfile zero_profile(int passes, int nodes_per_pass);
// Reads a profile file for a scene of `passes` passes. false + "FILE:LINE: what" (bad header, a field that is
// not a finite number, progress not increasing or not from 0 to passes, |F| above max_force_N).
bool load_profile(const std::string &path, int passes, double max_force_N, FeedforwardProfile &out, std::string &error);
// Writes the profile (a temporary file renamed into place: a reader never sees half of it). false + message.
bool write_profile(const std::string &path, const FeedforwardProfile &p, std::string &error);

// Feedback-error learning over one trial: the arm's feedback force, accumulated at the nodes about each
// step's progress (hat weights), then the profile the next trial starts from.
class PracticeTrial {
public:
    explicit PracticeTrial(const FeedforwardProfile &start);
    void observe(double progress, const Eigen::Vector2d &F_fb_N);
    // retention * start + rate * (the feedback's Gaussian kernel mean about each node, width spread [progress]);
    // with no step near a node (kernel weight below 1e-9 of a step's), the node keeps its value.
    FeedforwardProfile learned(double retention, double rate, double spread) const;

private:
    FeedforwardProfile start_;
    std::vector<Eigen::Vector2d> sum_;
    std::vector<double> weight_;
};

}  // namespace varimp
