/* simavr_run: runs an AVR test program (tests/avr/avr_golden.c, avr_filter.c) on a simulated ATmega328P at 16 MHz
 * (libsimavr) and talks to it through its mailbox (mailbox.h), checking every result against this host build of
 * the library:
 *   simavr_run golden ELF            every golden vector on the AVR, bit for bit equal to the host's results
 *   simavr_run filter q16|f32 ELF [JSON]   the filter's entries of bench/filter_bench.c (from counts, from
 *                                    rate25/Q16 g or rad/s/g) and the Q16 9-axis update (6-axis + heading, a
 *                                    magnetometer sample every 10th) on bench/motion_table.h: the Q16 twin bit for
 *                                    bit (quaternion, flags, the heading's flags), the float twin's flags and largest difference; cycles
 *                                    per update (mean, worst) and the stack's high-water mark, optionally as JSON
 *   --core NAME first: another simavr core than atmega328p (an image of ATmega328P code linked with a larger text
 *                                    region runs on atmega1284p: the same AVR core and 16-bit PC, so the same
 *                                    cycles per instruction, with 128 KB of flash)
 * The stack's high-water mark is the SP the start-up code set (seen after the first 32 cycles) less the lowest SP.
 * Exit status: 0 all equal, 1 a difference, 2 the run itself failed (ELF, crash, no end). */
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <sim_avr.h>
#include <sim_elf.h>
#include <sim_io.h>

#include "golden_runner.c" /* run_case: the same switch the AVR runs, here on the host build */
#include "mailbox.h"
#include "motion_table.h"

#define AVR_HZ 16000000u
#define GPIOR0_ADDR 0x3Eu /* data-space addresses of the ATmega328P's general purpose I/O registers */
#define GPIOR1_ADDR 0x4Au
#define GPIOR2_ADDR 0x4Bu
#define MAX_CYCLES 40000000000ull

typedef enum { MODE_GOLDEN, MODE_FILTER } mode_t_;

/* ---- filter runs: the schedule and the host twins ---- */
#define SETTLE 600u
#define NS 1000u
#define ENTRIES 5u
#define FIRST_F32 3u /* the Q16 image runs entries 0..2, the float image 3..4 */
static const char *const entry_name[ENTRIES] = {"q16_raw", "q16", "q16_mag", "f32_raw", "f32"};
static const int entry_cmd[ENTRIES] = {MB_F_Q16_RAW, MB_F_Q16, MB_F_Q16_MAG, MB_F_F32_RAW, MB_F_F32};
/* the 9-axis entry: a magnetometer sample every 10th update (100 Hz), the Earth's field (48 uT, dip 65 deg) 30 deg
 * off the 6-axis heading, through the host filter's attitude, and 1.5x its norm (a magnet) from sample 1000 to 1200 */
#define MAG_EVERY 10u
#define MAG_DIST_FROM 1000u
#define MAG_DIST_TO 1200u

typedef struct {
    uint64_t sum, n, worst;
    unsigned worst_at;
    unsigned q_diff, flag_diff; /* samples whose quaternion / flags differ */
    double max_abs;             /* float entries: largest |component difference| */
} entry_stats_t;

static struct {
    avr_t *avr;
    mode_t_ mode;
    uint16_t mb_addr;
    int announced;
    int failed;              /* a protocol error (unexpected ring) */
    uint64_t t_start, overhead;
    int have_overhead;
    /* golden */
    unsigned k, g_diff, g_tol, g_n;
    uint32_t digest;
    /* filter */
    unsigned step, entry;    /* step: 0 = init, 1 = nop calibration, 2.. = samples of entry */
    unsigned first, count;   /* this image's entries: first .. first + count - 1 (0..2 Q16, 3..4 float) */
    int last_cmd;
    int16_t raw[6];
    uint32_t dt, mdt;
    int32_t mag[3];
    entry_stats_t st[ENTRIES];
    imuq_ahrs_q16_t hq, hqs, hm;
    imuq_heading_q16_t hh;
    imuq_ahrs_f32_t hf, hfs;
    uint16_t sp_min, sp_top;
    uint32_t hflags_seen;    /* the 9-axis entry: every heading flag the run raised (it must see VALID and DISTURBED) */
    const char *core;
} R;

static int32_t mb_get(unsigned w)
{
    const uint8_t *p = R.avr->data + R.mb_addr + 4u * w;
    return (int32_t)((uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24));
}

static void mb_put(unsigned w, int32_t v)
{
    uint8_t *p = R.avr->data + R.mb_addr + 4u * w;
    const uint32_t u = (uint32_t)v;
    p[0] = (uint8_t)u; p[1] = (uint8_t)(u >> 8); p[2] = (uint8_t)(u >> 16); p[3] = (uint8_t)(u >> 24);
}

static uint32_t absdiff_u(int32_t x, int32_t y)
{
    return x > y ? (uint32_t)x - (uint32_t)y : (uint32_t)y - (uint32_t)x;
}

/* ---- golden ---- */
static void golden_next(void)
{
    if (R.k >= golden_case_count) {
        mb_put(MB_CMD, MB_STOP);
        return;
    }
    mb_put(MB_CMD, MB_G_RUN);
    mb_put(MB_G_OP, golden_cases[R.k].op);
    for (unsigned i = 0; i < 8u; i++) mb_put(MB_G_IN + i, golden_cases[R.k].in[i]);
}

static void golden_result(void)
{
    const golden_case_t *c = &golden_cases[R.k];
    int32_t host[9] = {0}, dev[9];
    const unsigned n = run_case(c, host);
    const unsigned dn = (unsigned)mb_get(MB_G_N);
    int differs = dn != n, beyond = dn != c->n_out;
    for (unsigned i = 0; i < 9u; i++) dev[i] = mb_get(MB_G_OUT + i);
    for (unsigned i = 0; i < n && i < 9u; i++) {
        if (dev[i] != host[i]) differs = 1;
        if (absdiff_u(dev[i], c->out[i]) > c->tol) beyond = 1;
        {
            const uint32_t u = (uint32_t)dev[i];
            for (unsigned b = 0; b < 4u; b++) { R.digest ^= (u >> (8u * b)) & 0xFFu; R.digest *= 16777619u; }
        }
    }
    if (differs && R.g_diff < 5u) {
        fprintf(stderr, "golden case %u (op %u): AVR", R.k, c->op);
        for (unsigned i = 0; i < dn && i < 9u; i++) fprintf(stderr, " %" PRId32, dev[i]);
        fprintf(stderr, ", host");
        for (unsigned i = 0; i < n; i++) fprintf(stderr, " %" PRId32, host[i]);
        fprintf(stderr, "\n");
    }
    R.g_diff += (unsigned)differs;
    R.g_tol += (unsigned)beyond;
    R.g_n++;
    R.k++;
}

/* ---- filter ---- */
static void sample_of(unsigned i, int16_t raw[6])
{
    for (unsigned j = 0; j < 6u; j++) raw[j] = motion_table[i % MOTION_N][j];
}

/* the magnetometer sample of update i of the 9-axis entry (uT Q16), from the host filter's attitude after update
 * i - 1 (both sides get these integers) */
static void mag_of(unsigned i, int32_t m[3])
{
    const imuq_quat_q16_t q = imuq_ahrs_get_quat_q16(&R.hm);
    const double w = q.w / 65536.0, x = q.x / 65536.0, y = q.y / 65536.0, z = q.z / 65536.0;
    const double deg = 3.14159265358979323846 / 180.0, dip = 65.0 * deg, off = 30.0 * deg;
    const double k = 48.0 * (i >= MAG_DIST_FROM && i < MAG_DIST_TO ? 1.5 : 1.0);
    const double e[3] = {k * cos(dip) * sin(off), k * cos(dip) * cos(off), -k * sin(dip)};
    /* body = R(q)^T e */
    const double r[3][3] = {{1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
                            {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
                            {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)}};
    for (unsigned j = 0; j < 3u; j++) {
        const double b = r[0][j] * e[0] + r[1][j] * e[1] + r[2][j] * e[2];
        m[j] = (int32_t)lround(b * 65536.0);
    }
}

static void filter_next(void)
{
    const unsigned per = SETTLE + NS;
    memset(R.raw, 0, sizeof R.raw);
    memset(R.mag, 0, sizeof R.mag);
    R.dt = 0;
    R.mdt = 0;
    if (R.step == 0u) {
        R.last_cmd = MB_F_INIT;
    } else if (R.step == 1u) {
        R.last_cmd = MB_F_NOP;
    } else {
        const unsigned s = R.step - 2u;
        R.entry = R.first + s / per;
        if (R.entry >= R.first + R.count) {
            mb_put(MB_CMD, MB_STOP);
            R.last_cmd = MB_STOP;
            return;
        }
        sample_of(s % per, R.raw);
        R.dt = s % per ? 1000u : 0u;
        R.last_cmd = entry_cmd[R.entry];
        if (R.last_cmd == MB_F_Q16_MAG && s % per != 0u && (s % per) % MAG_EVERY == 0u) {
            mag_of(s % per, R.mag);
            R.mdt = MAG_EVERY * 1000u;
        }
    }
    mb_put(MB_CMD, R.last_cmd);
    for (unsigned j = 0; j < 6u; j++) mb_put(MB_F_RAW + j, R.raw[j]);
    mb_put(MB_F_DT, (int32_t)R.dt);
    for (unsigned j = 0; j < 3u; j++) mb_put(MB_F_MAG + j, R.mag[j]);
    mb_put(MB_F_MDT, (int32_t)R.mdt);
}

typedef union { float f; int32_t i; } fbits_t;

static void filter_result(uint64_t cycles)
{
    const unsigned per = SETTLE + NS;
    const int32_t dflags = mb_get(MB_F_FLAGS);
    int32_t dq[4], hq[4];
    uint32_t hfl = 0;
    imuq_raw_t r;
    for (unsigned j = 0; j < 4u; j++) dq[j] = mb_get(MB_F_Q + j);
    if (R.last_cmd == MB_F_INIT) {
        imuq_ahrs_init_q16(&R.hq, NULL);
        imuq_ahrs_init_q16(&R.hqs, NULL);
        imuq_ahrs_init_q16(&R.hm, NULL);
        {
            const imuq_heading_settings_t hs = MB_HEADING_SETTINGS;
            imuq_heading_init_q16(&R.hh, &hs);
        }
        imuq_ahrs_init_f32(&R.hf, NULL);
        imuq_ahrs_init_f32(&R.hfs, NULL);
        R.step++;
        return;
    }
    if (R.last_cmd == MB_F_NOP) {
        R.overhead = cycles;
        R.have_overhead = 1;
        R.step++;
        return;
    }
    r = imuq_raw_from_counts(R.raw);
    {
        entry_stats_t *e = &R.st[R.entry];
        const unsigned i = (R.step - 2u) % per;
        int is_float = 0;
        switch (R.last_cmd) {
        case MB_F_Q16_RAW: {
            hfl = imuq_ahrs_update_raw_q16(&R.hq, r, R.dt);
            const imuq_quat_q16_t q = imuq_ahrs_get_quat_q16(&R.hq);
            hq[0] = q.w; hq[1] = q.x; hq[2] = q.y; hq[3] = q.z;
            break;
        }
        case MB_F_Q16: {
            hfl = imuq_ahrs_update_q16(&R.hqs, imuq_gyro_raw_to_rate25(r, IMUQ_GYRO_2000DPS),
                                       imuq_accel_raw_to_g_q16(r, IMUQ_ACCEL_16G), R.dt);
            const imuq_quat_q16_t q = imuq_ahrs_get_quat_q16(&R.hqs);
            hq[0] = q.w; hq[1] = q.x; hq[2] = q.y; hq[3] = q.z;
            break;
        }
        case MB_F_Q16_MAG: {
            imuq_vec3_q16_t m;
            imuq_quat_q16_t q;
            m.x = R.mag[0]; m.y = R.mag[1]; m.z = R.mag[2];
            hfl = imuq_ahrs_update_raw_q16(&R.hm, r, R.dt);
            if (R.mdt != 0u) (void)imuq_heading_update_q16(&R.hh, &R.hm, m, R.mdt);
            q = imuq_heading_get_quat_q16(&R.hh, &R.hm);
            hq[0] = q.w; hq[1] = q.x; hq[2] = q.y; hq[3] = q.z;
            if ((uint32_t)mb_get(MB_F_HFLAGS) != imuq_heading_get_flags_q16(&R.hh)) e->flag_diff++;
            R.hflags_seen |= imuq_heading_get_flags_q16(&R.hh);
            break;
        }
        default: {
            imuq_quat_f32_t q;
            if (R.last_cmd == MB_F_F32_RAW) {
                hfl = imuq_ahrs_update_raw_f32(&R.hf, r, R.dt);
                q = imuq_ahrs_get_quat_f32(&R.hf);
            } else {
                imuq_vec3_f32_t a;
                a.x = (float)r.ax / 2048.0f; a.y = (float)r.ay / 2048.0f; a.z = (float)r.az / 2048.0f;
                hfl = imuq_ahrs_update_f32(&R.hfs, imuq_gyro_raw_to_rads_f32(r, IMUQ_GYRO_2000DPS), a, R.dt);
                q = imuq_ahrs_get_quat_f32(&R.hfs);
            }
            {
                const float hv[4] = {q.w, q.x, q.y, q.z};
                for (unsigned j = 0; j < 4u; j++) {
                    fbits_t b;
                    b.i = dq[j];
                    const double d = fabs((double)b.f - (double)hv[j]);
                    if (d > e->max_abs) e->max_abs = d;
                    memcpy(&hq[j], &hv[j], sizeof hq[j]);
                }
            }
            is_float = 1;
            break;
        }
        }
        if (memcmp(dq, hq, sizeof dq) != 0) {
            if (!is_float && e->q_diff == 0u)
                fprintf(stderr, "%s sample %u: AVR quaternion %" PRId32 " %" PRId32 " %" PRId32 " %" PRId32
                        ", host %" PRId32 " %" PRId32 " %" PRId32 " %" PRId32 "\n", entry_name[R.entry], i,
                        dq[0], dq[1], dq[2], dq[3], hq[0], hq[1], hq[2], hq[3]);
            e->q_diff++;
        }
        if ((uint32_t)dflags != hfl) e->flag_diff++;
        if (i >= SETTLE) {
            const uint64_t c = cycles - R.overhead;
            e->sum += c;
            e->n++;
            if (c > e->worst) { e->worst = c; e->worst_at = i - SETTLE; }
        }
    }
    R.step++;
}

/* ---- the rings ---- */
static void on_gpior12(avr_t *avr, avr_io_addr_t addr, uint8_t v, void *param)
{
    (void)param;
    avr->data[addr] = v;
    if (addr == GPIOR1_ADDR) R.mb_addr = (uint16_t)((R.mb_addr & 0xFF00u) | v);
    else R.mb_addr = (uint16_t)((R.mb_addr & 0x00FFu) | ((uint16_t)v << 8)), R.announced = 1;
}

static void on_gpior0(avr_t *avr, avr_io_addr_t addr, uint8_t v, void *param)
{
    static uint64_t last_cycles;
    (void)param;
    avr->data[addr] = v;
    if (!R.announced || (uint32_t)R.mb_addr + 4u * MB_WORDS > (uint32_t)avr->ramend + 1u) {
        R.failed = 1;
        return;
    }
    switch (v) {
    case MB_RING_NEXT:
        if (R.mode == MODE_GOLDEN) golden_next(); else filter_next();
        last_cycles = 0;
        break;
    case MB_RING_START: R.t_start = avr->cycle; break;
    case MB_RING_END: last_cycles = avr->cycle - R.t_start; break;
    case MB_RING_RESULT:
        if (R.mode == MODE_GOLDEN) golden_result(); else filter_result(last_cycles);
        break;
    default: R.failed = 1; break;
    }
}

static int run(const char *elf)
{
    elf_firmware_t fw;
    memset(&fw, 0, sizeof fw);
    if (elf_read_firmware(elf, &fw) != 0) {
        fprintf(stderr, "simavr_run: cannot read %s\n", elf);
        return 2;
    }
    R.avr = avr_make_mcu_by_name(R.core);
    if (!R.avr) { fprintf(stderr, "simavr_run: simavr has no %s\n", R.core); return 2; }
    avr_init(R.avr);
    R.avr->log = LOG_ERROR;
    avr_load_firmware(R.avr, &fw);
    R.avr->frequency = AVR_HZ;
    avr_register_io_write(R.avr, GPIOR0_ADDR, on_gpior0, NULL);
    avr_register_io_write(R.avr, GPIOR1_ADDR, on_gpior12, NULL);
    avr_register_io_write(R.avr, GPIOR2_ADDR, on_gpior12, NULL);
    R.sp_min = 0xFFFFu;
    for (;;) {
        const int st = avr_run(R.avr);
        const uint16_t sp = (uint16_t)(R.avr->data[R_SPL] | (R.avr->data[R_SPH] << 8));
        if (R.avr->cycle < 32u) R.sp_top = sp;
        else if (sp < R.sp_min) R.sp_min = sp;
        if (st == cpu_Done) break;
        if (st == cpu_Crashed || R.failed) {
            fprintf(stderr, "simavr_run: the AVR program %s at cycle %" PRIu64 "\n",
                    R.failed ? "broke the mailbox protocol" : "crashed", (uint64_t)R.avr->cycle);
            return 2;
        }
        if (R.avr->cycle > MAX_CYCLES) {
            fprintf(stderr, "simavr_run: no end after %llu cycles\n", (unsigned long long)MAX_CYCLES);
            return 2;
        }
    }
    return 0;
}

int main(int argc, char **argv)
{
    int rc;
    const char *elf;
    R.core = "atmega328p";
    if (argc > 2 && strcmp(argv[1], "--core") == 0) {
        R.core = argv[2];
        argc -= 2;
        argv += 2;
    }
    elf = argc > 2 ? argv[2] : "";
    if (argc == 3 && strcmp(argv[1], "golden") == 0) {
        R.mode = MODE_GOLDEN;
    } else if ((argc == 4 || argc == 5) && strcmp(argv[1], "filter") == 0 &&
               (strcmp(argv[2], "q16") == 0 || strcmp(argv[2], "f32") == 0)) {
        R.mode = MODE_FILTER;
        R.first = strcmp(argv[2], "q16") == 0 ? 0u : FIRST_F32;
        R.count = strcmp(argv[2], "q16") == 0 ? FIRST_F32 : ENTRIES - FIRST_F32;
        elf = argv[3];
    } else {
        fprintf(stderr, "usage: simavr_run golden ELF | simavr_run filter q16|f32 ELF [JSON]\n");
        return 2;
    }
    R.digest = 2166136261u;
    rc = run(elf);
    if (rc != 0) return rc;
    if (R.mode == MODE_GOLDEN) {
        const uint32_t host = golden_digest();
        if (R.g_n != golden_case_count) {
            fprintf(stderr, "golden vectors on the ATmega328P: %u of %u cases ran\n", R.g_n, golden_case_count);
            return 2;
        }
        printf("golden vectors on the ATmega328P (simavr): %u cases, %u differ from the host build, %u beyond their "
               "tolerance; digest %08" PRIx32 " (host %08" PRIx32 ")\n",
               R.g_n, R.g_diff, R.g_tol, R.digest, host);
        return R.g_diff == 0u && R.g_tol == 0u && R.digest == host ? 0 : 1;
    }
    {
        int bad = 0;
        FILE *js = NULL;
        if (R.step != 2u + R.count * (SETTLE + NS) || !R.have_overhead) {
            fprintf(stderr, "simavr_run: the filter run ended early (step %u)\n", R.step);
            return 2;
        }
        if (argc > 4 && !(js = fopen(argv[4], "w"))) {
            fprintf(stderr, "simavr_run: cannot write %s\n", argv[4]);
            return 2;
        }
        if (js) fprintf(js, "{\"code\": \"atmega328p\", \"core\": \"%s\", \"hz\": %u, \"samples\": %u, \"settle\": %u, "
                            "\"ring_cycles\": %" PRIu64 ", \"stack_bytes\": %u, \"entries\": {",
                        R.core, AVR_HZ, NS, SETTLE, R.overhead, (unsigned)(R.sp_top - R.sp_min));
        for (unsigned e = R.first; e < R.first + R.count; e++) {
            const entry_stats_t *s = &R.st[e];
            const double mean = (double)s->sum / (double)s->n;
            const int fl = e >= FIRST_F32;
            printf("%-8s %9.1f cycles mean, %7" PRIu64 " worst (sample %u) = %6.0f us mean at 16 MHz; "
                   "%u of %u quaternions %s, %u flags differ%s",
                   entry_name[e], mean, s->worst, s->worst_at, mean / 16.0, s->q_diff, SETTLE + NS,
                   fl ? "not bit-equal to the host's" : "differ from the host's", s->flag_diff, fl ? "" : "\n");
            if (fl) printf(", largest difference %.3g\n", s->max_abs);
            if (!fl && (s->q_diff || s->flag_diff)) bad = 1;
            if (fl && (s->flag_diff || s->max_abs > 1e-3)) bad = 1;
            if (js) fprintf(js, "%s\"%s\": {\"mean\": %.1f, \"worst\": %" PRIu64 ", \"quat_differ\": %u, "
                                "\"flags_differ\": %u, \"max_abs_diff\": %.6g}",
                            e != R.first ? ", " : "", entry_name[e], mean, s->worst, s->q_diff, s->flag_diff,
                            s->max_abs);
        }
        if (R.first == 0u) {
            const int ok = (R.hflags_seen & IMUQ_HEADING_FLAG_VALID) && (R.hflags_seen & IMUQ_HEADING_FLAG_DISTURBED);
            printf("q16_mag: the heading's flags raised over the run 0x%02" PRIx32 " (%s)\n", R.hflags_seen,
                   ok ? "the field accepted, the magnet flagged" : "the field never accepted or the magnet missed");
            if (!ok) bad = 1;
        }
        printf("stack high-water mark %u B (SP from 0x%04x down to 0x%04x; %s core)\n",
               (unsigned)(R.sp_top - R.sp_min), R.sp_top, R.sp_min, R.core);
        if (js) { fprintf(js, "}}\n"); fclose(js); }
        return bad;
    }
}
