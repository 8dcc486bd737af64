/* generated from template block.c.j2 by sewt 0.1.0 — do not edit */
/* sewt_model: glue between named structs and the CasADi step function sewt_model_f. */
#include "sewt_model.h"

const sewt_model_state_t sewt_model_initial_state = {
    0.0, /* roll_sim_phi_rad */
    0.0, /* roll_sim_p_rad_s */
    0.0, /* pilot_command_phi_cmd_int_rad */
    0.0, /* pilot_command_stick_fade */
    0.0, /* reference_model_phi_ref_rad */
    0.0, /* reference_model_phi_dot_ref_rad_s */
    0.0, /* error_controller_integrator_rad_s2 */
    0.0, /* error_controller_rate_error_prev_rad_s */
    0.0, /* error_controller_phi_id_rad */
    0.0, /* error_controller_p_id_rad_s */
    0.0, /* inner_loop_k0 */
    0.0, /* inner_loop_k1 */
    0.0, /* inner_loop_k2 */
    0.0, /* inner_loop_k3 */
    0.0, /* inner_loop_k4 */
    0.0, /* inner_loop_k5 */
    0.0, /* inner_loop_k6 */
    0.0, /* inner_loop_k7 */
    0.0, /* inner_loop_k8 */
    0.0, /* inner_loop_k9 */
    0.0, /* inner_loop_k10 */
    0.0, /* inner_loop_k11 */
    0.0, /* inner_loop_k12 */
    0.0, /* inner_loop_flap1_prev_rad */
    0.0, /* inner_loop_flap2_prev_rad */
    0.0, /* inner_loop_flap3_prev_rad */
    0.0, /* inner_loop_flap4_prev_rad */
    0.0, /* inner_loop_ctrl_fade */
    0.0, /* inner_loop_gla_fade */
};

const sewt_model_params_t sewt_model_default_params = {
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
    390625.0, /* moment_scale_wt_to_ac */
    2.0, /* n_wings */
    12000000.0, /* jxx_kgm2 */
    20000000.0, /* jzz_kgm2 */
    0.0, /* jzx_kgm2 */
    -1500000.0, /* roll_damping_nms_rad */
    0.0, /* m_other_nm */
    0.6108652381980153, /* rcah_limit_rad */
    1.0471975511965976, /* bank_limit_rad */
    0.26179938779914941, /* stick_rate_limit_rad_s */
    0.034906585039886591, /* blend_band_rad */
    3.0, /* stick_fade_s */
    2.0, /* omega0_rad_s */
    0.80000000000000004, /* zeta */
    0.52359877559829882, /* ref_accel_limit_rad_s2 */
    2.625, /* k_rate_1_s */
    2.296875, /* k_angle_1_s2 */
    0.669921875, /* k_int_1_s3 */
    2.0, /* integrator_limit_rad_s2 */
    40.0, /* ideal_omega_rad_s */
    0.69999999999999996, /* ideal_zeta */
    1.2287999999999999, /* jxx_wt_kgm2 */
    25.0, /* k_wt_ac */
    0.26179938779914941, /* flap_limit_rad */
    8.7266462599716483, /* flap_rate_limit_rad_s */
    1.0, /* engage_fade_s */
    4.0, /* gla_fade_s */
    1.0, /* gla_fade_out_s */
};

int sewt_model_initialize(sewt_model_t *m)
{
    m->x = sewt_model_initial_state;
    m->p = sewt_model_default_params;
    /* The math file says which real type it was compiled with; a mismatch would be a
     * silently different build, so refuse it. */
    return sewt_model_casadi_casadi_real_size() == (int)sizeof(sewt_real_t) ? 0 : -1;
}

/* Field-by-field copies: portable C99, no assumption about struct padding. */
static void sewt_model_pack(const sewt_model_t *m, const sewt_model_in_t *in, casadi_real *u, casadi_real *x, casadi_real *p)
{
    u[0] = in->stick_roll_rate_rad_s;
    u[1] = in->ctrl_enable;
    u[2] = in->gla_enable;
    u[3] = in->balance_mx_raw;
    u[4] = in->acc1_raw;
    u[5] = in->acc2_raw;
    u[6] = in->acc3_raw;
    u[7] = in->acc4_raw;
    x[0] = m->x.roll_sim_phi_rad;
    x[1] = m->x.roll_sim_p_rad_s;
    x[2] = m->x.pilot_command_phi_cmd_int_rad;
    x[3] = m->x.pilot_command_stick_fade;
    x[4] = m->x.reference_model_phi_ref_rad;
    x[5] = m->x.reference_model_phi_dot_ref_rad_s;
    x[6] = m->x.error_controller_integrator_rad_s2;
    x[7] = m->x.error_controller_rate_error_prev_rad_s;
    x[8] = m->x.error_controller_phi_id_rad;
    x[9] = m->x.error_controller_p_id_rad_s;
    x[10] = m->x.inner_loop_k0;
    x[11] = m->x.inner_loop_k1;
    x[12] = m->x.inner_loop_k2;
    x[13] = m->x.inner_loop_k3;
    x[14] = m->x.inner_loop_k4;
    x[15] = m->x.inner_loop_k5;
    x[16] = m->x.inner_loop_k6;
    x[17] = m->x.inner_loop_k7;
    x[18] = m->x.inner_loop_k8;
    x[19] = m->x.inner_loop_k9;
    x[20] = m->x.inner_loop_k10;
    x[21] = m->x.inner_loop_k11;
    x[22] = m->x.inner_loop_k12;
    x[23] = m->x.inner_loop_flap1_prev_rad;
    x[24] = m->x.inner_loop_flap2_prev_rad;
    x[25] = m->x.inner_loop_flap3_prev_rad;
    x[26] = m->x.inner_loop_flap4_prev_rad;
    x[27] = m->x.inner_loop_ctrl_fade;
    x[28] = m->x.inner_loop_gla_fade;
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
    p[10] = m->p.moment_scale_wt_to_ac;
    p[11] = m->p.n_wings;
    p[12] = m->p.jxx_kgm2;
    p[13] = m->p.jzz_kgm2;
    p[14] = m->p.jzx_kgm2;
    p[15] = m->p.roll_damping_nms_rad;
    p[16] = m->p.m_other_nm;
    p[17] = m->p.rcah_limit_rad;
    p[18] = m->p.bank_limit_rad;
    p[19] = m->p.stick_rate_limit_rad_s;
    p[20] = m->p.blend_band_rad;
    p[21] = m->p.stick_fade_s;
    p[22] = m->p.omega0_rad_s;
    p[23] = m->p.zeta;
    p[24] = m->p.ref_accel_limit_rad_s2;
    p[25] = m->p.k_rate_1_s;
    p[26] = m->p.k_angle_1_s2;
    p[27] = m->p.k_int_1_s3;
    p[28] = m->p.integrator_limit_rad_s2;
    p[29] = m->p.ideal_omega_rad_s;
    p[30] = m->p.ideal_zeta;
    p[31] = m->p.jxx_wt_kgm2;
    p[32] = m->p.k_wt_ac;
    p[33] = m->p.flap_limit_rad;
    p[34] = m->p.flap_rate_limit_rad_s;
    p[35] = m->p.engage_fade_s;
    p[36] = m->p.gla_fade_s;
    p[37] = m->p.gla_fade_out_s;
}

static void sewt_model_unpack(sewt_model_t *m, const casadi_real *x_next, const casadi_real *y, sewt_model_out_t *out)
{
    m->x.roll_sim_phi_rad = x_next[0];
    m->x.roll_sim_p_rad_s = x_next[1];
    m->x.pilot_command_phi_cmd_int_rad = x_next[2];
    m->x.pilot_command_stick_fade = x_next[3];
    m->x.reference_model_phi_ref_rad = x_next[4];
    m->x.reference_model_phi_dot_ref_rad_s = x_next[5];
    m->x.error_controller_integrator_rad_s2 = x_next[6];
    m->x.error_controller_rate_error_prev_rad_s = x_next[7];
    m->x.error_controller_phi_id_rad = x_next[8];
    m->x.error_controller_p_id_rad_s = x_next[9];
    m->x.inner_loop_k0 = x_next[10];
    m->x.inner_loop_k1 = x_next[11];
    m->x.inner_loop_k2 = x_next[12];
    m->x.inner_loop_k3 = x_next[13];
    m->x.inner_loop_k4 = x_next[14];
    m->x.inner_loop_k5 = x_next[15];
    m->x.inner_loop_k6 = x_next[16];
    m->x.inner_loop_k7 = x_next[17];
    m->x.inner_loop_k8 = x_next[18];
    m->x.inner_loop_k9 = x_next[19];
    m->x.inner_loop_k10 = x_next[20];
    m->x.inner_loop_k11 = x_next[21];
    m->x.inner_loop_k12 = x_next[22];
    m->x.inner_loop_flap1_prev_rad = x_next[23];
    m->x.inner_loop_flap2_prev_rad = x_next[24];
    m->x.inner_loop_flap3_prev_rad = x_next[25];
    m->x.inner_loop_flap4_prev_rad = x_next[26];
    m->x.inner_loop_ctrl_fade = x_next[27];
    m->x.inner_loop_gla_fade = x_next[28];
    out->flap1_cmd_rad = y[0];
    out->flap2_cmd_rad = y[1];
    out->flap3_cmd_rad = y[2];
    out->flap4_cmd_rad = y[3];
    out->phi_cmd_rad = y[4];
    out->phi_dot_cmd_rad_s = y[5];
    out->attitude_weight = y[6];
    out->phi_ref_rad = y[7];
    out->phi_dot_ref_rad_s = y[8];
    out->phi_ddot_ref_rad_s2 = y[9];
    out->pdot_cmd_ac_rad_s2 = y[10];
    out->mx_cmd_wt_nm = y[11];
    out->mx_wt_nm = y[12];
    out->mx_ac_nm = y[13];
    out->acc1_m_s2 = y[14];
    out->acc2_m_s2 = y[15];
    out->acc3_m_s2 = y[16];
    out->acc4_m_s2 = y[17];
    out->phi_rad = y[18];
    out->p_rad_s = y[19];
    out->pdot_rad_s2 = y[20];
    out->correction_rad_s2 = y[21];
}

void sewt_model_step(sewt_model_t *m, const sewt_model_in_t *in, sewt_model_out_t *out)
{
    sewt_model_pack(m, in, m->u_vec, m->x_vec, m->p_vec);
    m->arg[0] = m->x_vec;
    m->arg[1] = m->u_vec;
    m->arg[2] = m->p_vec;
    m->res[0] = m->x_next_vec;
    m->res[1] = m->y_vec;
    /* The generated function has no failure path (no solver, no allocation). */
    (void)sewt_model_f(m->arg, m->res, m->iw, m->w, 0);
    sewt_model_unpack(m, m->x_next_vec, m->y_vec, out);
}

void sewt_model_terminate(sewt_model_t *m)
{
    m->x = sewt_model_initial_state;
}
