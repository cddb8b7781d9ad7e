/*
 * tt_command.h - piecewise-constant attitude commands as in (69).
 * value[0] holds from the start; value[n] holds for t > t_step[n-1].
 * Derivatives are zero (docs/model.md V: the impulse at a step is not applied).
 */
#ifndef TILTRI_TT_COMMAND_H
#define TILTRI_TT_COMMAND_H

#include "tt_types.h"

#ifdef __cplusplus
extern "C" {
#endif

#define TT_CMD_MAX_STEPS 64

typedef struct {
    int n_steps;                           /* number of steps, 0..TT_CMD_MAX_STEPS       */
    double t_step[TT_CMD_MAX_STEPS];       /* step times, strictly increasing      [s]   */
    double value[TT_CMD_MAX_STEPS + 1][3]; /* attitude after 0, 1, ... steps       [rad] */
} tt_command;

tt_status tt_command_check(const tt_command *c);

/* Reference at time t [s]: y_d = value[number of t_step with t > t_step]. */
void tt_command_eval(const tt_command *c, double t, tt_ref *ref);

#ifdef __cplusplus
}
#endif

#endif /* TILTRI_TT_COMMAND_H */
