/* generated from template block.c.j2 by sewt 0.1.0 — do not edit */
/* sewt_pwm_map: glue between named structs and the CasADi step function sewt_pwm_map_f. */
#include "sewt_pwm_map.h"

const sewt_pwm_map_state_t sewt_pwm_map_initial_state = {
    0.0,
};

const sewt_pwm_map_params_t sewt_pwm_map_default_params = {
    760000.0, /* flap1_neutral_ns */
    509295.79999999999, /* flap1_gain_ns_per_rad */
    400000.0, /* flap1_min_ns */
    1120000.0, /* flap1_max_ns */
    760000.0, /* flap2_neutral_ns */
    509295.79999999999, /* flap2_gain_ns_per_rad */
    400000.0, /* flap2_min_ns */
    1120000.0, /* flap2_max_ns */
    760000.0, /* flap3_neutral_ns */
    509295.79999999999, /* flap3_gain_ns_per_rad */
    400000.0, /* flap3_min_ns */
    1120000.0, /* flap3_max_ns */
    760000.0, /* flap4_neutral_ns */
    509295.79999999999, /* flap4_gain_ns_per_rad */
    400000.0, /* flap4_min_ns */
    1120000.0, /* flap4_max_ns */
};

int sewt_pwm_map_initialize(sewt_pwm_map_t *m)
{
    m->x = sewt_pwm_map_initial_state;
    m->p = sewt_pwm_map_default_params;
    /* The math file says which real type it was compiled with; a mismatch would be a
     * silently different build, so refuse it. */
    return sewt_pwm_map_casadi_casadi_real_size() == (int)sizeof(sewt_real_t) ? 0 : -1;
}

/* Field-by-field copies: portable C99, no assumption about struct padding. */
static void sewt_pwm_map_pack(const sewt_pwm_map_t *m, const sewt_pwm_map_in_t *in, casadi_real *u, casadi_real *x, casadi_real *p)
{
    u[0] = in->flap1_cmd_rad;
    u[1] = in->flap2_cmd_rad;
    u[2] = in->flap3_cmd_rad;
    u[3] = in->flap4_cmd_rad;
    p[0] = m->p.flap1_neutral_ns;
    p[1] = m->p.flap1_gain_ns_per_rad;
    p[2] = m->p.flap1_min_ns;
    p[3] = m->p.flap1_max_ns;
    p[4] = m->p.flap2_neutral_ns;
    p[5] = m->p.flap2_gain_ns_per_rad;
    p[6] = m->p.flap2_min_ns;
    p[7] = m->p.flap2_max_ns;
    p[8] = m->p.flap3_neutral_ns;
    p[9] = m->p.flap3_gain_ns_per_rad;
    p[10] = m->p.flap3_min_ns;
    p[11] = m->p.flap3_max_ns;
    p[12] = m->p.flap4_neutral_ns;
    p[13] = m->p.flap4_gain_ns_per_rad;
    p[14] = m->p.flap4_min_ns;
    p[15] = m->p.flap4_max_ns;
    (void)x;
}

static void sewt_pwm_map_unpack(sewt_pwm_map_t *m, const casadi_real *x_next, const casadi_real *y, sewt_pwm_map_out_t *out)
{
    (void)m;
    (void)x_next;
    out->flap1_pulse_ns = y[0];
    out->flap2_pulse_ns = y[1];
    out->flap3_pulse_ns = y[2];
    out->flap4_pulse_ns = y[3];
}

void sewt_pwm_map_step(sewt_pwm_map_t *m, const sewt_pwm_map_in_t *in, sewt_pwm_map_out_t *out)
{
    sewt_pwm_map_pack(m, in, m->u_vec, m->x_vec, m->p_vec);
    m->arg[0] = m->x_vec;
    m->arg[1] = m->u_vec;
    m->arg[2] = m->p_vec;
    m->res[0] = m->x_next_vec;
    m->res[1] = m->y_vec;
    /* The generated function has no failure path (no solver, no allocation). */
    (void)sewt_pwm_map_f(m->arg, m->res, m->iw, m->w, 0);
    sewt_pwm_map_unpack(m, m->x_next_vec, m->y_vec, out);
}

void sewt_pwm_map_terminate(sewt_pwm_map_t *m)
{
    m->x = sewt_pwm_map_initial_state;
}
