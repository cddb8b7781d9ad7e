/* startup.c - reset and vector table for QEMU's mps2-an500 (Cortex-M7), with output and exit by Arm
 * semihosting (QEMU's -semihosting-config enable=on). QEMU loads every section of the ELF where
 * m7.ld links it, so the reset clears .bss, turns the FPU on (CPACR CP10/CP11) and calls main. */
#include <stdint.h>

#include "m7.h"

extern uint32_t __bss_start, __bss_end, __stack_top;
int main(void);
void m7_reset(void);
static void m7_fault(void);

__attribute__((section(".vectors"), used)) static void (*const vectors[16])(void) = {
    (void (*)(void))(uintptr_t)&__stack_top, m7_reset, m7_fault, m7_fault, m7_fault, m7_fault, m7_fault,
    0, 0, 0, 0, m7_fault, m7_fault, 0, m7_fault, m7_fault};

static void semihost(int op, const void *arg)
{
    register int r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
}

void m7_puts(const char *s) { semihost(0x04, s); }

void m7_exit(int ok)
{
    /* ADP_Stopped_ApplicationExit (QEMU exits 0), else ADP_Stopped_RunTimeErrorUnknown (exits 1) */
    semihost(0x18, (const void *)(uintptr_t)(ok ? 0x20026u : 0x20023u));
    for (;;) {
    }
}

static void m7_fault(void)
{
    m7_puts("fault: the program took an exception\n");
    m7_exit(0);
}

void m7_reset(void)
{
    uint32_t *w;
    for (w = &__bss_start; w < &__bss_end; ++w) *w = 0;
    *(volatile uint32_t *)0xE000ED88u |= 0xFu << 20; /* CPACR: CP10, CP11 full access */
    __asm__ volatile("dsb\n\tisb" ::: "memory");
    m7_exit(main() == 0);
}
