/* generated from template verify.h.j2 by sewt 0.1.0 — do not edit */
/* Host-side access to every block: flat-vector runs, state and parameter access. */
#ifndef SEWT_VERIFY_H
#define SEWT_VERIFY_H

#include <stddef.h>

#include "sewt_model.h"
#include "sewt_daq_map.h"
#include "sewt_sim_interface.h"
#include "sewt_roll_sim.h"
#include "sewt_pilot_command.h"
#include "sewt_reference_model.h"
#include "sewt_error_controller.h"
#include "sewt_control_interface.h"
#include "sewt_inner_loop.h"
#include "sewt_pwm_map.h"
#include "sewt_wing.h"

size_t sewt_model_sizeof(void);
void sewt_model_get_state(const sewt_model_t *m, double *x);
void sewt_model_set_state(sewt_model_t *m, const double *x);
void sewt_model_get_params(const sewt_model_t *m, double *p);
void sewt_model_set_params(sewt_model_t *m, const double *p);
void sewt_model_run(sewt_model_t *m, long n_steps, const double *u, double *y, double *x);
size_t sewt_daq_map_sizeof(void);
void sewt_daq_map_get_state(const sewt_daq_map_t *m, double *x);
void sewt_daq_map_set_state(sewt_daq_map_t *m, const double *x);
void sewt_daq_map_get_params(const sewt_daq_map_t *m, double *p);
void sewt_daq_map_set_params(sewt_daq_map_t *m, const double *p);
void sewt_daq_map_run(sewt_daq_map_t *m, long n_steps, const double *u, double *y, double *x);
size_t sewt_sim_interface_sizeof(void);
void sewt_sim_interface_get_state(const sewt_sim_interface_t *m, double *x);
void sewt_sim_interface_set_state(sewt_sim_interface_t *m, const double *x);
void sewt_sim_interface_get_params(const sewt_sim_interface_t *m, double *p);
void sewt_sim_interface_set_params(sewt_sim_interface_t *m, const double *p);
void sewt_sim_interface_run(sewt_sim_interface_t *m, long n_steps, const double *u, double *y, double *x);
size_t sewt_roll_sim_sizeof(void);
void sewt_roll_sim_get_state(const sewt_roll_sim_t *m, double *x);
void sewt_roll_sim_set_state(sewt_roll_sim_t *m, const double *x);
void sewt_roll_sim_get_params(const sewt_roll_sim_t *m, double *p);
void sewt_roll_sim_set_params(sewt_roll_sim_t *m, const double *p);
void sewt_roll_sim_run(sewt_roll_sim_t *m, long n_steps, const double *u, double *y, double *x);
size_t sewt_pilot_command_sizeof(void);
void sewt_pilot_command_get_state(const sewt_pilot_command_t *m, double *x);
void sewt_pilot_command_set_state(sewt_pilot_command_t *m, const double *x);
void sewt_pilot_command_get_params(const sewt_pilot_command_t *m, double *p);
void sewt_pilot_command_set_params(sewt_pilot_command_t *m, const double *p);
void sewt_pilot_command_run(sewt_pilot_command_t *m, long n_steps, const double *u, double *y, double *x);
size_t sewt_reference_model_sizeof(void);
void sewt_reference_model_get_state(const sewt_reference_model_t *m, double *x);
void sewt_reference_model_set_state(sewt_reference_model_t *m, const double *x);
void sewt_reference_model_get_params(const sewt_reference_model_t *m, double *p);
void sewt_reference_model_set_params(sewt_reference_model_t *m, const double *p);
void sewt_reference_model_run(sewt_reference_model_t *m, long n_steps, const double *u, double *y, double *x);
size_t sewt_error_controller_sizeof(void);
void sewt_error_controller_get_state(const sewt_error_controller_t *m, double *x);
void sewt_error_controller_set_state(sewt_error_controller_t *m, const double *x);
void sewt_error_controller_get_params(const sewt_error_controller_t *m, double *p);
void sewt_error_controller_set_params(sewt_error_controller_t *m, const double *p);
void sewt_error_controller_run(sewt_error_controller_t *m, long n_steps, const double *u, double *y, double *x);
size_t sewt_control_interface_sizeof(void);
void sewt_control_interface_get_state(const sewt_control_interface_t *m, double *x);
void sewt_control_interface_set_state(sewt_control_interface_t *m, const double *x);
void sewt_control_interface_get_params(const sewt_control_interface_t *m, double *p);
void sewt_control_interface_set_params(sewt_control_interface_t *m, const double *p);
void sewt_control_interface_run(sewt_control_interface_t *m, long n_steps, const double *u, double *y, double *x);
size_t sewt_inner_loop_sizeof(void);
void sewt_inner_loop_get_state(const sewt_inner_loop_t *m, double *x);
void sewt_inner_loop_set_state(sewt_inner_loop_t *m, const double *x);
void sewt_inner_loop_get_params(const sewt_inner_loop_t *m, double *p);
void sewt_inner_loop_set_params(sewt_inner_loop_t *m, const double *p);
void sewt_inner_loop_run(sewt_inner_loop_t *m, long n_steps, const double *u, double *y, double *x);
size_t sewt_pwm_map_sizeof(void);
void sewt_pwm_map_get_state(const sewt_pwm_map_t *m, double *x);
void sewt_pwm_map_set_state(sewt_pwm_map_t *m, const double *x);
void sewt_pwm_map_get_params(const sewt_pwm_map_t *m, double *p);
void sewt_pwm_map_set_params(sewt_pwm_map_t *m, const double *p);
void sewt_pwm_map_run(sewt_pwm_map_t *m, long n_steps, const double *u, double *y, double *x);
size_t sewt_wing_sizeof(void);
void sewt_wing_get_state(const sewt_wing_t *m, double *x);
void sewt_wing_set_state(sewt_wing_t *m, const double *x);
void sewt_wing_get_params(const sewt_wing_t *m, double *p);
void sewt_wing_set_params(sewt_wing_t *m, const double *p);
void sewt_wing_run(sewt_wing_t *m, long n_steps, const double *u, double *y, double *x);

#endif /* SEWT_VERIFY_H */
