/* The controller's two bit fields, each defined once here and mirrored by the DBC's value tables (VAL_ of
 * CtrlStatus.Faults and CtrlStatus.Status; firmware/app/supervisor.c checks they agree at compile time):
 *  - faults, latched: set once, the command ramps to the safe torque and stays there until a restart;
 *    telemetry fault_bits, CtrlStatus.Faults;
 *  - status, per step: true of this step only, the arm stays under control; telemetry status_bits,
 *    CtrlStatus.Status (the latest step's). */
#ifndef VI_FAULTS_H
#define VI_FAULTS_H

#ifdef __cplusplus
extern "C" {
#endif

enum vi_fault {
    VI_FAULT_NONFINITE_COMMAND = 1u << 0, /* a torque command held NaN or Inf */
    VI_FAULT_LAW_INPUT = 1u << 1,         /* a control law refused its input (NaN, out of range) */
    VI_FAULT_STATE_STALE = 1u << 2,       /* joint state frames stopped arriving */
    VI_FAULT_STATE_INVALID = 1u << 3,     /* max_invalid_states joint-state frames in a row failed length, CRC or
                                             counter checks */
    /* bits 4 and 5 held WRENCH_BOUND and TANK_DEPLETED before they became status bits: left unused */
    VI_FAULT_DEADLINE = 1u << 6,          /* the 1 kHz deadline was missed too often */
    VI_FAULT_PLANT_BRAKED = 1u << 7,      /* the plant reported its brake engaged (its watchdog or an E-stop) */
    VI_FAULT_STATE_IMPLAUSIBLE = 1u << 8  /* a CRC-valid joint state the arm cannot be in (beyond a stop, twice
                                             its rated speed, a clipped value): latched at once */
};

enum vi_status {
    VI_STATUS_WRENCH_BOUND = 1u << 0,  /* the human wrench exceeded its bound: not followed this step */
    VI_STATUS_TANK_DEPLETED = 1u << 1  /* the energy tank cut the varying stiffness this step (K = K_c) */
};

#ifdef __cplusplus
}
#endif
#endif
