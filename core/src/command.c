/* command.c - piecewise-constant attitude commands, (69). */
#include "tiltri/tt_command.h"

tt_status tt_command_check(const tt_command *c)
{
    int i, k;
    if (!c) return TT_ERR_NULL;
    if (c->n_steps < 0 || c->n_steps > TT_CMD_MAX_STEPS) return TT_ERR_PARAM;
    for (i = 0; i < c->n_steps; ++i) {
        if (!isfinite(c->t_step[i])) return TT_ERR_PARAM;
        if (i > 0 && !(c->t_step[i] > c->t_step[i - 1])) return TT_ERR_PARAM;
    }
    for (i = 0; i <= c->n_steps; ++i)
        for (k = 0; k < 3; ++k)
            if (!isfinite(c->value[i][k])) return TT_ERR_PARAM;
    return TT_OK;
}

void tt_command_eval(const tt_command *c, double t, tt_ref *ref)
{
    int n = 0, k;
    while (n < c->n_steps && t > c->t_step[n]) ++n; /* (69): the first value holds for t <= 10 s */
    for (k = 0; k < 3; ++k) {
        ref->yd[k] = (tt_real)c->value[n][k];
        ref->yd_dot[k] = 0;
        ref->yd_ddot[k] = 0;
    }
}
