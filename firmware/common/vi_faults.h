/* Latched fault bits of the controller, published in telemetry (fault_bits) and on CAN
 * (CtrlStatus.Faults). Each bit is defined once here; a latched bit stays set until an explicit reset. */
#ifndef VI_FAULTS_H
#define VI_FAULTS_H

#ifdef __cplusplus
extern "C" {
#endif

enum vi_fault {
    VI_FAULT_NONFINITE_COMMAND = 1u << 0, /* a torque command held NaN or Inf */
    VI_FAULT_LAW_INPUT = 1u << 1,         /* a control law refused its input (NaN, out of range) */
    VI_FAULT_STATE_STALE = 1u << 2,       /* joint state frames stopped arriving */
    VI_FAULT_STATE_INVALID = 1u << 3,     /* joint states failed length, CRC, counter or joint-limit checks */
    VI_FAULT_WRENCH_BOUND = 1u << 4,      /* the human wrench exceeded its configured bound */
    VI_FAULT_TANK_DEPLETED = 1u << 5,     /* the energy tank cut the varying stiffness */
    VI_FAULT_DEADLINE = 1u << 6,          /* the 1 kHz deadline was missed too often */
    VI_FAULT_PLANT_BRAKED = 1u << 7       /* the plant reported its brake engaged (its watchdog or an E-stop) */
};

#ifdef __cplusplus
}
#endif
#endif
