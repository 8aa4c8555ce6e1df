/* AVR test program: the golden vectors (tests/vectors) one case at a time through the mailbox (the 1248 cases do
 * not fit an ATmega's RAM, where avr-gcc keeps const data): the runner writes each case's op and inputs, this
 * program runs it with golden_runner.c's run_case on the AVR build of the library and hands back the outputs. */
#include "avr_mailbox_dev.h"

/* run_case (static) and its switch over every golden op, as the host and Cortex-M builds run it */
#include "golden_runner.c"

/* golden_runner.c's loops over the table are not used here: an empty table */
const golden_case_t golden_cases[1];
const unsigned golden_case_count = 0;

int main(void)
{
    mb_announce();
    for (;;) {
        golden_case_t c;
        int32_t out[9];
        unsigned i, n;
        mb_ring(MB_RING_NEXT);
        if (mb[MB_CMD] != MB_G_RUN) break;
        c.op = (uint8_t)mb[MB_G_OP];
        c.tol = 0;
        c.n_out = 0;
        for (i = 0; i < 8u; i++) c.in[i] = mb[MB_G_IN + i];
        for (i = 0; i < 9u; i++) out[i] = 0;
        n = run_case(&c, out);
        mb[MB_G_N] = (int32_t)n;
        for (i = 0; i < 9u; i++) mb[MB_G_OUT + i] = out[i];
        mb_ring(MB_RING_RESULT);
    }
    mb_halt();
}
