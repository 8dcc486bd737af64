/* generated from template verify.c.j2 by sewt 0.1.0 — do not edit */
/*
 * Host-side access for verification and simulation: flat-vector runs and state/parameter
 * access for every block. Built into the shared library only, never into the target.
 */
#include "sewt_verify.h"

/* ---- sewt_model ---- */
size_t sewt_model_sizeof(void) { return sizeof(sewt_model_t); }

void sewt_model_get_state(const sewt_model_t *m, double *x)
{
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
}

void sewt_model_set_state(sewt_model_t *m, const double *x)
{
    m->x.roll_sim_phi_rad = x[0];
    m->x.roll_sim_p_rad_s = x[1];
    m->x.pilot_command_phi_cmd_int_rad = x[2];
    m->x.pilot_command_stick_fade = x[3];
    m->x.reference_model_phi_ref_rad = x[4];
    m->x.reference_model_phi_dot_ref_rad_s = x[5];
    m->x.error_controller_integrator_rad_s2 = x[6];
    m->x.error_controller_rate_error_prev_rad_s = x[7];
    m->x.error_controller_phi_id_rad = x[8];
    m->x.error_controller_p_id_rad_s = x[9];
    m->x.inner_loop_k0 = x[10];
    m->x.inner_loop_k1 = x[11];
    m->x.inner_loop_k2 = x[12];
    m->x.inner_loop_k3 = x[13];
    m->x.inner_loop_k4 = x[14];
    m->x.inner_loop_k5 = x[15];
    m->x.inner_loop_k6 = x[16];
    m->x.inner_loop_k7 = x[17];
    m->x.inner_loop_k8 = x[18];
    m->x.inner_loop_k9 = x[19];
    m->x.inner_loop_k10 = x[20];
    m->x.inner_loop_k11 = x[21];
    m->x.inner_loop_k12 = x[22];
    m->x.inner_loop_flap1_prev_rad = x[23];
    m->x.inner_loop_flap2_prev_rad = x[24];
    m->x.inner_loop_flap3_prev_rad = x[25];
    m->x.inner_loop_flap4_prev_rad = x[26];
    m->x.inner_loop_ctrl_fade = x[27];
    m->x.inner_loop_gla_fade = x[28];
}

void sewt_model_get_params(const sewt_model_t *m, double *p)
{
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

void sewt_model_set_params(sewt_model_t *m, const double *p)
{
    m->p.balance_mx_scale = p[0];
    m->p.balance_mx_offset = p[1];
    m->p.acc1_scale = p[2];
    m->p.acc1_offset = p[3];
    m->p.acc2_scale = p[4];
    m->p.acc2_offset = p[5];
    m->p.acc3_scale = p[6];
    m->p.acc3_offset = p[7];
    m->p.acc4_scale = p[8];
    m->p.acc4_offset = p[9];
    m->p.moment_scale_wt_to_ac = p[10];
    m->p.n_wings = p[11];
    m->p.jxx_kgm2 = p[12];
    m->p.jzz_kgm2 = p[13];
    m->p.jzx_kgm2 = p[14];
    m->p.roll_damping_nms_rad = p[15];
    m->p.m_other_nm = p[16];
    m->p.rcah_limit_rad = p[17];
    m->p.bank_limit_rad = p[18];
    m->p.stick_rate_limit_rad_s = p[19];
    m->p.blend_band_rad = p[20];
    m->p.stick_fade_s = p[21];
    m->p.omega0_rad_s = p[22];
    m->p.zeta = p[23];
    m->p.ref_accel_limit_rad_s2 = p[24];
    m->p.k_rate_1_s = p[25];
    m->p.k_angle_1_s2 = p[26];
    m->p.k_int_1_s3 = p[27];
    m->p.integrator_limit_rad_s2 = p[28];
    m->p.ideal_omega_rad_s = p[29];
    m->p.ideal_zeta = p[30];
    m->p.jxx_wt_kgm2 = p[31];
    m->p.k_wt_ac = p[32];
    m->p.flap_limit_rad = p[33];
    m->p.flap_rate_limit_rad_s = p[34];
    m->p.engage_fade_s = p[35];
    m->p.gla_fade_s = p[36];
    m->p.gla_fade_out_s = p[37];
}

/* n_steps steps; u is n_steps x N_IN, y is n_steps x N_OUT and x is n_steps x N_STATE
 * (the state after each step), all row-major. */
void sewt_model_run(sewt_model_t *m, long n_steps, const double *u, double *y, double *x)
{
    sewt_model_in_t in;
    sewt_model_out_t out;
    long k;
    for (k = 0; k < n_steps; ++k) {
        const double *uk = u + k * 8;
        in.stick_roll_rate_rad_s = uk[0];
        in.ctrl_enable = uk[1];
        in.gla_enable = uk[2];
        in.balance_mx_raw = uk[3];
        in.acc1_raw = uk[4];
        in.acc2_raw = uk[5];
        in.acc3_raw = uk[6];
        in.acc4_raw = uk[7];
        sewt_model_step(m, &in, &out);
        y[k * 22 + 0] = out.flap1_cmd_rad;
        y[k * 22 + 1] = out.flap2_cmd_rad;
        y[k * 22 + 2] = out.flap3_cmd_rad;
        y[k * 22 + 3] = out.flap4_cmd_rad;
        y[k * 22 + 4] = out.phi_cmd_rad;
        y[k * 22 + 5] = out.phi_dot_cmd_rad_s;
        y[k * 22 + 6] = out.attitude_weight;
        y[k * 22 + 7] = out.phi_ref_rad;
        y[k * 22 + 8] = out.phi_dot_ref_rad_s;
        y[k * 22 + 9] = out.phi_ddot_ref_rad_s2;
        y[k * 22 + 10] = out.pdot_cmd_ac_rad_s2;
        y[k * 22 + 11] = out.mx_cmd_wt_nm;
        y[k * 22 + 12] = out.mx_wt_nm;
        y[k * 22 + 13] = out.mx_ac_nm;
        y[k * 22 + 14] = out.acc1_m_s2;
        y[k * 22 + 15] = out.acc2_m_s2;
        y[k * 22 + 16] = out.acc3_m_s2;
        y[k * 22 + 17] = out.acc4_m_s2;
        y[k * 22 + 18] = out.phi_rad;
        y[k * 22 + 19] = out.p_rad_s;
        y[k * 22 + 20] = out.pdot_rad_s2;
        y[k * 22 + 21] = out.correction_rad_s2;
        sewt_model_get_state(m, x + k * 29);
    }
}

/* ---- sewt_daq_map ---- */
size_t sewt_daq_map_sizeof(void) { return sizeof(sewt_daq_map_t); }

void sewt_daq_map_get_state(const sewt_daq_map_t *m, double *x)
{
    (void)m;
    (void)x;
}

void sewt_daq_map_set_state(sewt_daq_map_t *m, const double *x)
{
    (void)m;
    (void)x;
}

void sewt_daq_map_get_params(const sewt_daq_map_t *m, double *p)
{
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
}

void sewt_daq_map_set_params(sewt_daq_map_t *m, const double *p)
{
    m->p.balance_mx_scale = p[0];
    m->p.balance_mx_offset = p[1];
    m->p.acc1_scale = p[2];
    m->p.acc1_offset = p[3];
    m->p.acc2_scale = p[4];
    m->p.acc2_offset = p[5];
    m->p.acc3_scale = p[6];
    m->p.acc3_offset = p[7];
    m->p.acc4_scale = p[8];
    m->p.acc4_offset = p[9];
}

/* n_steps steps; u is n_steps x N_IN, y is n_steps x N_OUT and x is n_steps x N_STATE
 * (the state after each step), all row-major. */
void sewt_daq_map_run(sewt_daq_map_t *m, long n_steps, const double *u, double *y, double *x)
{
    sewt_daq_map_in_t in;
    sewt_daq_map_out_t out;
    long k;
    for (k = 0; k < n_steps; ++k) {
        const double *uk = u + k * 5;
        in.balance_mx_raw = uk[0];
        in.acc1_raw = uk[1];
        in.acc2_raw = uk[2];
        in.acc3_raw = uk[3];
        in.acc4_raw = uk[4];
        sewt_daq_map_step(m, &in, &out);
        y[k * 5 + 0] = out.mx_wt_nm;
        y[k * 5 + 1] = out.acc1_m_s2;
        y[k * 5 + 2] = out.acc2_m_s2;
        y[k * 5 + 3] = out.acc3_m_s2;
        y[k * 5 + 4] = out.acc4_m_s2;
        sewt_daq_map_get_state(m, x + k * 1);
    }
}

/* ---- sewt_sim_interface ---- */
size_t sewt_sim_interface_sizeof(void) { return sizeof(sewt_sim_interface_t); }

void sewt_sim_interface_get_state(const sewt_sim_interface_t *m, double *x)
{
    (void)m;
    (void)x;
}

void sewt_sim_interface_set_state(sewt_sim_interface_t *m, const double *x)
{
    (void)m;
    (void)x;
}

void sewt_sim_interface_get_params(const sewt_sim_interface_t *m, double *p)
{
    p[0] = m->p.moment_scale_wt_to_ac;
    p[1] = m->p.n_wings;
}

void sewt_sim_interface_set_params(sewt_sim_interface_t *m, const double *p)
{
    m->p.moment_scale_wt_to_ac = p[0];
    m->p.n_wings = p[1];
}

/* n_steps steps; u is n_steps x N_IN, y is n_steps x N_OUT and x is n_steps x N_STATE
 * (the state after each step), all row-major. */
void sewt_sim_interface_run(sewt_sim_interface_t *m, long n_steps, const double *u, double *y, double *x)
{
    sewt_sim_interface_in_t in;
    sewt_sim_interface_out_t out;
    long k;
    for (k = 0; k < n_steps; ++k) {
        const double *uk = u + k * 1;
        in.mx_wt_nm = uk[0];
        sewt_sim_interface_step(m, &in, &out);
        y[k * 1 + 0] = out.mx_ac_nm;
        sewt_sim_interface_get_state(m, x + k * 1);
    }
}

/* ---- sewt_roll_sim ---- */
size_t sewt_roll_sim_sizeof(void) { return sizeof(sewt_roll_sim_t); }

void sewt_roll_sim_get_state(const sewt_roll_sim_t *m, double *x)
{
    x[0] = m->x.phi_rad;
    x[1] = m->x.p_rad_s;
}

void sewt_roll_sim_set_state(sewt_roll_sim_t *m, const double *x)
{
    m->x.phi_rad = x[0];
    m->x.p_rad_s = x[1];
}

void sewt_roll_sim_get_params(const sewt_roll_sim_t *m, double *p)
{
    p[0] = m->p.jxx_kgm2;
    p[1] = m->p.jzz_kgm2;
    p[2] = m->p.jzx_kgm2;
    p[3] = m->p.roll_damping_nms_rad;
    p[4] = m->p.m_other_nm;
}

void sewt_roll_sim_set_params(sewt_roll_sim_t *m, const double *p)
{
    m->p.jxx_kgm2 = p[0];
    m->p.jzz_kgm2 = p[1];
    m->p.jzx_kgm2 = p[2];
    m->p.roll_damping_nms_rad = p[3];
    m->p.m_other_nm = p[4];
}

/* n_steps steps; u is n_steps x N_IN, y is n_steps x N_OUT and x is n_steps x N_STATE
 * (the state after each step), all row-major. */
void sewt_roll_sim_run(sewt_roll_sim_t *m, long n_steps, const double *u, double *y, double *x)
{
    sewt_roll_sim_in_t in;
    sewt_roll_sim_out_t out;
    long k;
    for (k = 0; k < n_steps; ++k) {
        const double *uk = u + k * 3;
        in.mx_ac_nm = uk[0];
        in.mz_ac_nm = uk[1];
        in.ctrl_enable = uk[2];
        sewt_roll_sim_step(m, &in, &out);
        y[k * 3 + 0] = out.phi_rad;
        y[k * 3 + 1] = out.p_rad_s;
        y[k * 3 + 2] = out.pdot_rad_s2;
        sewt_roll_sim_get_state(m, x + k * 2);
    }
}

/* ---- sewt_pilot_command ---- */
size_t sewt_pilot_command_sizeof(void) { return sizeof(sewt_pilot_command_t); }

void sewt_pilot_command_get_state(const sewt_pilot_command_t *m, double *x)
{
    x[0] = m->x.phi_cmd_int_rad;
    x[1] = m->x.stick_fade;
}

void sewt_pilot_command_set_state(sewt_pilot_command_t *m, const double *x)
{
    m->x.phi_cmd_int_rad = x[0];
    m->x.stick_fade = x[1];
}

void sewt_pilot_command_get_params(const sewt_pilot_command_t *m, double *p)
{
    p[0] = m->p.rcah_limit_rad;
    p[1] = m->p.bank_limit_rad;
    p[2] = m->p.stick_rate_limit_rad_s;
    p[3] = m->p.blend_band_rad;
    p[4] = m->p.stick_fade_s;
}

void sewt_pilot_command_set_params(sewt_pilot_command_t *m, const double *p)
{
    m->p.rcah_limit_rad = p[0];
    m->p.bank_limit_rad = p[1];
    m->p.stick_rate_limit_rad_s = p[2];
    m->p.blend_band_rad = p[3];
    m->p.stick_fade_s = p[4];
}

/* n_steps steps; u is n_steps x N_IN, y is n_steps x N_OUT and x is n_steps x N_STATE
 * (the state after each step), all row-major. */
void sewt_pilot_command_run(sewt_pilot_command_t *m, long n_steps, const double *u, double *y, double *x)
{
    sewt_pilot_command_in_t in;
    sewt_pilot_command_out_t out;
    long k;
    for (k = 0; k < n_steps; ++k) {
        const double *uk = u + k * 3;
        in.stick_roll_rate_rad_s = uk[0];
        in.phi_rad = uk[1];
        in.ctrl_enable = uk[2];
        sewt_pilot_command_step(m, &in, &out);
        y[k * 3 + 0] = out.phi_cmd_rad;
        y[k * 3 + 1] = out.phi_dot_cmd_rad_s;
        y[k * 3 + 2] = out.attitude_weight;
        sewt_pilot_command_get_state(m, x + k * 2);
    }
}

/* ---- sewt_reference_model ---- */
size_t sewt_reference_model_sizeof(void) { return sizeof(sewt_reference_model_t); }

void sewt_reference_model_get_state(const sewt_reference_model_t *m, double *x)
{
    x[0] = m->x.phi_ref_rad;
    x[1] = m->x.phi_dot_ref_rad_s;
}

void sewt_reference_model_set_state(sewt_reference_model_t *m, const double *x)
{
    m->x.phi_ref_rad = x[0];
    m->x.phi_dot_ref_rad_s = x[1];
}

void sewt_reference_model_get_params(const sewt_reference_model_t *m, double *p)
{
    p[0] = m->p.omega0_rad_s;
    p[1] = m->p.zeta;
    p[2] = m->p.stick_rate_limit_rad_s;
    p[3] = m->p.ref_accel_limit_rad_s2;
}

void sewt_reference_model_set_params(sewt_reference_model_t *m, const double *p)
{
    m->p.omega0_rad_s = p[0];
    m->p.zeta = p[1];
    m->p.stick_rate_limit_rad_s = p[2];
    m->p.ref_accel_limit_rad_s2 = p[3];
}

/* n_steps steps; u is n_steps x N_IN, y is n_steps x N_OUT and x is n_steps x N_STATE
 * (the state after each step), all row-major. */
void sewt_reference_model_run(sewt_reference_model_t *m, long n_steps, const double *u, double *y, double *x)
{
    sewt_reference_model_in_t in;
    sewt_reference_model_out_t out;
    long k;
    for (k = 0; k < n_steps; ++k) {
        const double *uk = u + k * 5;
        in.phi_cmd_rad = uk[0];
        in.phi_dot_cmd_rad_s = uk[1];
        in.phi_rad = uk[2];
        in.p_rad_s = uk[3];
        in.ctrl_enable = uk[4];
        sewt_reference_model_step(m, &in, &out);
        y[k * 3 + 0] = out.phi_ref_rad;
        y[k * 3 + 1] = out.phi_dot_ref_rad_s;
        y[k * 3 + 2] = out.phi_ddot_ref_rad_s2;
        sewt_reference_model_get_state(m, x + k * 2);
    }
}

/* ---- sewt_error_controller ---- */
size_t sewt_error_controller_sizeof(void) { return sizeof(sewt_error_controller_t); }

void sewt_error_controller_get_state(const sewt_error_controller_t *m, double *x)
{
    x[0] = m->x.integrator_rad_s2;
    x[1] = m->x.rate_error_prev_rad_s;
    x[2] = m->x.phi_id_rad;
    x[3] = m->x.p_id_rad_s;
}

void sewt_error_controller_set_state(sewt_error_controller_t *m, const double *x)
{
    m->x.integrator_rad_s2 = x[0];
    m->x.rate_error_prev_rad_s = x[1];
    m->x.phi_id_rad = x[2];
    m->x.p_id_rad_s = x[3];
}

void sewt_error_controller_get_params(const sewt_error_controller_t *m, double *p)
{
    p[0] = m->p.k_rate_1_s;
    p[1] = m->p.k_angle_1_s2;
    p[2] = m->p.k_int_1_s3;
    p[3] = m->p.integrator_limit_rad_s2;
    p[4] = m->p.ideal_omega_rad_s;
    p[5] = m->p.ideal_zeta;
}

void sewt_error_controller_set_params(sewt_error_controller_t *m, const double *p)
{
    m->p.k_rate_1_s = p[0];
    m->p.k_angle_1_s2 = p[1];
    m->p.k_int_1_s3 = p[2];
    m->p.integrator_limit_rad_s2 = p[3];
    m->p.ideal_omega_rad_s = p[4];
    m->p.ideal_zeta = p[5];
}

/* n_steps steps; u is n_steps x N_IN, y is n_steps x N_OUT and x is n_steps x N_STATE
 * (the state after each step), all row-major. */
void sewt_error_controller_run(sewt_error_controller_t *m, long n_steps, const double *u, double *y, double *x)
{
    sewt_error_controller_in_t in;
    sewt_error_controller_out_t out;
    long k;
    for (k = 0; k < n_steps; ++k) {
        const double *uk = u + k * 6;
        in.phi_ref_rad = uk[0];
        in.phi_dot_ref_rad_s = uk[1];
        in.phi_ddot_ref_rad_s2 = uk[2];
        in.phi_rad = uk[3];
        in.p_rad_s = uk[4];
        in.ctrl_enable = uk[5];
        sewt_error_controller_step(m, &in, &out);
        y[k * 2 + 0] = out.pdot_cmd_ac_rad_s2;
        y[k * 2 + 1] = out.correction_rad_s2;
        sewt_error_controller_get_state(m, x + k * 4);
    }
}

/* ---- sewt_control_interface ---- */
size_t sewt_control_interface_sizeof(void) { return sizeof(sewt_control_interface_t); }

void sewt_control_interface_get_state(const sewt_control_interface_t *m, double *x)
{
    (void)m;
    (void)x;
}

void sewt_control_interface_set_state(sewt_control_interface_t *m, const double *x)
{
    (void)m;
    (void)x;
}

void sewt_control_interface_get_params(const sewt_control_interface_t *m, double *p)
{
    p[0] = m->p.jxx_wt_kgm2;
    p[1] = m->p.k_wt_ac;
}

void sewt_control_interface_set_params(sewt_control_interface_t *m, const double *p)
{
    m->p.jxx_wt_kgm2 = p[0];
    m->p.k_wt_ac = p[1];
}

/* n_steps steps; u is n_steps x N_IN, y is n_steps x N_OUT and x is n_steps x N_STATE
 * (the state after each step), all row-major. */
void sewt_control_interface_run(sewt_control_interface_t *m, long n_steps, const double *u, double *y, double *x)
{
    sewt_control_interface_in_t in;
    sewt_control_interface_out_t out;
    long k;
    for (k = 0; k < n_steps; ++k) {
        const double *uk = u + k * 1;
        in.pdot_cmd_ac_rad_s2 = uk[0];
        sewt_control_interface_step(m, &in, &out);
        y[k * 1 + 0] = out.mx_cmd_wt_nm;
        sewt_control_interface_get_state(m, x + k * 1);
    }
}

/* ---- sewt_inner_loop ---- */
size_t sewt_inner_loop_sizeof(void) { return sizeof(sewt_inner_loop_t); }

void sewt_inner_loop_get_state(const sewt_inner_loop_t *m, double *x)
{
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
}

void sewt_inner_loop_set_state(sewt_inner_loop_t *m, const double *x)
{
    m->x.k0 = x[0];
    m->x.k1 = x[1];
    m->x.k2 = x[2];
    m->x.k3 = x[3];
    m->x.k4 = x[4];
    m->x.k5 = x[5];
    m->x.k6 = x[6];
    m->x.k7 = x[7];
    m->x.k8 = x[8];
    m->x.k9 = x[9];
    m->x.k10 = x[10];
    m->x.k11 = x[11];
    m->x.k12 = x[12];
    m->x.flap1_prev_rad = x[13];
    m->x.flap2_prev_rad = x[14];
    m->x.flap3_prev_rad = x[15];
    m->x.flap4_prev_rad = x[16];
    m->x.ctrl_fade = x[17];
    m->x.gla_fade = x[18];
}

void sewt_inner_loop_get_params(const sewt_inner_loop_t *m, double *p)
{
    p[0] = m->p.flap_limit_rad;
    p[1] = m->p.flap_rate_limit_rad_s;
    p[2] = m->p.engage_fade_s;
    p[3] = m->p.gla_fade_s;
    p[4] = m->p.gla_fade_out_s;
}

void sewt_inner_loop_set_params(sewt_inner_loop_t *m, const double *p)
{
    m->p.flap_limit_rad = p[0];
    m->p.flap_rate_limit_rad_s = p[1];
    m->p.engage_fade_s = p[2];
    m->p.gla_fade_s = p[3];
    m->p.gla_fade_out_s = p[4];
}

/* n_steps steps; u is n_steps x N_IN, y is n_steps x N_OUT and x is n_steps x N_STATE
 * (the state after each step), all row-major. */
void sewt_inner_loop_run(sewt_inner_loop_t *m, long n_steps, const double *u, double *y, double *x)
{
    sewt_inner_loop_in_t in;
    sewt_inner_loop_out_t out;
    long k;
    for (k = 0; k < n_steps; ++k) {
        const double *uk = u + k * 8;
        in.mx_cmd_wt_nm = uk[0];
        in.mx_wt_nm = uk[1];
        in.acc1_m_s2 = uk[2];
        in.acc2_m_s2 = uk[3];
        in.acc3_m_s2 = uk[4];
        in.acc4_m_s2 = uk[5];
        in.ctrl_enable = uk[6];
        in.gla_enable = uk[7];
        sewt_inner_loop_step(m, &in, &out);
        y[k * 4 + 0] = out.flap1_cmd_rad;
        y[k * 4 + 1] = out.flap2_cmd_rad;
        y[k * 4 + 2] = out.flap3_cmd_rad;
        y[k * 4 + 3] = out.flap4_cmd_rad;
        sewt_inner_loop_get_state(m, x + k * 19);
    }
}

/* ---- sewt_pwm_map ---- */
size_t sewt_pwm_map_sizeof(void) { return sizeof(sewt_pwm_map_t); }

void sewt_pwm_map_get_state(const sewt_pwm_map_t *m, double *x)
{
    (void)m;
    (void)x;
}

void sewt_pwm_map_set_state(sewt_pwm_map_t *m, const double *x)
{
    (void)m;
    (void)x;
}

void sewt_pwm_map_get_params(const sewt_pwm_map_t *m, double *p)
{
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
}

void sewt_pwm_map_set_params(sewt_pwm_map_t *m, const double *p)
{
    m->p.flap1_neutral_ns = p[0];
    m->p.flap1_gain_ns_per_rad = p[1];
    m->p.flap1_min_ns = p[2];
    m->p.flap1_max_ns = p[3];
    m->p.flap2_neutral_ns = p[4];
    m->p.flap2_gain_ns_per_rad = p[5];
    m->p.flap2_min_ns = p[6];
    m->p.flap2_max_ns = p[7];
    m->p.flap3_neutral_ns = p[8];
    m->p.flap3_gain_ns_per_rad = p[9];
    m->p.flap3_min_ns = p[10];
    m->p.flap3_max_ns = p[11];
    m->p.flap4_neutral_ns = p[12];
    m->p.flap4_gain_ns_per_rad = p[13];
    m->p.flap4_min_ns = p[14];
    m->p.flap4_max_ns = p[15];
}

/* n_steps steps; u is n_steps x N_IN, y is n_steps x N_OUT and x is n_steps x N_STATE
 * (the state after each step), all row-major. */
void sewt_pwm_map_run(sewt_pwm_map_t *m, long n_steps, const double *u, double *y, double *x)
{
    sewt_pwm_map_in_t in;
    sewt_pwm_map_out_t out;
    long k;
    for (k = 0; k < n_steps; ++k) {
        const double *uk = u + k * 4;
        in.flap1_cmd_rad = uk[0];
        in.flap2_cmd_rad = uk[1];
        in.flap3_cmd_rad = uk[2];
        in.flap4_cmd_rad = uk[3];
        sewt_pwm_map_step(m, &in, &out);
        y[k * 4 + 0] = out.flap1_pulse_ns;
        y[k * 4 + 1] = out.flap2_pulse_ns;
        y[k * 4 + 2] = out.flap3_pulse_ns;
        y[k * 4 + 3] = out.flap4_pulse_ns;
        sewt_pwm_map_get_state(m, x + k * 1);
    }
}

/* ---- sewt_wing ---- */
size_t sewt_wing_sizeof(void) { return sizeof(sewt_wing_t); }

void sewt_wing_get_state(const sewt_wing_t *m, double *x)
{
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
}

void sewt_wing_set_state(sewt_wing_t *m, const double *x)
{
    m->x.wing_x0 = x[0];
    m->x.wing_x1 = x[1];
    m->x.wing_x2 = x[2];
    m->x.wing_x3 = x[3];
    m->x.wing_x4 = x[4];
    m->x.wing_x5 = x[5];
    m->x.wing_x6 = x[6];
    m->x.wing_x7 = x[7];
    m->x.wing_x8 = x[8];
    m->x.wing_x9 = x[9];
    m->x.wing_x10 = x[10];
    m->x.wing_x11 = x[11];
    m->x.wing_x12 = x[12];
    m->x.wing_x13 = x[13];
    m->x.wing_x14 = x[14];
    m->x.wing_x15 = x[15];
    m->x.wing_x16 = x[16];
    m->x.wing_x17 = x[17];
    m->x.wing_x18 = x[18];
    m->x.wing_x19 = x[19];
    m->x.wing_x20 = x[20];
    m->x.wing_x21 = x[21];
    m->x.fifo0_flap1_rad = x[22];
    m->x.fifo0_flap2_rad = x[23];
    m->x.fifo0_flap3_rad = x[24];
    m->x.fifo0_flap4_rad = x[25];
    m->x.fifo1_flap1_rad = x[26];
    m->x.fifo1_flap2_rad = x[27];
    m->x.fifo1_flap3_rad = x[28];
    m->x.fifo1_flap4_rad = x[29];
    m->x.fifo2_flap1_rad = x[30];
    m->x.fifo2_flap2_rad = x[31];
    m->x.fifo2_flap3_rad = x[32];
    m->x.fifo2_flap4_rad = x[33];
    m->x.fifo3_flap1_rad = x[34];
    m->x.fifo3_flap2_rad = x[35];
    m->x.fifo3_flap3_rad = x[36];
    m->x.fifo3_flap4_rad = x[37];
    m->x.fifo4_flap1_rad = x[38];
    m->x.fifo4_flap2_rad = x[39];
    m->x.fifo4_flap3_rad = x[40];
    m->x.fifo4_flap4_rad = x[41];
    m->x.fifo5_flap1_rad = x[42];
    m->x.fifo5_flap2_rad = x[43];
    m->x.fifo5_flap3_rad = x[44];
    m->x.fifo5_flap4_rad = x[45];
    m->x.flap1_latched_ns = x[46];
    m->x.flap2_latched_ns = x[47];
    m->x.flap3_latched_ns = x[48];
    m->x.flap4_latched_ns = x[49];
    m->x.next_edge_s = x[50];
}

void sewt_wing_get_params(const sewt_wing_t *m, double *p)
{
    (void)m;
    (void)p;
}

void sewt_wing_set_params(sewt_wing_t *m, const double *p)
{
    (void)m;
    (void)p;
}

/* n_steps steps; u is n_steps x N_IN, y is n_steps x N_OUT and x is n_steps x N_STATE
 * (the state after each step), all row-major. */
void sewt_wing_run(sewt_wing_t *m, long n_steps, const double *u, double *y, double *x)
{
    sewt_wing_in_t in;
    sewt_wing_out_t out;
    long k;
    for (k = 0; k < n_steps; ++k) {
        const double *uk = u + k * 11;
        in.flap1_pulse_ns = uk[0];
        in.flap2_pulse_ns = uk[1];
        in.flap3_pulse_ns = uk[2];
        in.flap4_pulse_ns = uk[3];
        in.gust_m_s = uk[4];
        in.t_s = uk[5];
        in.bias_mx_nm = uk[6];
        in.bias_acc1_m_s2 = uk[7];
        in.bias_acc2_m_s2 = uk[8];
        in.bias_acc3_m_s2 = uk[9];
        in.bias_acc4_m_s2 = uk[10];
        sewt_wing_step(m, &in, &out);
        y[k * 16 + 0] = out.balance_mx_raw;
        y[k * 16 + 1] = out.acc1_raw;
        y[k * 16 + 2] = out.acc2_raw;
        y[k * 16 + 3] = out.acc3_raw;
        y[k * 16 + 4] = out.acc4_raw;
        y[k * 16 + 5] = out.mx_wt_nm;
        y[k * 16 + 6] = out.acc1_m_s2;
        y[k * 16 + 7] = out.acc2_m_s2;
        y[k * 16 + 8] = out.acc3_m_s2;
        y[k * 16 + 9] = out.acc4_m_s2;
        y[k * 16 + 10] = out.m_wr_x_nm;
        y[k * 16 + 11] = out.m_wr_y_nm;
        y[k * 16 + 12] = out.flap1_applied_rad;
        y[k * 16 + 13] = out.flap2_applied_rad;
        y[k * 16 + 14] = out.flap3_applied_rad;
        y[k * 16 + 15] = out.flap4_applied_rad;
        sewt_wing_get_state(m, x + k * 51);
    }
}

