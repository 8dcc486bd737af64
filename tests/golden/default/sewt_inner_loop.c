/* generated from template block.c.j2 by sewt 0.1.0 — do not edit */
/* sewt_inner_loop: glue between named structs and the CasADi step function sewt_inner_loop_f. */
#include "sewt_inner_loop.h"

const sewt_inner_loop_state_t sewt_inner_loop_initial_state = {
    0.0, /* k0 */
    0.0, /* k1 */
    0.0, /* k2 */
    0.0, /* k3 */
    0.0, /* k4 */
    0.0, /* k5 */
    0.0, /* k6 */
    0.0, /* k7 */
    0.0, /* k8 */
    0.0, /* k9 */
    0.0, /* k10 */
    0.0, /* k11 */
    0.0, /* k12 */
    0.0, /* flap1_prev_rad */
    0.0, /* flap2_prev_rad */
    0.0, /* flap3_prev_rad */
    0.0, /* flap4_prev_rad */
    0.0, /* ctrl_fade */
    0.0, /* gla_fade */
};

const sewt_inner_loop_params_t sewt_inner_loop_default_params = {
    0.26179938779914941, /* flap_limit_rad */
    8.7266462599716483, /* flap_rate_limit_rad_s */
    1.0, /* engage_fade_s */
    4.0, /* gla_fade_s */
    1.0, /* gla_fade_out_s */
};

int sewt_inner_loop_initialize(sewt_inner_loop_t *m)
{
    m->x = sewt_inner_loop_initial_state;
    m->p = sewt_inner_loop_default_params;
    /* The math file says which real type it was compiled with; a mismatch would be a
     * silently different build, so refuse it. */
    return sewt_inner_loop_casadi_casadi_real_size() == (int)sizeof(sewt_real_t) ? 0 : -1;
}

/* Field-by-field copies: portable C99, no assumption about struct padding. */
static void sewt_inner_loop_pack(const sewt_inner_loop_t *m, const sewt_inner_loop_in_t *in, casadi_real *u, casadi_real *x, casadi_real *p)
{
    u[0] = in->mx_cmd_wt_nm;
    u[1] = in->mx_wt_nm;
    u[2] = in->acc1_m_s2;
    u[3] = in->acc2_m_s2;
    u[4] = in->acc3_m_s2;
    u[5] = in->acc4_m_s2;
    u[6] = in->ctrl_enable;
    u[7] = in->gla_enable;
    x[0] = m->x.k0;
    x[1] = m->x.k1;
    x[2] = m->x.k2;
    x[3] = m->x.k3;
    x[4] = m->x.k4;
    x[5] = m->x.k5;
    x[6] = m->x.k6;
    x[7] = m->x.k7;
    x[8] = m->x.k8;
    x[9] = m->x.k9;
    x[10] = m->x.k10;
    x[11] = m->x.k11;
    x[12] = m->x.k12;
    x[13] = m->x.flap1_prev_rad;
    x[14] = m->x.flap2_prev_rad;
    x[15] = m->x.flap3_prev_rad;
    x[16] = m->x.flap4_prev_rad;
    x[17] = m->x.ctrl_fade;
    x[18] = m->x.gla_fade;
    p[0] = m->p.flap_limit_rad;
    p[1] = m->p.flap_rate_limit_rad_s;
    p[2] = m->p.engage_fade_s;
    p[3] = m->p.gla_fade_s;
    p[4] = m->p.gla_fade_out_s;
}

static void sewt_inner_loop_unpack(sewt_inner_loop_t *m, const casadi_real *x_next, const casadi_real *y, sewt_inner_loop_out_t *out)
{
    m->x.k0 = x_next[0];
    m->x.k1 = x_next[1];
    m->x.k2 = x_next[2];
    m->x.k3 = x_next[3];
    m->x.k4 = x_next[4];
    m->x.k5 = x_next[5];
    m->x.k6 = x_next[6];
    m->x.k7 = x_next[7];
    m->x.k8 = x_next[8];
    m->x.k9 = x_next[9];
    m->x.k10 = x_next[10];
    m->x.k11 = x_next[11];
    m->x.k12 = x_next[12];
    m->x.flap1_prev_rad = x_next[13];
    m->x.flap2_prev_rad = x_next[14];
    m->x.flap3_prev_rad = x_next[15];
    m->x.flap4_prev_rad = x_next[16];
    m->x.ctrl_fade = x_next[17];
    m->x.gla_fade = x_next[18];
    out->flap1_cmd_rad = y[0];
    out->flap2_cmd_rad = y[1];
    out->flap3_cmd_rad = y[2];
    out->flap4_cmd_rad = y[3];
}

void sewt_inner_loop_step(sewt_inner_loop_t *m, const sewt_inner_loop_in_t *in, sewt_inner_loop_out_t *out)
{
    sewt_inner_loop_pack(m, in, m->u_vec, m->x_vec, m->p_vec);
    m->arg[0] = m->x_vec;
    m->arg[1] = m->u_vec;
    m->arg[2] = m->p_vec;
    m->res[0] = m->x_next_vec;
    m->res[1] = m->y_vec;
    /* The generated function has no failure path (no solver, no allocation). */
    (void)sewt_inner_loop_f(m->arg, m->res, m->iw, m->w, 0);
    sewt_inner_loop_unpack(m, m->x_next_vec, m->y_vec, out);
}

void sewt_inner_loop_terminate(sewt_inner_loop_t *m)
{
    m->x = sewt_inner_loop_initial_state;
}
