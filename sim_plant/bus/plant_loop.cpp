#include "plant_loop.hpp"

#include <cerrno>
#include <cmath>
#include <cstring>

#include "plant_body.hpp"
#include "plant_io.hpp"

extern "C" {
#include "common/vi_error.h"
#include "common/vi_loop_stats.h"
#include "common/vi_realtime.h"
#include "plant_node.h"
}

namespace varimp {
namespace {

// lock-step: a controller that opened its link after the first state was sent starts within this
constexpr double kRepeatFirstState_s = 0.01;

// The plant process: the arm and its world, and the bus around the node (plant_node.h: every rule of the
// lock-step protocol and, through the guard, of the arm's safety). Each step: sense -> send -> wait -> act.
struct Plant {
    const ArmModel &arm;
    const PlantConfig &cfg;
    vi_can_link &link;
    volatile sig_atomic_t *running;
    PlantReport &r;
    std::string &error;
    PlantBody body;
    vi_plant_node node{};
    PlantLcm lcm;
    vi_loop_profile prof{};
    PlantBus bus;
    StateDelay delay;             // --state-delay-ms: the state the controller sees, that many steps old
    bool external_human = false;  // the human's wrench comes from CAN or LCM (and is timed by the wall clock)

    Plant(const ArmModel &a, const PlantConfig &c, vi_can_link &l, volatile sig_atomic_t *run, PlantReport &rep,
          std::string &err)
        : arm(a), cfg(c), link(l), running(run), r(rep), error(err),
          body(a, c.scene, c.dt_s, c.engine), bus{l, {}, err, c.auth}
    {}

    bool fail(const std::string &why)
    {
        error = why;
        return false;
    }

    bool init()
    {
        const Scene &scene = cfg.scene;
        if (!body.init(cfg.practice_out != nullptr, error)) return false;
        const vi_plant_node_params np = plant_node_params(arm, cfg, kRepeatFirstState_s);
        if (vi_plant_node_init(&node, &np) != 0) return fail("the plant's safety parameters are out of range");
        node.rx.auth = cfg.auth;
        delay.steps = static_cast<int>(std::lround(1e-3 * cfg.params.state_delay_ms / cfg.dt_s));
        if (delay.steps > StateDelay::kMaxSteps) return fail("--state-delay-ms: more than 100 steps");
        r = PlantReport{};
        external_human = scene.human.source == HumanSource::Can || scene.human.source == HumanSource::Lcm;
        return lcm.open(cfg.lcm_url, scene.human, scene.human.source == HumanSource::Lcm, error);
    }

    bool run(double t_start)
    {
        const long steps = std::lround(cfg.scene.duration_s / cfg.dt_s);
        static Sensed s;  // large (kinematics, ground truth): out of the stack frame
        vi_plant_node_start(&node, t_start);
        vi_loop_profile_init(&prof, cfg.profile, t_start);
        for (long k = 0; k < steps && *running; ++k) {
            if (node.p.pace > 0.0)
                vi_sleep_until_s(vi_plant_node_not_before_s(&node, k));  // paced: not ahead of the wall clock
            sense(k, s);
            lap(PlantReport::kSense);
            if (!bus.send_step(s, k, cfg.scene.human.source, node)) return false;
            lap(PlantReport::kSend);
            if (!wait(k, s.js)) return false;
            lap(PlantReport::kWait);
            if (k == 0) {  // the controller's start is not a step's cost
                const double now = vi_monotonic_s();
                r.startup_s = now - t_start;
                vi_loop_profile_reset(&prof, now);
            }
            if (!actuate(k, s)) return false;
            r.steps = k + 1;
        }
        r.wall_s = vi_monotonic_s() - t_start;
        r.running_wall_s = r.steps > 0 ? r.wall_s - r.startup_s : 0.0;
        report();
        return true;
    }

    void lap(PlantReport::Phase ph)  // a clock read (a system call in UML): only with --profile
    {
        if (cfg.profile) vi_loop_profile_lap(&prof, ph, vi_monotonic_s());
    }

    // Step k as it is sensed, and the JointState that reports it.
    void sense(long k, Sensed &s)
    {
        Wrench6 w;
        double valid_s;
        if (lcm.take_human(w, valid_s)) body.world.set_external_human(w, vi_monotonic_s() + valid_s);  // holds valid_s
        body.sense(k, external_human ? vi_monotonic_s() : 0.0, s);  // the clock times only an external human's force
        s.js.PlantMode = vi_plant_node_mode_bits(&node, cfg.scene.gravity_compensation);
        delay.apply(k, s.js);
        vi_joint_state_clip(&s.js);  // a state beyond a signal's range is still sent, saturated
    }

    // Step k's wait for commands, as long as the node says (plant_node.h's table); then the watchdog's tick.
    bool wait(long k, const vi_joint_state_msg &js)
    {
        const bool clocked = vi_plant_node_next_kind(&node) != VI_PLANT_WAIT_COMMAND;  // its budget needs no clock read
        if (vi_plant_node_begin(&node, k, clocked ? vi_monotonic_s() : std::nan("")) == VI_PLANT_WAIT_COMMAND) {
            int64_t left_us = vi_plant_node_slice_us(&node, std::nan(""));  // one budget that the link's waits keep
            while (!node.over && *running) {
                vi_can_frame frame;
                const int n = vi_can_recv_within(&link, &frame, &left_us);
                if (n < 0) return bus.failed_receive(n);
                if (n == 1)
                    on_frame(frame);
                else if (left_us == 0)
                    vi_plant_node_on_silence(&node, std::nan(""));
            }
        }
        while (!node.over && *running) {
            const int what = vi_plant_node_on_silence(&node, vi_monotonic_s());
            if ((what & VI_PLANT_REPEAT_STATE) && !bus.send_state(js)) return false;
            if (node.over) break;
            vi_can_frame frame;
            const int n = vi_can_recv(&link, &frame, vi_plant_node_slice_us(&node, vi_monotonic_s()));
            if (n < 0) return bus.failed_receive(n);
            if (n == 1) on_frame(frame);
        }
        if (!vi_plant_node_end(&node, node.p.pace > 0.0 ? vi_monotonic_s() : std::nan("")))
            return fail("no controller answered the first joint state within " +
                        std::to_string(cfg.params.startup_wait_s) + " s" + no_answer_hint(cfg.auth));
        return true;
    }

    void on_frame(const vi_can_frame &frame)
    {
        vi_ft_wrench_msg ft;
        if (vi_plant_node_on_frame(&node, &frame, &ft) != VI_PLANT_FRAME_HUMAN ||
            cfg.scene.human.source != HumanSource::Can)
            return;
        Wrench6 w;
        const bool ok = wrench_from_can(ft, cfg.scene.human, w);  // within the scene's bounds
        if (ok) body.world.set_external_human(w, vi_monotonic_s() + 1e-3 * cfg.scene.human.can_timeout_ms);
        (ok ? r.human_msgs : r.human_rejected)++;
    }

    // The guard's torque on top of gravity compensation, the ground truth, then one ODE step.
    bool actuate(long k, Sensed &s)
    {
        double tau_motor[kMaxJoints] = {0};
        vi_plant_guard_torque(&node.guard, &node.p.guard, tau_motor);
        body.command(s, tau_motor, vi_plant_guard_held(&node.guard) != 0);
        lap(PlantReport::kPhysics);
        if (lcm.lcm) {  // utime as the type says: simulated time in lock-step, the clock the step ran on in real time
            const double t_s = cfg.lockstep ? static_cast<double>(k) * cfg.dt_s : vi_monotonic_s();
            ground_truth_of(arm, s, body.world, k, cfg.dt_s, t_s, node.guard, body.tau_motor_Nm, body.tau_friction_Nm,
                            s.gt);
            if (!lcm.publish(s.gt)) return fail("publishing the ground truth on LCM failed");
        }
        if (!lcm.drain()) return fail("reading LCM failed");
        lap(PlantReport::kGroundTruth);
        body.step(k, s);
        lap(PlantReport::kPhysics);
        return true;
    }

    void report()
    {
        node_report(node, r);
        r.link = link.stats;
        r.faulty = link.fault != nullptr;
        if (link.fault) r.fault = link.fault->stats;
        std::memcpy(r.phase_s, prof.phase_s, sizeof r.phase_s);
        if (cfg.scene.human.source == HumanSource::Lcm) {
            r.human_msgs = lcm.accepted;
            r.human_rejected = lcm.rejected;
        }
        body.human_impedance(r);
    }
};

}  // namespace

bool run_plant(const ArmModel &arm, const PlantConfig &cfg, vi_can_link &link, volatile sig_atomic_t *running,
               PlantReport &r, std::string &error)
{
    Plant plant(arm, cfg, link, running, r, error);
    return plant.init() && plant.run(vi_monotonic_s()) &&
           (!cfg.practice_out || write_profile(cfg.practice_out, plant.body.world.practice_learned(), error));
}

}  // namespace varimp
