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
#define SEWT_TARGET_N_PARAMS (31u)
#define SEWT_TARGET_PARAMS_SHA256 "f356ba5ccb56ab58a006f1e558a5f546368859363f2a0b05bc3916362fc878da"
#define SEWT_TARGET_DEFINITION_SHA256 "e62148f2dc2cabb556fe6b75cc68a1849c615d2a0611bc062422bee7b29580cd"

#endif /* SEWT_TARGET_CONFIG_H */
