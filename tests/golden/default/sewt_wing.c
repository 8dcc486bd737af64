/* generated from template block.c.j2 by sewt 0.1.0 — do not edit */
/* sewt_wing: glue between named structs and the CasADi step function sewt_wing_f. */
#include "sewt_wing.h"

const sewt_wing_state_t sewt_wing_initial_state = {
    0.0, /* wing_x0 */
    0.0, /* wing_x1 */
    0.0, /* wing_x2 */
    0.0, /* wing_x3 */
    0.0, /* wing_x4 */
    0.0, /* wing_x5 */
    0.0, /* wing_x6 */
    0.0, /* wing_x7 */
    0.0, /* wing_x8 */
    0.0, /* wing_x9 */
    0.0, /* wing_x10 */
    0.0, /* wing_x11 */
    0.0, /* wing_x12 */
    0.0, /* wing_x13 */
    0.0, /* wing_x14 */
    0.0, /* wing_x15 */
    0.0, /* wing_x16 */
    0.0, /* wing_x17 */
    0.0, /* wing_x18 */
    0.0, /* wing_x19 */
    0.0, /* wing_x20 */
    0.0, /* wing_x21 */
    0.0, /* fifo0_flap1_rad */
    0.0, /* fifo0_flap2_rad */
    0.0, /* fifo0_flap3_rad */
    0.0, /* fifo0_flap4_rad */
    0.0, /* fifo1_flap1_rad */
    0.0, /* fifo1_flap2_rad */
    0.0, /* fifo1_flap3_rad */
    0.0, /* fifo1_flap4_rad */
    0.0, /* fifo2_flap1_rad */
    0.0, /* fifo2_flap2_rad */
    0.0, /* fifo2_flap3_rad */
    0.0, /* fifo2_flap4_rad */
    0.0, /* fifo3_flap1_rad */
    0.0, /* fifo3_flap2_rad */
    0.0, /* fifo3_flap3_rad */
    0.0, /* fifo3_flap4_rad */
    0.0, /* fifo4_flap1_rad */
    0.0, /* fifo4_flap2_rad */
    0.0, /* fifo4_flap3_rad */
    0.0, /* fifo4_flap4_rad */
    0.0, /* fifo5_flap1_rad */
    0.0, /* fifo5_flap2_rad */
    0.0, /* fifo5_flap3_rad */
    0.0, /* fifo5_flap4_rad */
    760000.0, /* flap1_latched_ns */
    760000.0, /* flap2_latched_ns */
    760000.0, /* flap3_latched_ns */
    760000.0, /* flap4_latched_ns */
    0.0, /* next_edge_s */
};

const sewt_wing_params_t sewt_wing_default_params = {
    0.0,
};

int sewt_wing_initialize(sewt_wing_t *m)
{
    m->x = sewt_wing_initial_state;
    m->p = sewt_wing_default_params;
    /* The math file says which real type it was compiled with; a mismatch would be a
     * silently different build, so refuse it. */
    return sewt_wing_casadi_casadi_real_size() == (int)sizeof(sewt_real_t) ? 0 : -1;
}

/* Field-by-field copies: portable C99, no assumption about struct padding. */
static void sewt_wing_pack(const sewt_wing_t *m, const sewt_wing_in_t *in, casadi_real *u, casadi_real *x, casadi_real *p)
{
    u[0] = in->flap1_pulse_ns;
    u[1] = in->flap2_pulse_ns;
    u[2] = in->flap3_pulse_ns;
    u[3] = in->flap4_pulse_ns;
    u[4] = in->gust_m_s;
    u[5] = in->t_s;
    u[6] = in->bias_mx_nm;
    u[7] = in->bias_acc1_m_s2;
    u[8] = in->bias_acc2_m_s2;
    u[9] = in->bias_acc3_m_s2;
    u[10] = in->bias_acc4_m_s2;
    x[0] = m->x.wing_x0;
    x[1] = m->x.wing_x1;
    x[2] = m->x.wing_x2;
    x[3] = m->x.wing_x3;
    x[4] = m->x.wing_x4;
    x[5] = m->x.wing_x5;
    x[6] = m->x.wing_x6;
    x[7] = m->x.wing_x7;
    x[8] = m->x.wing_x8;
    x[9] = m->x.wing_x9;
    x[10] = m->x.wing_x10;
    x[11] = m->x.wing_x11;
    x[12] = m->x.wing_x12;
    x[13] = m->x.wing_x13;
    x[14] = m->x.wing_x14;
    x[15] = m->x.wing_x15;
    x[16] = m->x.wing_x16;
    x[17] = m->x.wing_x17;
    x[18] = m->x.wing_x18;
    x[19] = m->x.wing_x19;
    x[20] = m->x.wing_x20;
    x[21] = m->x.wing_x21;
    x[22] = m->x.fifo0_flap1_rad;
    x[23] = m->x.fifo0_flap2_rad;
    x[24] = m->x.fifo0_flap3_rad;
    x[25] = m->x.fifo0_flap4_rad;
    x[26] = m->x.fifo1_flap1_rad;
    x[27] = m->x.fifo1_flap2_rad;
    x[28] = m->x.fifo1_flap3_rad;
    x[29] = m->x.fifo1_flap4_rad;
    x[30] = m->x.fifo2_flap1_rad;
    x[31] = m->x.fifo2_flap2_rad;
    x[32] = m->x.fifo2_flap3_rad;
    x[33] = m->x.fifo2_flap4_rad;
    x[34] = m->x.fifo3_flap1_rad;
    x[35] = m->x.fifo3_flap2_rad;
    x[36] = m->x.fifo3_flap3_rad;
    x[37] = m->x.fifo3_flap4_rad;
    x[38] = m->x.fifo4_flap1_rad;
    x[39] = m->x.fifo4_flap2_rad;
    x[40] = m->x.fifo4_flap3_rad;
    x[41] = m->x.fifo4_flap4_rad;
    x[42] = m->x.fifo5_flap1_rad;
    x[43] = m->x.fifo5_flap2_rad;
    x[44] = m->x.fifo5_flap3_rad;
    x[45] = m->x.fifo5_flap4_rad;
    x[46] = m->x.flap1_latched_ns;
    x[47] = m->x.flap2_latched_ns;
    x[48] = m->x.flap3_latched_ns;
    x[49] = m->x.flap4_latched_ns;
    x[50] = m->x.next_edge_s;
    (void)p;
}

static void sewt_wing_unpack(sewt_wing_t *m, const casadi_real *x_next, const casadi_real *y, sewt_wing_out_t *out)
{
    m->x.wing_x0 = x_next[0];
    m->x.wing_x1 = x_next[1];
    m->x.wing_x2 = x_next[2];
    m->x.wing_x3 = x_next[3];
    m->x.wing_x4 = x_next[4];
    m->x.wing_x5 = x_next[5];
    m->x.wing_x6 = x_next[6];
    m->x.wing_x7 = x_next[7];
    m->x.wing_x8 = x_next[8];
    m->x.wing_x9 = x_next[9];
    m->x.wing_x10 = x_next[10];
    m->x.wing_x11 = x_next[11];
    m->x.wing_x12 = x_next[12];
    m->x.wing_x13 = x_next[13];
    m->x.wing_x14 = x_next[14];
    m->x.wing_x15 = x_next[15];
    m->x.wing_x16 = x_next[16];
    m->x.wing_x17 = x_next[17];
    m->x.wing_x18 = x_next[18];
    m->x.wing_x19 = x_next[19];
    m->x.wing_x20 = x_next[20];
    m->x.wing_x21 = x_next[21];
    m->x.fifo0_flap1_rad = x_next[22];
    m->x.fifo0_flap2_rad = x_next[23];
    m->x.fifo0_flap3_rad = x_next[24];
    m->x.fifo0_flap4_rad = x_next[25];
    m->x.fifo1_flap1_rad = x_next[26];
    m->x.fifo1_flap2_rad = x_next[27];
    m->x.fifo1_flap3_rad = x_next[28];
    m->x.fifo1_flap4_rad = x_next[29];
    m->x.fifo2_flap1_rad = x_next[30];
    m->x.fifo2_flap2_rad = x_next[31];
    m->x.fifo2_flap3_rad = x_next[32];
    m->x.fifo2_flap4_rad = x_next[33];
    m->x.fifo3_flap1_rad = x_next[34];
    m->x.fifo3_flap2_rad = x_next[35];
    m->x.fifo3_flap3_rad = x_next[36];
    m->x.fifo3_flap4_rad = x_next[37];
    m->x.fifo4_flap1_rad = x_next[38];
    m->x.fifo4_flap2_rad = x_next[39];
    m->x.fifo4_flap3_rad = x_next[40];
    m->x.fifo4_flap4_rad = x_next[41];
    m->x.fifo5_flap1_rad = x_next[42];
    m->x.fifo5_flap2_rad = x_next[43];
    m->x.fifo5_flap3_rad = x_next[44];
    m->x.fifo5_flap4_rad = x_next[45];
    m->x.flap1_latched_ns = x_next[46];
    m->x.flap2_latched_ns = x_next[47];
    m->x.flap3_latched_ns = x_next[48];
    m->x.flap4_latched_ns = x_next[49];
    m->x.next_edge_s = x_next[50];
    out->balance_mx_raw = y[0];
    out->acc1_raw = y[1];
    out->acc2_raw = y[2];
    out->acc3_raw = y[3];
    out->acc4_raw = y[4];
    out->mx_wt_nm = y[5];
    out->acc1_m_s2 = y[6];
    out->acc2_m_s2 = y[7];
    out->acc3_m_s2 = y[8];
    out->acc4_m_s2 = y[9];
    out->m_wr_x_nm = y[10];
    out->m_wr_y_nm = y[11];
    out->flap1_applied_rad = y[12];
    out->flap2_applied_rad = y[13];
    out->flap3_applied_rad = y[14];
    out->flap4_applied_rad = y[15];
}

void sewt_wing_step(sewt_wing_t *m, const sewt_wing_in_t *in, sewt_wing_out_t *out)
{
    sewt_wing_pack(m, in, m->u_vec, m->x_vec, m->p_vec);
    m->arg[0] = m->x_vec;
    m->arg[1] = m->u_vec;
    m->arg[2] = m->p_vec;
    m->res[0] = m->x_next_vec;
    m->res[1] = m->y_vec;
    /* The generated function has no failure path (no solver, no allocation). */
    (void)sewt_wing_f(m->arg, m->res, m->iw, m->w, 0);
    sewt_wing_unpack(m, m->x_next_vec, m->y_vec, out);
}

void sewt_wing_terminate(sewt_wing_t *m)
{
    m->x = sewt_wing_initial_state;
}
