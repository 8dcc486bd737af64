/* generated from template block.c.j2 by sewt 0.1.0 — do not edit */
/* sewt_sim_interface: glue between named structs and the CasADi step function sewt_sim_interface_f. */
#include "sewt_sim_interface.h"

const sewt_sim_interface_state_t sewt_sim_interface_initial_state = {
    0.0,
};

const sewt_sim_interface_params_t sewt_sim_interface_default_params = {
    390625.0, /* moment_scale_wt_to_ac */
    2.0, /* n_wings */
};

int sewt_sim_interface_initialize(sewt_sim_interface_t *m)
{
    m->x = sewt_sim_interface_initial_state;
    m->p = sewt_sim_interface_default_params;
    /* The math file says which real type it was compiled with; a mismatch would be a
     * silently different build, so refuse it. */
    return sewt_sim_interface_casadi_casadi_real_size() == (int)sizeof(sewt_real_t) ? 0 : -1;
}

/* Field-by-field copies: portable C99, no assumption about struct padding. */
static void sewt_sim_interface_pack(const sewt_sim_interface_t *m, const sewt_sim_interface_in_t *in, casadi_real *u, casadi_real *x, casadi_real *p)
{
    u[0] = in->mx_wt_nm;
    p[0] = m->p.moment_scale_wt_to_ac;
    p[1] = m->p.n_wings;
    (void)x;
}

static void sewt_sim_interface_unpack(sewt_sim_interface_t *m, const casadi_real *x_next, const casadi_real *y, sewt_sim_interface_out_t *out)
{
    (void)m;
    (void)x_next;
    out->mx_ac_nm = y[0];
}

void sewt_sim_interface_step(sewt_sim_interface_t *m, const sewt_sim_interface_in_t *in, sewt_sim_interface_out_t *out)
{
    sewt_sim_interface_pack(m, in, m->u_vec, m->x_vec, m->p_vec);
    m->arg[0] = m->x_vec;
    m->arg[1] = m->u_vec;
    m->arg[2] = m->p_vec;
    m->res[0] = m->x_next_vec;
    m->res[1] = m->y_vec;
    /* The generated function has no failure path (no solver, no allocation). */
    (void)sewt_sim_interface_f(m->arg, m->res, m->iw, m->w, 0);
    sewt_sim_interface_unpack(m, m->x_next_vec, m->y_vec, out);
}

void sewt_sim_interface_terminate(sewt_sim_interface_t *m)
{
    m->x = sewt_sim_interface_initial_state;
}
