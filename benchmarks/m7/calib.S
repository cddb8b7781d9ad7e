/* calib.S - routines whose instruction counts are known by construction (Thumb-2), the calibration
 * of count_m7.c: measured against m7_empty, m7_spin(n) must count 2 n and m7_nops37 37. */
    .syntax unified
    .thumb
    .text

    .global m7_empty
    .type m7_empty, %function
    .thumb_func
m7_empty:                   @ 1 instruction
    bx lr
    .size m7_empty, . - m7_empty

    .global m7_spin
    .type m7_spin, %function
    .thumb_func
m7_spin:                    @ r0 = n >= 1: 2 n + 1 instructions
1:  subs r0, r0, #1
    bne 1b
    bx lr
    .size m7_spin, . - m7_spin

    .global m7_nops37
    .type m7_nops37, %function
    .thumb_func
m7_nops37:                  @ 38 instructions
    .rept 37
    nop
    .endr
    bx lr
    .size m7_nops37, . - m7_nops37
