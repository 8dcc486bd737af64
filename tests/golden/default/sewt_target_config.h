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
#define SEWT_TARGET_N_PARAMS (38u)
#define SEWT_TARGET_PARAMS_SHA256 "fbfdc9a399f5098176b418464c91a7a1974cee0778cc8610b19ce002089236fe"
#define SEWT_TARGET_DEFINITION_SHA256 "fdd7c864064efbd2d82c2209f7f7163b66b0d47f37e7c3515d91bbe6fdad83bb"

#endif /* SEWT_TARGET_CONFIG_H */
