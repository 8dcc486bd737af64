/* generated from template target_config.h.j2 — do not edit */
/*
 * Build-time facts the hand-written runtime checks against: the step, the input ranges
 * of the supervisor, and the hash of the parameter set the manifest describes.
 */
#ifndef SEWT_TARGET_CONFIG_H
#define SEWT_TARGET_CONFIG_H

#define SEWT_TARGET_TS_S (0.001)
#define SEWT_TARGET_TS_NS (1000000L)
/* pilot stick: the model saturates at the rate limit; beyond this bound it is a broken link */
#define SEWT_TARGET_STICK_MAX_RAD_S (0.52359877559829882)
#define SEWT_TARGET_FLAP_LIMIT_RAD (0.26179938779914941)
#define SEWT_TARGET_FLAP_RATE_LIMIT_RAD_S (8.7266462599716483)
/* manifest params_sha256: sha256 of "name=<float.hex()>;..." over the parameters in order */
#define SEWT_TARGET_N_PARAMS (37u)
#define SEWT_TARGET_PARAMS_SHA256 "4beb1f7a29c476c62d40649aa79a31749295295467a0ce4ea900fd7d8851d5bf"
#define SEWT_TARGET_DEFINITION_SHA256 "fdf118a2defbf515fe5786113d953ff179b532d89fdf2e29c8d43ccb55989b7a"

#endif /* SEWT_TARGET_CONFIG_H */
