/* generated from template block.c.j2 by sewt 0.1.0 — do not edit */
/* sewt_daq_map: glue between named structs and the CasADi step function sewt_daq_map_f. */
#include "sewt_daq_map.h"

const sewt_daq_map_state_t sewt_daq_map_initial_state = {
    0.0,
};

const sewt_daq_map_params_t sewt_daq_map_default_params = {
    0.0050000000000000001, /* balance_mx_scale */
    0.0, /* balance_mx_offset */
    0.0050000000000000001, /* acc1_scale */
    0.0, /* acc1_offset */
    0.0050000000000000001, /* acc2_scale */
    0.0, /* acc2_offset */
    0.0050000000000000001, /* acc3_scale */
    0.0, /* acc3_offset */
    0.0050000000000000001, /* acc4_scale */
    0.0, /* acc4_offset */
};

int sewt_daq_map_initialize(sewt_daq_map_t *m)
{
    m->x = sewt_daq_map_initial_state;
    m->p = sewt_daq_map_default_params;
    /* The math file says which real type it was compiled with; a mismatch would be a
     * silently different build, so refuse it. */
    return sewt_daq_map_casadi_casadi_real_size() == (int)sizeof(sewt_real_t) ? 0 : -1;
}

/* Field-by-field copies: portable C99, no assumption about struct padding. */
static void sewt_daq_map_pack(const sewt_daq_map_t *m, const sewt_daq_map_in_t *in, casadi_real *u, casadi_real *x, casadi_real *p)
{
    u[0] = in->balance_mx_raw;
    u[1] = in->acc1_raw;
    u[2] = in->acc2_raw;
    u[3] = in->acc3_raw;
    u[4] = in->acc4_raw;
    p[0] = m->p.balance_mx_scale;
    p[1] = m->p.balance_mx_offset;
    p[2] = m->p.acc1_scale;
    p[3] = m->p.acc1_offset;
    p[4] = m->p.acc2_scale;
    p[5] = m->p.acc2_offset;
    p[6] = m->p.acc3_scale;
    p[7] = m->p.acc3_offset;
    p[8] = m->p.acc4_scale;
    p[9] = m->p.acc4_offset;
    (void)x;
}

static void sewt_daq_map_unpack(sewt_daq_map_t *m, const casadi_real *x_next, const casadi_real *y, sewt_daq_map_out_t *out)
{
    (void)m;
    (void)x_next;
    out->mx_wt_nm = y[0];
    out->acc1_m_s2 = y[1];
    out->acc2_m_s2 = y[2];
    out->acc3_m_s2 = y[3];
    out->acc4_m_s2 = y[4];
}

void sewt_daq_map_step(sewt_daq_map_t *m, const sewt_daq_map_in_t *in, sewt_daq_map_out_t *out)
{
    sewt_daq_map_pack(m, in, m->u_vec, m->x_vec, m->p_vec);
    m->arg[0] = m->x_vec;
    m->arg[1] = m->u_vec;
    m->arg[2] = m->p_vec;
    m->res[0] = m->x_next_vec;
    m->res[1] = m->y_vec;
    /* The generated function has no failure path (no solver, no allocation). */
    (void)sewt_daq_map_f(m->arg, m->res, m->iw, m->w, 0);
    sewt_daq_map_unpack(m, m->x_next_vec, m->y_vec, out);
}

void sewt_daq_map_terminate(sewt_daq_map_t *m)
{
    m->x = sewt_daq_map_initial_state;
}
