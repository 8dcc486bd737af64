/* generated from template target_params.h.j2 — do not edit */
#ifndef SEWT_TARGET_PARAMS_H
#define SEWT_TARGET_PARAMS_H

#include "sewt_model.h"
#include "sewt_target_config.h"

extern const char *const sewt_target_param_names[SEWT_TARGET_N_PARAMS];
void sewt_target_params_values(const sewt_model_params_t *p, double values[SEWT_TARGET_N_PARAMS]);

#endif /* SEWT_TARGET_PARAMS_H */
