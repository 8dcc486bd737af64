/* generated from template block.c.j2 by sewt 0.1.0 — do not edit */
/* sewt_pilot_command: glue between named structs and the CasADi step function sewt_pilot_command_f. */
#include "sewt_pilot_command.h"

const sewt_pilot_command_state_t sewt_pilot_command_initial_state = {
    0.0, /* phi_cmd_int_rad */
    0.0, /* stick_fade */
};

const sewt_pilot_command_params_t sewt_pilot_command_default_params = {
    0.6108652381980153, /* rcah_limit_rad */
    1.0471975511965976, /* bank_limit_rad */
    0.26179938779914941, /* stick_rate_limit_rad_s */
    0.034906585039886591, /* blend_band_rad */
    3.0, /* stick_fade_s */
};

int sewt_pilot_command_initialize(sewt_pilot_command_t *m)
{
    m->x = sewt_pilot_command_initial_state;
    m->p = sewt_pilot_command_default_params;
    /* The math file says which real type it was compiled with; a mismatch would be a
     * silently different build, so refuse it. */
    return sewt_pilot_command_casadi_casadi_real_size() == (int)sizeof(sewt_real_t) ? 0 : -1;
}

/* Field-by-field copies: portable C99, no assumption about struct padding. */
static void sewt_pilot_command_pack(const sewt_pilot_command_t *m, const sewt_pilot_command_in_t *in, casadi_real *u, casadi_real *x, casadi_real *p)
{
    u[0] = in->stick_roll_rate_rad_s;
    u[1] = in->phi_rad;
    u[2] = in->ctrl_enable;
    x[0] = m->x.phi_cmd_int_rad;
    x[1] = m->x.stick_fade;
    p[0] = m->p.rcah_limit_rad;
    p[1] = m->p.bank_limit_rad;
    p[2] = m->p.stick_rate_limit_rad_s;
    p[3] = m->p.blend_band_rad;
    p[4] = m->p.stick_fade_s;
}

static void sewt_pilot_command_unpack(sewt_pilot_command_t *m, const casadi_real *x_next, const casadi_real *y, sewt_pilot_command_out_t *out)
{
    m->x.phi_cmd_int_rad = x_next[0];
    m->x.stick_fade = x_next[1];
    out->phi_cmd_rad = y[0];
    out->phi_dot_cmd_rad_s = y[1];
    out->attitude_weight = y[2];
}

void sewt_pilot_command_step(sewt_pilot_command_t *m, const sewt_pilot_command_in_t *in, sewt_pilot_command_out_t *out)
{
    sewt_pilot_command_pack(m, in, m->u_vec, m->x_vec, m->p_vec);
    m->arg[0] = m->x_vec;
    m->arg[1] = m->u_vec;
    m->arg[2] = m->p_vec;
    m->res[0] = m->x_next_vec;
    m->res[1] = m->y_vec;
    /* The generated function has no failure path (no solver, no allocation). */
    (void)sewt_pilot_command_f(m->arg, m->res, m->iw, m->w, 0);
    sewt_pilot_command_unpack(m, m->x_next_vec, m->y_vec, out);
}

void sewt_pilot_command_terminate(sewt_pilot_command_t *m)
{
    m->x = sewt_pilot_command_initial_state;
}
