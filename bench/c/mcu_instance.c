/* One statically allocated model instance and one step, as an MCU application would hold
 * them: compiled for Cortex-M to report code size and static RAM. */
#include "sewt_model.h"

static sewt_model_t model;
static sewt_model_in_t in;
static sewt_model_out_t out;

int mcu_step(void);

int mcu_step(void)
{
    static int ready = 0;
    if (!ready) {
        ready = sewt_model_initialize(&model) == 0;
    }
    sewt_model_step(&model, &in, &out);
    return ready;
}
