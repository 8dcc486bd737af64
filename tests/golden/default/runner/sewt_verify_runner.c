/* generated from template verify_runner.c.j2 by sewt 0.1.0 — do not edit */
/*
 * Stand-alone verification runner, for targets where the shared library cannot be loaded
 * (cross builds run under an emulator such as qemu-aarch64). Reads one run request,
 * writes the results; all numbers are raw little-endian IEEE-754 doubles.
 *
 *   request:  int32 block, int32 mode (0 = run, 1 = defaults, 2 = run, initialize again,
 *             then the defaults), int64 n_steps,
 *             x0[N_STATE], p[N_PARAM], u[n_steps][N_IN]
 *   response: run:      y[n_steps][N_OUT], x[n_steps][N_STATE]
 *             defaults (modes 1, 2): p[N_PARAM], x0[N_STATE]
 *
 * usage: sewt-verify-runner REQUEST RESPONSE
 * This is host-side test code: it allocates its buffers, the target code never does.
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sewt_verify.h"

typedef struct {
    int n_in, n_out, n_state, n_param;
} dims_t;

static const dims_t block_dims[] = {
    { 8, 22, 29, 38 }, /* sewt_model */
    { 5, 5, 0, 10 }, /* sewt_daq_map */
    { 1, 1, 0, 2 }, /* sewt_sim_interface */
    { 3, 3, 2, 5 }, /* sewt_roll_sim */
    { 3, 3, 2, 5 }, /* sewt_pilot_command */
    { 5, 3, 2, 4 }, /* sewt_reference_model */
    { 6, 2, 4, 6 }, /* sewt_error_controller */
    { 1, 1, 0, 2 }, /* sewt_control_interface */
    { 8, 4, 19, 5 }, /* sewt_inner_loop */
    { 4, 4, 0, 16 }, /* sewt_pwm_map */
    { 11, 16, 51, 0 }, /* sewt_wing */
};

static int read_exact(FILE *f, void *buf, size_t n_bytes)
{
    return fread(buf, 1, n_bytes, f) == n_bytes ? 0 : -1;
}

static double *read_doubles(FILE *f, size_t count)
{
    double *buf = calloc(count > 0 ? count : 1, sizeof(double));
    if (buf != NULL && read_exact(f, buf, count * sizeof(double)) != 0) {
        free(buf);
        return NULL;
    }
    return buf;
}

static int write_doubles(FILE *f, const double *buf, size_t count)
{
    return fwrite(buf, sizeof(double), count, f) == count ? 0 : -1;
}

static int serve(int block, int mode, long n, const double *x0, const double *p,
                 const double *u, FILE *out)
{
    const dims_t d = block_dims[block];
    double *y = calloc((size_t)(n * d.n_out + 1), sizeof(double));
    double *x = calloc((size_t)(n * (d.n_state > 0 ? d.n_state : 1) + 1), sizeof(double));
    double defaults[67];
    int rc = -1;
    if (y == NULL || x == NULL) {
        goto done;
    }
    switch (block) {
    case 0: {
        sewt_model_t m;
        if (sewt_model_initialize(&m) != 0) {
            goto done;
        }
        if (mode == 1) {
            sewt_model_get_params(&m, defaults);
            sewt_model_get_state(&m, defaults + d.n_param);
            rc = write_doubles(out, defaults, (size_t)(d.n_param + d.n_state));
            goto done;
        }
        sewt_model_set_state(&m, x0);
        sewt_model_set_params(&m, p);
        sewt_model_run(&m, n, u, y, x);
        if (mode == 2) { /* a used instance initialized again: the defaults once more */
            /* the state set anew after the run: a block that parks its state while not
             * engaged would otherwise hand initialize() its initial state already */
            sewt_model_set_state(&m, x0);
            if (sewt_model_initialize(&m) != 0) {
                goto done;
            }
            sewt_model_get_params(&m, defaults);
            sewt_model_get_state(&m, defaults + d.n_param);
            rc = write_doubles(out, defaults, (size_t)(d.n_param + d.n_state));
            goto done;
        }
        break;
    }
    case 1: {
        sewt_daq_map_t m;
        if (sewt_daq_map_initialize(&m) != 0) {
            goto done;
        }
        if (mode == 1) {
            sewt_daq_map_get_params(&m, defaults);
            sewt_daq_map_get_state(&m, defaults + d.n_param);
            rc = write_doubles(out, defaults, (size_t)(d.n_param + d.n_state));
            goto done;
        }
        sewt_daq_map_set_state(&m, x0);
        sewt_daq_map_set_params(&m, p);
        sewt_daq_map_run(&m, n, u, y, x);
        if (mode == 2) { /* a used instance initialized again: the defaults once more */
            /* the state set anew after the run: a block that parks its state while not
             * engaged would otherwise hand initialize() its initial state already */
            sewt_daq_map_set_state(&m, x0);
            if (sewt_daq_map_initialize(&m) != 0) {
                goto done;
            }
            sewt_daq_map_get_params(&m, defaults);
            sewt_daq_map_get_state(&m, defaults + d.n_param);
            rc = write_doubles(out, defaults, (size_t)(d.n_param + d.n_state));
            goto done;
        }
        break;
    }
    case 2: {
        sewt_sim_interface_t m;
        if (sewt_sim_interface_initialize(&m) != 0) {
            goto done;
        }
        if (mode == 1) {
            sewt_sim_interface_get_params(&m, defaults);
            sewt_sim_interface_get_state(&m, defaults + d.n_param);
            rc = write_doubles(out, defaults, (size_t)(d.n_param + d.n_state));
            goto done;
        }
        sewt_sim_interface_set_state(&m, x0);
        sewt_sim_interface_set_params(&m, p);
        sewt_sim_interface_run(&m, n, u, y, x);
        if (mode == 2) { /* a used instance initialized again: the defaults once more */
            /* the state set anew after the run: a block that parks its state while not
             * engaged would otherwise hand initialize() its initial state already */
            sewt_sim_interface_set_state(&m, x0);
            if (sewt_sim_interface_initialize(&m) != 0) {
                goto done;
            }
            sewt_sim_interface_get_params(&m, defaults);
            sewt_sim_interface_get_state(&m, defaults + d.n_param);
            rc = write_doubles(out, defaults, (size_t)(d.n_param + d.n_state));
            goto done;
        }
        break;
    }
    case 3: {
        sewt_roll_sim_t m;
        if (sewt_roll_sim_initialize(&m) != 0) {
            goto done;
        }
        if (mode == 1) {
            sewt_roll_sim_get_params(&m, defaults);
            sewt_roll_sim_get_state(&m, defaults + d.n_param);
            rc = write_doubles(out, defaults, (size_t)(d.n_param + d.n_state));
            goto done;
        }
        sewt_roll_sim_set_state(&m, x0);
        sewt_roll_sim_set_params(&m, p);
        sewt_roll_sim_run(&m, n, u, y, x);
        if (mode == 2) { /* a used instance initialized again: the defaults once more */
            /* the state set anew after the run: a block that parks its state while not
             * engaged would otherwise hand initialize() its initial state already */
            sewt_roll_sim_set_state(&m, x0);
            if (sewt_roll_sim_initialize(&m) != 0) {
                goto done;
            }
            sewt_roll_sim_get_params(&m, defaults);
            sewt_roll_sim_get_state(&m, defaults + d.n_param);
            rc = write_doubles(out, defaults, (size_t)(d.n_param + d.n_state));
            goto done;
        }
        break;
    }
    case 4: {
        sewt_pilot_command_t m;
        if (sewt_pilot_command_initialize(&m) != 0) {
            goto done;
        }
        if (mode == 1) {
            sewt_pilot_command_get_params(&m, defaults);
            sewt_pilot_command_get_state(&m, defaults + d.n_param);
            rc = write_doubles(out, defaults, (size_t)(d.n_param + d.n_state));
            goto done;
        }
        sewt_pilot_command_set_state(&m, x0);
        sewt_pilot_command_set_params(&m, p);
        sewt_pilot_command_run(&m, n, u, y, x);
        if (mode == 2) { /* a used instance initialized again: the defaults once more */
            /* the state set anew after the run: a block that parks its state while not
             * engaged would otherwise hand initialize() its initial state already */
            sewt_pilot_command_set_state(&m, x0);
            if (sewt_pilot_command_initialize(&m) != 0) {
                goto done;
            }
            sewt_pilot_command_get_params(&m, defaults);
            sewt_pilot_command_get_state(&m, defaults + d.n_param);
            rc = write_doubles(out, defaults, (size_t)(d.n_param + d.n_state));
            goto done;
        }
        break;
    }
    case 5: {
        sewt_reference_model_t m;
        if (sewt_reference_model_initialize(&m) != 0) {
            goto done;
        }
        if (mode == 1) {
            sewt_reference_model_get_params(&m, defaults);
            sewt_reference_model_get_state(&m, defaults + d.n_param);
            rc = write_doubles(out, defaults, (size_t)(d.n_param + d.n_state));
            goto done;
        }
        sewt_reference_model_set_state(&m, x0);
        sewt_reference_model_set_params(&m, p);
        sewt_reference_model_run(&m, n, u, y, x);
        if (mode == 2) { /* a used instance initialized again: the defaults once more */
            /* the state set anew after the run: a block that parks its state while not
             * engaged would otherwise hand initialize() its initial state already */
            sewt_reference_model_set_state(&m, x0);
            if (sewt_reference_model_initialize(&m) != 0) {
                goto done;
            }
            sewt_reference_model_get_params(&m, defaults);
            sewt_reference_model_get_state(&m, defaults + d.n_param);
            rc = write_doubles(out, defaults, (size_t)(d.n_param + d.n_state));
            goto done;
        }
        break;
    }
    case 6: {
        sewt_error_controller_t m;
        if (sewt_error_controller_initialize(&m) != 0) {
            goto done;
        }
        if (mode == 1) {
            sewt_error_controller_get_params(&m, defaults);
            sewt_error_controller_get_state(&m, defaults + d.n_param);
            rc = write_doubles(out, defaults, (size_t)(d.n_param + d.n_state));
            goto done;
        }
        sewt_error_controller_set_state(&m, x0);
        sewt_error_controller_set_params(&m, p);
        sewt_error_controller_run(&m, n, u, y, x);
        if (mode == 2) { /* a used instance initialized again: the defaults once more */
            /* the state set anew after the run: a block that parks its state while not
             * engaged would otherwise hand initialize() its initial state already */
            sewt_error_controller_set_state(&m, x0);
            if (sewt_error_controller_initialize(&m) != 0) {
                goto done;
            }
            sewt_error_controller_get_params(&m, defaults);
            sewt_error_controller_get_state(&m, defaults + d.n_param);
            rc = write_doubles(out, defaults, (size_t)(d.n_param + d.n_state));
            goto done;
        }
        break;
    }
    case 7: {
        sewt_control_interface_t m;
        if (sewt_control_interface_initialize(&m) != 0) {
            goto done;
        }
        if (mode == 1) {
            sewt_control_interface_get_params(&m, defaults);
            sewt_control_interface_get_state(&m, defaults + d.n_param);
            rc = write_doubles(out, defaults, (size_t)(d.n_param + d.n_state));
            goto done;
        }
        sewt_control_interface_set_state(&m, x0);
        sewt_control_interface_set_params(&m, p);
        sewt_control_interface_run(&m, n, u, y, x);
        if (mode == 2) { /* a used instance initialized again: the defaults once more */
            /* the state set anew after the run: a block that parks its state while not
             * engaged would otherwise hand initialize() its initial state already */
            sewt_control_interface_set_state(&m, x0);
            if (sewt_control_interface_initialize(&m) != 0) {
                goto done;
            }
            sewt_control_interface_get_params(&m, defaults);
            sewt_control_interface_get_state(&m, defaults + d.n_param);
            rc = write_doubles(out, defaults, (size_t)(d.n_param + d.n_state));
            goto done;
        }
        break;
    }
    case 8: {
        sewt_inner_loop_t m;
        if (sewt_inner_loop_initialize(&m) != 0) {
            goto done;
        }
        if (mode == 1) {
            sewt_inner_loop_get_params(&m, defaults);
            sewt_inner_loop_get_state(&m, defaults + d.n_param);
            rc = write_doubles(out, defaults, (size_t)(d.n_param + d.n_state));
            goto done;
        }
        sewt_inner_loop_set_state(&m, x0);
        sewt_inner_loop_set_params(&m, p);
        sewt_inner_loop_run(&m, n, u, y, x);
        if (mode == 2) { /* a used instance initialized again: the defaults once more */
            /* the state set anew after the run: a block that parks its state while not
             * engaged would otherwise hand initialize() its initial state already */
            sewt_inner_loop_set_state(&m, x0);
            if (sewt_inner_loop_initialize(&m) != 0) {
                goto done;
            }
            sewt_inner_loop_get_params(&m, defaults);
            sewt_inner_loop_get_state(&m, defaults + d.n_param);
            rc = write_doubles(out, defaults, (size_t)(d.n_param + d.n_state));
            goto done;
        }
        break;
    }
    case 9: {
        sewt_pwm_map_t m;
        if (sewt_pwm_map_initialize(&m) != 0) {
            goto done;
        }
        if (mode == 1) {
            sewt_pwm_map_get_params(&m, defaults);
            sewt_pwm_map_get_state(&m, defaults + d.n_param);
            rc = write_doubles(out, defaults, (size_t)(d.n_param + d.n_state));
            goto done;
        }
        sewt_pwm_map_set_state(&m, x0);
        sewt_pwm_map_set_params(&m, p);
        sewt_pwm_map_run(&m, n, u, y, x);
        if (mode == 2) { /* a used instance initialized again: the defaults once more */
            /* the state set anew after the run: a block that parks its state while not
             * engaged would otherwise hand initialize() its initial state already */
            sewt_pwm_map_set_state(&m, x0);
            if (sewt_pwm_map_initialize(&m) != 0) {
                goto done;
            }
            sewt_pwm_map_get_params(&m, defaults);
            sewt_pwm_map_get_state(&m, defaults + d.n_param);
            rc = write_doubles(out, defaults, (size_t)(d.n_param + d.n_state));
            goto done;
        }
        break;
    }
    case 10: {
        sewt_wing_t m;
        if (sewt_wing_initialize(&m) != 0) {
            goto done;
        }
        if (mode == 1) {
            sewt_wing_get_params(&m, defaults);
            sewt_wing_get_state(&m, defaults + d.n_param);
            rc = write_doubles(out, defaults, (size_t)(d.n_param + d.n_state));
            goto done;
        }
        sewt_wing_set_state(&m, x0);
        sewt_wing_set_params(&m, p);
        sewt_wing_run(&m, n, u, y, x);
        if (mode == 2) { /* a used instance initialized again: the defaults once more */
            /* the state set anew after the run: a block that parks its state while not
             * engaged would otherwise hand initialize() its initial state already */
            sewt_wing_set_state(&m, x0);
            if (sewt_wing_initialize(&m) != 0) {
                goto done;
            }
            sewt_wing_get_params(&m, defaults);
            sewt_wing_get_state(&m, defaults + d.n_param);
            rc = write_doubles(out, defaults, (size_t)(d.n_param + d.n_state));
            goto done;
        }
        break;
    }
    default:
        goto done;
    }
    rc = write_doubles(out, y, (size_t)(n * d.n_out));
    if (rc == 0) {
        rc = write_doubles(out, x, (size_t)(n * d.n_state));
    }
done:
    free(y);
    free(x);
    return rc;
}

int main(int argc, char **argv)
{
    FILE *in, *out;
    int32_t head[2];
    int64_t n;
    double *x0, *p, *u;
    int rc;
    if (argc != 3) {
        fprintf(stderr, "usage: %s REQUEST RESPONSE\n", argv[0]);
        return 2;
    }
    in = fopen(argv[1], "rb");
    if (in == NULL || read_exact(in, head, sizeof head) != 0 || read_exact(in, &n, sizeof n) != 0
        || head[0] < 0 || head[0] >= 11 || n < 0) {
        fprintf(stderr, "%s: bad request\n", argv[1]);
        return 2;
    }
    {
        const dims_t d = block_dims[head[0]];
        x0 = read_doubles(in, (size_t)d.n_state);
        p = read_doubles(in, (size_t)d.n_param);
        u = read_doubles(in, (size_t)(n * d.n_in));
    }
    fclose(in);
    out = fopen(argv[2], "wb");
    if (x0 == NULL || p == NULL || u == NULL || out == NULL) {
        fprintf(stderr, "%s: short request or cannot write %s\n", argv[1], argv[2]);
        return 2;
    }
    rc = serve(head[0], head[1], (long)n, x0, p, u, out);
    fclose(out);
    free(x0);
    free(p);
    free(u);
    return rc == 0 ? 0 : 1;
}
