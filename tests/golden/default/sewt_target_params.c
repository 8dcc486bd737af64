/* generated from template target_params.c.j2 — do not edit */
/*
 * The model's parameter set as (name, value) pairs in struct order, so the runtime can hash
 * the LIVE parameters exactly as the manifest's params_sha256 was computed:
 * sha256 of "name=<float.hex()>;name=<float.hex()>..." over the parameters in order.
 */
#include "sewt_target_params.h"

const char *const sewt_target_param_names[SEWT_TARGET_N_PARAMS] = {
    "balance_mx_scale",
    "balance_mx_offset",
    "acc1_scale",
    "acc1_offset",
    "acc2_scale",
    "acc2_offset",
    "acc3_scale",
    "acc3_offset",
    "acc4_scale",
    "acc4_offset",
    "moment_scale_wt_to_ac",
    "n_wings",
    "jxx_kgm2",
    "jzz_kgm2",
    "jzx_kgm2",
    "roll_damping_nms_rad",
    "m_other_nm",
    "rcah_limit_rad",
    "bank_limit_rad",
    "stick_rate_limit_rad_s",
    "blend_band_rad",
    "stick_fade_s",
    "omega0_rad_s",
    "zeta",
    "ref_accel_limit_rad_s2",
    "k_rate_1_s",
    "k_angle_1_s2",
    "k_int_1_s3",
    "integrator_limit_rad_s2",
    "ideal_omega_rad_s",
    "ideal_zeta",
    "jxx_wt_kgm2",
    "k_wt_ac",
    "flap_limit_rad",
    "flap_rate_limit_rad_s",
    "engage_fade_s",
    "gla_fade_s",
    "gla_fade_out_s",
};

void sewt_target_params_values(const sewt_model_params_t *p, double values[SEWT_TARGET_N_PARAMS])
{
    values[0] = p->balance_mx_scale;
    values[1] = p->balance_mx_offset;
    values[2] = p->acc1_scale;
    values[3] = p->acc1_offset;
    values[4] = p->acc2_scale;
    values[5] = p->acc2_offset;
    values[6] = p->acc3_scale;
    values[7] = p->acc3_offset;
    values[8] = p->acc4_scale;
    values[9] = p->acc4_offset;
    values[10] = p->moment_scale_wt_to_ac;
    values[11] = p->n_wings;
    values[12] = p->jxx_kgm2;
    values[13] = p->jzz_kgm2;
    values[14] = p->jzx_kgm2;
    values[15] = p->roll_damping_nms_rad;
    values[16] = p->m_other_nm;
    values[17] = p->rcah_limit_rad;
    values[18] = p->bank_limit_rad;
    values[19] = p->stick_rate_limit_rad_s;
    values[20] = p->blend_band_rad;
    values[21] = p->stick_fade_s;
    values[22] = p->omega0_rad_s;
    values[23] = p->zeta;
    values[24] = p->ref_accel_limit_rad_s2;
    values[25] = p->k_rate_1_s;
    values[26] = p->k_angle_1_s2;
    values[27] = p->k_int_1_s3;
    values[28] = p->integrator_limit_rad_s2;
    values[29] = p->ideal_omega_rad_s;
    values[30] = p->ideal_zeta;
    values[31] = p->jxx_wt_kgm2;
    values[32] = p->k_wt_ac;
    values[33] = p->flap_limit_rad;
    values[34] = p->flap_rate_limit_rad_s;
    values[35] = p->engage_fade_s;
    values[36] = p->gla_fade_s;
    values[37] = p->gla_fade_out_s;
}
