/* What the test image's startup offers its main: the stack's high-water mark and the instruction counter. */
#ifndef VI_M7_STARTUP_H
#define VI_M7_STARTUP_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

enum { VI_M7_STACK_PAINT = 0x5A5AA5A5u };

/* Paints the stack below the caller's frame; vi_m7_stack_used_bytes then tells the deepest use since. */
void vi_m7_paint_stack(void);
uint32_t vi_m7_stack_used_bytes(void);

/* SysTick on the processor clock, free-running down from 2^24 - 1. Under QEMU's -icount shift=0 one guest
 * instruction is one nanosecond of virtual time, so ticks count instructions at a fixed ratio, which
 * vi_m7_instructions_per_tick measures on a loop of known length. Intervals must stay below 2^24 ticks. */
void vi_m7_ticks_start(void);
uint32_t vi_m7_ticks(void);                /* the counter's current value */
uint32_t vi_m7_ticks_since(uint32_t then); /* ticks elapsed since then */
double vi_m7_instructions_per_tick(void);

#ifdef __cplusplus
}
#endif
#endif
