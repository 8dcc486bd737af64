/* generated from template block.c.j2 by sewt 0.1.0 — do not edit */
/* sewt_control_interface: glue between named structs and the CasADi step function sewt_control_interface_f. */
#include "sewt_control_interface.h"

const sewt_control_interface_state_t sewt_control_interface_initial_state = {
    0.0,
};

const sewt_control_interface_params_t sewt_control_interface_default_params = {
    1.2287999999999999, /* jxx_wt_kgm2 */
    25.0, /* k_wt_ac */
};

int sewt_control_interface_initialize(sewt_control_interface_t *m)
{
    m->x = sewt_control_interface_initial_state;
    m->p = sewt_control_interface_default_params;
    /* The math file says which real type it was compiled with; a mismatch would be a
     * silently different build, so refuse it. */
    return sewt_control_interface_casadi_casadi_real_size() == (int)sizeof(sewt_real_t) ? 0 : -1;
}

/* Field-by-field copies: portable C99, no assumption about struct padding. */
static void sewt_control_interface_pack(const sewt_control_interface_t *m, const sewt_control_interface_in_t *in, casadi_real *u, casadi_real *x, casadi_real *p)
{
    u[0] = in->pdot_cmd_ac_rad_s2;
    p[0] = m->p.jxx_wt_kgm2;
    p[1] = m->p.k_wt_ac;
    (void)x;
}

static void sewt_control_interface_unpack(sewt_control_interface_t *m, const casadi_real *x_next, const casadi_real *y, sewt_control_interface_out_t *out)
{
    (void)m;
    (void)x_next;
    out->mx_cmd_wt_nm = y[0];
}

void sewt_control_interface_step(sewt_control_interface_t *m, const sewt_control_interface_in_t *in, sewt_control_interface_out_t *out)
{
    sewt_control_interface_pack(m, in, m->u_vec, m->x_vec, m->p_vec);
    m->arg[0] = m->x_vec;
    m->arg[1] = m->u_vec;
    m->arg[2] = m->p_vec;
    m->res[0] = m->x_next_vec;
    m->res[1] = m->y_vec;
    /* The generated function has no failure path (no solver, no allocation). */
    (void)sewt_control_interface_f(m->arg, m->res, m->iw, m->w, 0);
    sewt_control_interface_unpack(m, m->x_next_vec, m->y_vec, out);
}

void sewt_control_interface_terminate(sewt_control_interface_t *m)
{
    m->x = sewt_control_interface_initial_state;
}
