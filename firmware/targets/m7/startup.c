/* Reset and fault vectors of the Cortex-M7 test image: copy .data, zero .bss, paint the stack (for the
 * high-water mark), turn on the FPU (CP10/CP11 full access: the double-precision fpv5-d16), run the C++
 * constructors, call main and hand its status to semihosting. A fault ends the run with status 1. */
#include <stdint.h>
#include <string.h>

#include "semihost.h"
#include "startup.h"

extern uint32_t __data_start[], __data_end[], __data_load[], __bss_start[], __bss_end[];
extern uint32_t __stack_limit[], __stack_top[];
extern void (*__init_array_start[])(void), (*__init_array_end[])(void);
int main(void);

#define SCB_CPACR (*(volatile uint32_t *)0xE000ED88u)
#define SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018u)

void vi_m7_ticks_start(void)
{
    SYST_RVR = 0xFFFFFFu;
    SYST_CVR = 0;
    SYST_CSR = 0x5u; /* enable, processor clock, no interrupt */
}

uint32_t vi_m7_ticks(void) { return SYST_CVR; }

uint32_t vi_m7_ticks_since(uint32_t then) { return (then - SYST_CVR) & 0xFFFFFFu; }

double vi_m7_instructions_per_tick(void)
{
    enum { LOOPS = 1000000 }; /* 2 instructions each: subs, bne */
    uint32_t n = LOOPS;
    const uint32_t t0 = vi_m7_ticks();
    __asm__ volatile("1: subs %0, %0, #1\n\tbne 1b" : "+r"(n) : : "cc");
    const uint32_t ticks = vi_m7_ticks_since(t0);
    return 2.0 * LOOPS / (double)ticks;
}

void vi_m7_paint_stack(void)
{
    uint32_t *sp;
    __asm__ volatile("mov %0, sp" : "=r"(sp));
    for (uint32_t *w = __stack_limit; w < sp - 16; ++w) *w = VI_M7_STACK_PAINT;
}

uint32_t vi_m7_stack_used_bytes(void)
{
    const uint32_t *w = __stack_limit;
    while (w < __stack_top && *w == VI_M7_STACK_PAINT) ++w;
    return (uint32_t)((uintptr_t)__stack_top - (uintptr_t)w);
}

__attribute__((noreturn)) void vi_m7_reset(void)
{
    memcpy(__data_start, __data_load, (size_t)((uintptr_t)__data_end - (uintptr_t)__data_start));
    memset(__bss_start, 0, (size_t)((uintptr_t)__bss_end - (uintptr_t)__bss_start));
    SCB_CPACR |= 0xFu << 20;
    __asm__ volatile("dsb\n\tisb" ::: "memory");
    vi_m7_paint_stack();
    for (void (**f)(void) = __init_array_start; f < __init_array_end; ++f) (*f)();
    vi_sh_exit(main());
}

static void fault(void)
{
    vi_sh_write("{\"fault\": true}\n");
    vi_sh_exit(1);
}

/* an allocation or a failed check in a library ends the run, it never returns */
void abort(void)
{
    vi_sh_write("{\"abort\": true}\n");
    vi_sh_exit(1);
}

__attribute__((section(".vectors"), used)) static const void *const vectors[16] = {
    __stack_top,
    (const void *)vi_m7_reset,
    (const void *)fault,
    (const void *)fault,
    (const void *)fault,
    (const void *)fault,
    (const void *)fault,
    0,
    0,
    0,
    0,
    (const void *)fault,
    (const void *)fault,
    0,
    (const void *)fault,
    (const void *)fault,
};
