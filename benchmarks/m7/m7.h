/* m7.h - the bare-metal side of the Cortex-M7 instruction count (count_m7.c): semihosting output and
 * exit (startup.c), and the calibration routines of known instruction count (calib.S). */
#ifndef TT_M7_H
#define TT_M7_H

/* write a NUL-terminated string to the host (semihosting SYS_WRITE0) */
void m7_puts(const char *s);
/* end the program: QEMU exits 0 when ok, 1 otherwise (semihosting SYS_EXIT) */
void m7_exit(int ok);

/* calib.S: each executes exactly the instructions its comment states */
void m7_empty(void *ctx);  /* bx lr: 1 */
void m7_spin(void *n);     /* n >= 1 passes of subs + bne, then bx lr: 2 n + 1 */
void m7_nops37(void *ctx); /* 37 nop, then bx lr: 38 */

#endif
