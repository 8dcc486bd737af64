/* generated from template xcp_bounds.c.j2 by sewt 0.1.0 — do not edit */
#include "sewt_xcp_bounds.h"

#include <stddef.h>

/* name, offset in sewt_model_params_t, lo, hi (17 significant digits: exact doubles), kind
 * (a parameter declared boolean accepts exactly lo or hi). */
const xcp_bound_t sewt_xcp_param_bounds[SEWT_XCP_N_PARAM_BOUNDS] = {
    {"balance_mx_scale", (uint32_t)offsetof(sewt_model_params_t, balance_mx_scale), -1000000000.0, 1000000000.0, XCP_BOUND_RANGE},
    {"balance_mx_offset", (uint32_t)offsetof(sewt_model_params_t, balance_mx_offset), -1000000000.0, 1000000000.0, XCP_BOUND_RANGE},
    {"acc1_scale", (uint32_t)offsetof(sewt_model_params_t, acc1_scale), -1000000000.0, 1000000000.0, XCP_BOUND_RANGE},
    {"acc1_offset", (uint32_t)offsetof(sewt_model_params_t, acc1_offset), -1000000000.0, 1000000000.0, XCP_BOUND_RANGE},
    {"acc2_scale", (uint32_t)offsetof(sewt_model_params_t, acc2_scale), -1000000000.0, 1000000000.0, XCP_BOUND_RANGE},
    {"acc2_offset", (uint32_t)offsetof(sewt_model_params_t, acc2_offset), -1000000000.0, 1000000000.0, XCP_BOUND_RANGE},
    {"acc3_scale", (uint32_t)offsetof(sewt_model_params_t, acc3_scale), -1000000000.0, 1000000000.0, XCP_BOUND_RANGE},
    {"acc3_offset", (uint32_t)offsetof(sewt_model_params_t, acc3_offset), -1000000000.0, 1000000000.0, XCP_BOUND_RANGE},
    {"acc4_scale", (uint32_t)offsetof(sewt_model_params_t, acc4_scale), -1000000000.0, 1000000000.0, XCP_BOUND_RANGE},
    {"acc4_offset", (uint32_t)offsetof(sewt_model_params_t, acc4_offset), -1000000000.0, 1000000000.0, XCP_BOUND_RANGE},
    {"moment_scale_wt_to_ac", (uint32_t)offsetof(sewt_model_params_t, moment_scale_wt_to_ac), 1.0000000000000001e-09, 1000000000000000.0, XCP_BOUND_RANGE},
    {"n_wings", (uint32_t)offsetof(sewt_model_params_t, n_wings), 1.0, 2.0, XCP_BOUND_RANGE},
    {"jxx_kgm2", (uint32_t)offsetof(sewt_model_params_t, jxx_kgm2), 1.0000000000000001e-09, 1000000000000.0, XCP_BOUND_RANGE},
    {"jzz_kgm2", (uint32_t)offsetof(sewt_model_params_t, jzz_kgm2), 1.0000000000000001e-09, 1000000000000.0, XCP_BOUND_RANGE},
    {"jzx_kgm2", (uint32_t)offsetof(sewt_model_params_t, jzx_kgm2), -1000000000000.0, 1000000000000.0, XCP_BOUND_RANGE},
    {"roll_damping_nms_rad", (uint32_t)offsetof(sewt_model_params_t, roll_damping_nms_rad), -1000000000000.0, 0.0, XCP_BOUND_RANGE},
    {"m_other_nm", (uint32_t)offsetof(sewt_model_params_t, m_other_nm), -1000000000000.0, 1000000000000.0, XCP_BOUND_RANGE},
    {"rcah_limit_rad", (uint32_t)offsetof(sewt_model_params_t, rcah_limit_rad), 0.0, 1.5, XCP_BOUND_RANGE},
    {"bank_limit_rad", (uint32_t)offsetof(sewt_model_params_t, bank_limit_rad), 0.0, 1.5, XCP_BOUND_RANGE},
    {"stick_rate_limit_rad_s", (uint32_t)offsetof(sewt_model_params_t, stick_rate_limit_rad_s), 0.001, 1.6000000000000001, XCP_BOUND_RANGE},
    {"blend_band_rad", (uint32_t)offsetof(sewt_model_params_t, blend_band_rad), 0.0001, 0.20000000000000001, XCP_BOUND_RANGE},
    {"stick_fade_s", (uint32_t)offsetof(sewt_model_params_t, stick_fade_s), 0.001, 10.0, XCP_BOUND_RANGE},
    {"omega0_rad_s", (uint32_t)offsetof(sewt_model_params_t, omega0_rad_s), 0.001, 50.0, XCP_BOUND_RANGE},
    {"zeta", (uint32_t)offsetof(sewt_model_params_t, zeta), 0.001, 2.0, XCP_BOUND_RANGE},
    {"ref_accel_limit_rad_s2", (uint32_t)offsetof(sewt_model_params_t, ref_accel_limit_rad_s2), 0.001, 20.0, XCP_BOUND_RANGE},
    {"k_rate_1_s", (uint32_t)offsetof(sewt_model_params_t, k_rate_1_s), 0.0, 1000.0, XCP_BOUND_RANGE},
    {"k_angle_1_s2", (uint32_t)offsetof(sewt_model_params_t, k_angle_1_s2), 0.0, 10000.0, XCP_BOUND_RANGE},
    {"k_int_1_s3", (uint32_t)offsetof(sewt_model_params_t, k_int_1_s3), 0.0, 100000.0, XCP_BOUND_RANGE},
    {"integrator_limit_rad_s2", (uint32_t)offsetof(sewt_model_params_t, integrator_limit_rad_s2), 0.0, 100.0, XCP_BOUND_RANGE},
    {"ideal_omega_rad_s", (uint32_t)offsetof(sewt_model_params_t, ideal_omega_rad_s), 0.10000000000000001, 200.0, XCP_BOUND_RANGE},
    {"ideal_zeta", (uint32_t)offsetof(sewt_model_params_t, ideal_zeta), 0.10000000000000001, 2.0, XCP_BOUND_RANGE},
    {"jxx_wt_kgm2", (uint32_t)offsetof(sewt_model_params_t, jxx_wt_kgm2), 1.0000000000000001e-09, 1000000000000.0, XCP_BOUND_RANGE},
    {"k_wt_ac", (uint32_t)offsetof(sewt_model_params_t, k_wt_ac), 1.0000000000000001e-09, 1000000000.0, XCP_BOUND_RANGE},
    {"flap_limit_rad", (uint32_t)offsetof(sewt_model_params_t, flap_limit_rad), 0.0, 0.52359877559829882, XCP_BOUND_RANGE},
    {"flap_rate_limit_rad_s", (uint32_t)offsetof(sewt_model_params_t, flap_rate_limit_rad_s), 0.0, 87.266462599716476, XCP_BOUND_RANGE},
    {"engage_fade_s", (uint32_t)offsetof(sewt_model_params_t, engage_fade_s), 0.001, 10.0, XCP_BOUND_RANGE},
    {"gla_fade_s", (uint32_t)offsetof(sewt_model_params_t, gla_fade_s), 0.001, 10.0, XCP_BOUND_RANGE},
    {"gla_fade_out_s", (uint32_t)offsetof(sewt_model_params_t, gla_fade_out_s), 0.001, 10.0, XCP_BOUND_RANGE},
};

/* The table is in struct order and covers every field: a mismatch fails the build. */
typedef char sewt_xcp_bounds_cover_all[
    (SEWT_XCP_N_PARAM_BOUNDS * sizeof(double) == sizeof(sewt_model_params_t)) ? 1 : -1];

int sewt_xcp_attach_model(xcp_slave_t *x, sewt_model_t *model, sewt_model_params_t *shadow)
{
    /* the states and the active parameters only: the rest of the model holds CasADi's
     * work pointers, and readable memory holds no pointers */
    if (xcp_add_region(x, &model->x, (uint32_t)sizeof model->x) != 0
        || xcp_add_region(x, &model->p, (uint32_t)sizeof model->p) != 0) {
        return -1;
    }
    return xcp_add_cal_segment(x, &model->p, shadow, (uint32_t)sizeof *shadow,
                               sewt_xcp_param_bounds, SEWT_XCP_N_PARAM_BOUNDS);
}
