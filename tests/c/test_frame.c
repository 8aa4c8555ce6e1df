/* Tests of the wire protocol codec (frame.h): CRC, COBS edge cases, frames, the incremental decoder, payloads,
 * text lines, and a fixed-seed fuzz loop over random and corrupted streams. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "imuq/frame.h"

#define TEST_RNG_SEED 0x12345678u
#include "test_rng.h"
static uint32_t rnd_below(uint32_t n)
{
    return n == 0u ? 0u : rnd() % n;
}

/* ---- CRC ---- */
static void test_crc_check_value(void **state)
{
    const uint8_t check[] = "123456789";
    uint16_t c;
    (void)state;
    assert_int_equal(imuq_crc16(check, 9), 0x29B1);
    assert_int_equal(imuq_crc16(check, 0), 0xFFFF);
    c = imuq_crc16_update(0xFFFFu, check, 4);
    c = imuq_crc16_update(c, check + 4, 5);
    assert_int_equal(c, 0x29B1);
    /* appending the CRC big-endian gives residue 0 for a non-reflected CRC with xorout 0 */
    {
        uint8_t b[11];
        memcpy(b, check, 9);
        b[9] = 0x29;
        b[10] = 0xB1;
        assert_int_equal(imuq_crc16(b, 11), 0);
    }
}

/* ---- COBS ---- */
typedef struct {
    size_t n;
    const uint8_t *in;
    size_t m;
    const uint8_t *out;
} cobs_vec_t;

static void check_cobs(const uint8_t *in, size_t n, const uint8_t *want, size_t m)
{
    uint8_t enc[700];
    uint8_t dec[700];
    size_t e = imuq_cobs_encode(in, n, enc, sizeof enc);
    assert_int_equal(e, m);
    assert_memory_equal(enc, want, m);
    assert_int_equal(imuq_cobs_decode(enc, e, dec, sizeof dec), n);
    if (n) {
        assert_memory_equal(dec, in, n);
    }
}

static void test_cobs_vectors(void **state)
{
    static const uint8_t a0[] = {0x00}, e0[] = {0x01, 0x01};
    static const uint8_t a1[] = {0x00, 0x00}, e1[] = {0x01, 0x01, 0x01};
    static const uint8_t a2[] = {0x00, 0x11, 0x00}, e2[] = {0x01, 0x02, 0x11, 0x01};
    static const uint8_t a3[] = {0x11, 0x22, 0x00, 0x33}, e3[] = {0x03, 0x11, 0x22, 0x02, 0x33};
    static const uint8_t a4[] = {0x11, 0x22, 0x33, 0x44}, e4[] = {0x05, 0x11, 0x22, 0x33, 0x44};
    static const uint8_t a5[] = {0x11, 0x00, 0x00, 0x00}, e5[] = {0x02, 0x11, 0x01, 0x01, 0x01};
    static const uint8_t e_empty[] = {0x01};
    uint8_t in[300], want[300];
    size_t i;
    (void)state;
    check_cobs(NULL, 0, e_empty, 1);
    check_cobs(a0, sizeof a0, e0, sizeof e0);
    check_cobs(a1, sizeof a1, e1, sizeof e1);
    check_cobs(a2, sizeof a2, e2, sizeof e2);
    check_cobs(a3, sizeof a3, e3, sizeof e3);
    check_cobs(a4, sizeof a4, e4, sizeof e4);
    check_cobs(a5, sizeof a5, e5, sizeof e5);
    /* 01..FE (254 bytes, one full block) -> FF 01..FE, no trailing code byte */
    for (i = 0; i < 254; i++) {
        in[i] = (uint8_t)(i + 1);
        want[i + 1] = (uint8_t)(i + 1);
    }
    want[0] = 0xFF;
    check_cobs(in, 254, want, 255);
    /* 00..FE (255 bytes) -> 01 FF 01..FE */
    for (i = 0; i < 255; i++) {
        in[i] = (uint8_t)i;
    }
    want[0] = 0x01;
    want[1] = 0xFF;
    for (i = 1; i < 255; i++) {
        want[i + 1] = (uint8_t)i;
    }
    check_cobs(in, 255, want, 256);
    /* 01..FF (255 bytes) -> FF 01..FE 02 FF */
    for (i = 0; i < 255; i++) {
        in[i] = (uint8_t)(i + 1);
    }
    want[0] = 0xFF;
    for (i = 0; i < 254; i++) {
        want[i + 1] = (uint8_t)(i + 1);
    }
    want[255] = 0x02;
    want[256] = 0xFF;
    check_cobs(in, 255, want, 257);
    /* 02..FF 00 (255 bytes) -> FF 02..FF 01 01 */
    for (i = 0; i < 254; i++) {
        in[i] = (uint8_t)(i + 2);
        want[i + 1] = (uint8_t)(i + 2);
    }
    in[254] = 0;
    want[0] = 0xFF;
    want[255] = 0x01;
    want[256] = 0x01;
    check_cobs(in, 255, want, 257);
    /* 03..FF 00 01 (255 bytes) -> FE 03..FF 02 01 */
    for (i = 0; i < 253; i++) {
        in[i] = (uint8_t)(i + 3);
        want[i + 1] = (uint8_t)(i + 3);
    }
    in[253] = 0;
    in[254] = 1;
    want[0] = 0xFE;
    want[254] = 0x02;
    want[255] = 0x01;
    check_cobs(in, 255, want, 256);
}

/* Round trip for every length 0..600 with zero-free runs around the 254-byte block size. */
static void test_cobs_roundtrip_runs(void **state)
{
    static uint8_t in[600], enc[700], dec[700];
    size_t n;
    int kind;
    (void)state;
    for (kind = 0; kind < 4; kind++) {
        for (n = 0; n <= 600; n++) {
            size_t i, e, d;
            for (i = 0; i < n; i++) {
                switch (kind) {
                case 0: in[i] = 0xAA; break;                                   /* no zeros at all */
                case 1: in[i] = (uint8_t)(rnd() & 0xFFu); break;               /* random */
                case 2: in[i] = (uint8_t)((i % 255u) == 254u ? 0u : 0x55u); break; /* zero after 254 */
                default: in[i] = (uint8_t)(rnd_below(8) == 0 ? 0u : 1u + rnd_below(255)); break;
                }
            }
            e = imuq_cobs_encode(in, n, enc, sizeof enc);
            assert_true(e >= n + 1u);
            assert_true(e <= IMUQ_COBS_MAX_ENCODED(n));
            assert_null(memchr(enc, 0, e));
            d = imuq_cobs_decode(enc, e, dec, sizeof dec);
            assert_int_equal(d, n);
            if (n) {
                assert_memory_equal(dec, in, n);
            }
            /* in-place decode gives the same */
            d = imuq_cobs_decode(enc, e, enc, e);
            assert_int_equal(d, n);
            if (n) {
                assert_memory_equal(enc, in, n);
            }
        }
    }
}

/* Encoding into every too-small capacity fails cleanly and writes nothing past cap. */
static void test_cobs_capacity(void **state)
{
    static uint8_t in[300], enc[320];
    size_t n, cap, need, i;
    (void)state;
    for (n = 250; n <= 260; n++) {
        for (i = 0; i < n; i++) {
            in[i] = (uint8_t)(i % 7u == 3u ? 0u : 0x33u + (i & 1u));
        }
        need = imuq_cobs_encode(in, n, enc, sizeof enc);
        assert_true(need > 0u);
        for (cap = 0; cap < need; cap++) {
            memset(enc, 0xEE, sizeof enc);
            assert_int_equal(imuq_cobs_encode(in, n, enc, cap), 0);
            for (i = cap; i < sizeof enc; i++) {
                assert_int_equal(enc[i], 0xEE);
            }
        }
        /* decoding into a too-small buffer is an error */
        assert_int_equal(imuq_cobs_decode(enc, imuq_cobs_encode(in, n, enc, sizeof enc), in, n - 1u),
                         IMUQ_COBS_ERROR);
    }
}

static void test_cobs_decode_errors(void **state)
{
    static const uint8_t past_end[] = {0x05, 0x11, 0x22};
    static const uint8_t zero_code[] = {0x02, 0x11, 0x00};
    static const uint8_t zero_data[] = {0x03, 0x00, 0x11};
    uint8_t out[8];
    (void)state;
    assert_int_equal(imuq_cobs_decode(past_end, sizeof past_end, out, sizeof out), IMUQ_COBS_ERROR);
    assert_int_equal(imuq_cobs_decode(zero_code, sizeof zero_code, out, sizeof out), IMUQ_COBS_ERROR);
    assert_int_equal(imuq_cobs_decode(zero_data, sizeof zero_data, out, sizeof out), IMUQ_COBS_ERROR);
    assert_int_equal(imuq_cobs_decode(past_end, 0, out, sizeof out), 0);
}

/* ---- frames and the decoder ---- */
static void test_frame_roundtrip_all_lengths(void **state)
{
    static uint8_t payload[IMUQ_FRAME_MAX_PAYLOAD + 1], wire[IMUQ_FRAME_MAX_WIRE + 8], buf[IMUQ_FRAME_MAX_ENCODED];
    imuq_decoder_t d;
    imuq_frame_t f;
    size_t len, i, n, used;
    int got;
    (void)state;
    imuq_decoder_init(&d, buf, sizeof buf);
    for (len = 0; len <= IMUQ_FRAME_MAX_PAYLOAD; len++) {
        for (i = 0; i < len; i++) {
            payload[i] = (uint8_t)(len & 1u ? 0xFFu - i : (i % 5u == 0u ? 0u : i));
        }
        n = imuq_frame_encode(IMUQ_FT_TEXT, (uint16_t)(65530u + len), payload, len, wire, sizeof wire);
        assert_true(n > 0u);
        assert_true(n <= IMUQ_FRAME_WIRE_LEN(len));
        assert_true(n <= IMUQ_FRAME_MAX_WIRE);
        assert_int_equal(wire[n - 1], 0);
        assert_null(memchr(wire, 0, n - 1));
        /* the wire length is exact for short frames */
        if (len + IMUQ_FRAME_OVERHEAD < 254u) {
            assert_int_equal(n, IMUQ_FRAME_WIRE_LEN(len));
        }
        /* too small an output buffer: 0, never a partial frame */
        assert_int_equal(imuq_frame_encode(IMUQ_FT_TEXT, 1, payload, len, wire, n - 1u), 0);
        n = imuq_frame_encode(IMUQ_FT_TEXT, (uint16_t)(65530u + len), payload, len, wire, sizeof wire);
        used = imuq_decoder_feed(&d, wire, n, &f, &got);
        assert_int_equal(used, n);
        assert_true(got);
        assert_int_equal(f.type, IMUQ_FT_TEXT);
        assert_int_equal(f.seq, (uint16_t)(65530u + len));
        assert_int_equal(f.len, len);
        if (len) {
            assert_memory_equal(f.payload, payload, len);
        }
    }
    assert_int_equal(d.stats.frames, IMUQ_FRAME_MAX_PAYLOAD + 1u);
    assert_int_equal(d.stats.crc_errors + d.stats.cobs_errors + d.stats.short_frames + d.stats.oversize, 0);
    assert_int_equal(imuq_frame_encode(1, 0, payload, IMUQ_FRAME_MAX_PAYLOAD + 1u, wire, sizeof wire), 0);
    assert_int_equal(imuq_frame_encode(1, 0, NULL, 3, wire, sizeof wire), 0);
    assert_int_equal(imuq_frame_encode(1, 0, NULL, 0, wire, sizeof wire), IMUQ_FRAME_WIRE_LEN(0));
}

/* A known frame, byte for byte (the same bytes are in docs/PROTOCOL.md). */
static void test_frame_known_bytes(void **state)
{
    static const uint8_t payload[] = {0x64, 0x00}; /* SET_RATE 100 Hz */
    static const uint8_t want[] = {0x03, 0x81, 0x07, 0x02, 0x64, 0x03, 0x4E, 0x0F, 0x00};
    uint8_t wire[32];
    uint8_t raw[7] = {0x81, 0x07, 0x00, 0x64, 0x00, 0, 0};
    uint16_t crc = imuq_crc16(raw, 5);
    size_t n;
    (void)state;
    n = imuq_frame_encode(IMUQ_FT_SET_RATE, 7, payload, 2, wire, sizeof wire);
    assert_int_equal(crc, 0x0F4E);
    assert_int_equal(n, sizeof want);
    assert_memory_equal(wire, want, sizeof want);
}

static void test_decoder_errors_counted(void **state)
{
    uint8_t buf[IMUQ_FRAME_MAX_ENCODED], wire[IMUQ_FRAME_MAX_WIRE], junk[600];
    imuq_decoder_t d;
    imuq_frame_t f;
    size_t n, i;
    int frames = 0;
    (void)state;
    imuq_decoder_init(&d, buf, sizeof buf);
    /* empty frames are not errors */
    for (i = 0; i < 5; i++) {
        assert_int_equal(imuq_decoder_push(&d, 0, &f), 0);
    }
    /* short frame: 4 decoded bytes */
    {
        static const uint8_t s[] = {0x05, 0x01, 0x02, 0x03, 0x04, 0x00};
        for (i = 0; i < sizeof s; i++) {
            frames += imuq_decoder_push(&d, s[i], &f);
        }
    }
    assert_int_equal(d.stats.short_frames, 1);
    /* COBS error: code past the delimiter */
    {
        static const uint8_t s[] = {0x09, 0x01, 0x02, 0x03, 0x04, 0x05, 0x00};
        for (i = 0; i < sizeof s; i++) {
            frames += imuq_decoder_push(&d, s[i], &f);
        }
    }
    assert_int_equal(d.stats.cobs_errors, 1);
    /* CRC error */
    n = imuq_frame_encode(IMUQ_FT_START, 3, NULL, 0, wire, sizeof wire);
    wire[2] ^= 0x10u;
    for (i = 0; i < n; i++) {
        frames += imuq_decoder_push(&d, wire[i], &f);
    }
    assert_int_equal(d.stats.crc_errors, 1);
    /* oversize: 600 nonzero bytes, then an intact frame right after the delimiter */
    memset(junk, 0x42, sizeof junk);
    for (i = 0; i < sizeof junk; i++) {
        frames += imuq_decoder_push(&d, junk[i], &f);
    }
    frames += imuq_decoder_push(&d, 0, &f);
    assert_int_equal(d.stats.oversize, 1);
    assert_int_equal(frames, 0);
    n = imuq_frame_encode(IMUQ_FT_STOP, 4, NULL, 0, wire, sizeof wire);
    for (i = 0; i < n; i++) {
        frames += imuq_decoder_push(&d, wire[i], &f);
    }
    assert_int_equal(frames, 1);
    assert_int_equal(f.type, IMUQ_FT_STOP);
    assert_int_equal(f.seq, 4);
    assert_int_equal(d.stats.frames, 1);
    /* a small caller buffer: command frames fit, longer ones count as oversize */
    {
        uint8_t small[12];
        uint8_t pl[20] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20};
        imuq_decoder_init(&d, small, sizeof small);
        n = imuq_frame_encode(IMUQ_FT_SET_RATE, 9, pl, 2, wire, sizeof wire);
        frames = 0;
        for (i = 0; i < n; i++) {
            frames += imuq_decoder_push(&d, wire[i], &f);
        }
        assert_int_equal(frames, 1);
        n = imuq_frame_encode(IMUQ_FT_TEXT, 9, pl, 20, wire, sizeof wire);
        for (i = 0; i < n; i++) {
            frames += imuq_decoder_push(&d, wire[i], &f);
        }
        assert_int_equal(frames, 1);
        assert_int_equal(d.stats.oversize, 1);
        assert_int_equal(d.stats.bytes, IMUQ_FRAME_WIRE_LEN(2) + IMUQ_FRAME_WIRE_LEN(20));
    }
    /* NULL buffer: every frame is oversize, nothing is written */
    imuq_decoder_init(&d, NULL, 100);
    n = imuq_frame_encode(IMUQ_FT_STOP, 4, NULL, 0, wire, sizeof wire);
    for (i = 0; i < n; i++) {
        assert_int_equal(imuq_decoder_push(&d, wire[i], &f), 0);
    }
    assert_int_equal(d.stats.oversize, 1);
}

/* ---- typed payloads ---- */
static void test_payload_roundtrips(void **state)
{
    uint8_t p[IMUQ_FRAME_MAX_PAYLOAD];
    size_t n;
    (void)state;
    {
        imuq_orientation_t o = {0xFEDCBA98u, {65536, -1, INT32_MIN, INT32_MAX}, 0x8001u}, r;
        static const uint8_t want[22] = {0x98, 0xBA, 0xDC, 0xFE, 0x00, 0x00, 0x01, 0x00, 0xFF, 0xFF, 0xFF,
                                         0xFF, 0x00, 0x00, 0x00, 0x80, 0xFF, 0xFF, 0xFF, 0x7F, 0x01, 0x80};
        n = imuq_pack_orientation(&o, p, sizeof p);
        assert_int_equal(n, IMUQ_ORIENTATION_LEN);
        assert_memory_equal(p, want, 22);
        assert_int_equal(imuq_unpack_orientation(p, n, &r), 0);
        assert_int_equal(r.t_us, o.t_us);
        assert_int_equal(r.q.w, o.q.w);
        assert_int_equal(r.q.x, o.q.x);
        assert_int_equal(r.q.y, o.q.y);
        assert_int_equal(r.q.z, o.q.z);
        assert_int_equal(r.flags, o.flags);
        assert_int_equal(imuq_unpack_orientation(p, n - 1u, &r), -1);
        assert_int_equal(imuq_pack_orientation(&o, p, n - 1u), 0);
    }
    {
        imuq_raw_sample_t s = {123456789u, -32768, 32767, -1, 0, 1, -2, 0, 0, 0, 0u, 0u}, r;
        n = imuq_pack_raw(&s, p, sizeof p);
        assert_int_equal(n, IMUQ_RAW_LEN);
        assert_int_equal(p[4], 0x00);
        assert_int_equal(p[5], 0x80);
        assert_int_equal(imuq_unpack_raw(p, n, &r), 0);
        assert_int_equal(r.t_us, s.t_us);
        assert_int_equal(r.ax, -32768);
        assert_int_equal(r.ay, 32767);
        assert_int_equal(r.az, -1);
        assert_int_equal(r.gx, 0);
        assert_int_equal(r.gy, 1);
        assert_int_equal(r.gz, -2);
        assert_int_equal(imuq_unpack_raw(p, n - 1u, &r), -1);
    }
    {
        imuq_status_t s = {1u, 2u, 3u, 4u, {-5, 6, INT32_MIN}, 0xABCDu, IMUQ_SENSOR_WRONG_ID,
                           IMUQ_STATE_STREAMING | IMUQ_STATE_CALIBRATING, 0u, {0u, 0u, 0u, 0u, 0u, 0u},
                           0u, 0u, 0u, 0u, 0u, 0u, 0u, {0}}, r;
        /* protocol 1 layout: 32 bytes, no loss counters */
        n = imuq_pack_status(&s, p, sizeof p);
        assert_int_equal(n, IMUQ_STATUS_V1_LEN);
        memset(&r, 0xA5, sizeof r);
        assert_int_equal(imuq_unpack_status(p, n, &r), 0);
        assert_int_equal(r.dropped_frames, 2);
        assert_int_equal(r.i2c_errors, 3);
        assert_int_equal(r.samples, 4);
        assert_int_equal(r.gyro_bias.x, -5);
        assert_int_equal(r.gyro_bias.y, 6);
        assert_int_equal(r.gyro_bias.z, INT32_MIN);
        assert_int_equal(r.filter_flags, 0xABCD);
        assert_int_equal(r.sensor, IMUQ_SENSOR_WRONG_ID);
        assert_int_equal(r.state, 3);
        assert_int_equal(r.has_losses, 0);
        assert_int_equal(r.losses.cmd_dropped, 0);
        assert_int_equal(r.losses.missed_samples, 0);
        assert_int_equal(imuq_unpack_status(p, n - 1u, &r), -1);
        /* protocol 2: the counters after the 32 bytes, which a protocol 1 reader decodes as before */
        imuq_status_t v1 = r;
        s.has_losses = 1u;
        s.losses.rx_overruns = 7u;
        s.losses.cmd_errors = 8u;
        s.losses.cmd_oversize = 9u;
        s.losses.cmd_dropped = 0xFFFFFFFFu;
        s.losses.cmd_received = 11u;
        s.losses.missed_samples = 12u;
        n = imuq_pack_status(&s, p, sizeof p);
        assert_int_equal(n, IMUQ_STATUS_LEN);
        assert_int_equal(imuq_pack_status(&s, p, IMUQ_STATUS_LEN - 1u), 0);
        assert_int_equal(imuq_unpack_status(p, n, &r), 0);
        assert_int_equal(r.has_losses, 1);
        assert_int_equal(r.losses.rx_overruns, 7);
        assert_int_equal(r.losses.cmd_errors, 8);
        assert_int_equal(r.losses.cmd_oversize, 9);
        assert_int_equal(r.losses.cmd_dropped, 0xFFFFFFFFu);
        assert_int_equal(r.losses.cmd_received, 11);
        assert_int_equal(r.losses.missed_samples, 12);
        assert_int_equal(imuq_unpack_status(p, IMUQ_STATUS_V1_LEN, &r), 0); /* a version 1 reader's view */
        assert_int_equal(r.has_losses, 0);
        assert_int_equal(r.t_us, v1.t_us);
        assert_int_equal(r.state, v1.state);
        assert_int_equal(imuq_unpack_status(p, IMUQ_STATUS_LEN - 1u, &r), 0); /* counters cut: not read */
        assert_int_equal(r.has_losses, 0);
        assert_int_equal(r.losses.rx_overruns, 0);
    }
    {
        imuq_hello_t h, r;
        memset(&h, 0, sizeof h);
        h.protocol_version = IMUQ_PROTOCOL_VERSION;
        h.fw_major = 1;
        h.fw_minor = 2;
        h.fw_patch = 3;
        h.sensor_id = 0x68;
        h.gyro_range = 3;
        h.accel_range = 3;
        h.arith = IMUQ_ARITH_Q16;
        h.sample_rate_hz = 1000;
        h.output_rate_hz = 200;
        h.frame_mask = IMUQ_SEL_ORIENTATION | IMUQ_SEL_RAW;
        h.reason = IMUQ_HELLO_BOOT;
        h.board_len = 7;
        memcpy(h.board, "qemu-m3", 7);
        n = imuq_pack_hello(&h, p, sizeof p);
        assert_int_equal(n, IMUQ_HELLO_LEN + 7u);
        assert_int_equal(imuq_unpack_hello(p, n, &r), 0);
        assert_memory_equal(&h, &r, sizeof h);
        assert_int_equal(imuq_unpack_hello(p, n - 1u, &r), -1); /* board name cut short */
        p[15] = 33;
        assert_int_equal(imuq_unpack_hello(p, sizeof p, &r), -1);
        assert_int_equal(imuq_pack_hello(&h, p, n - 1u), 0);
        h.board_len = 200; /* clamped to the maximum */
        assert_int_equal(imuq_pack_hello(&h, p, sizeof p), IMUQ_HELLO_LEN + IMUQ_BOARD_NAME_MAX);
    }
    {
        imuq_ack_t a = {IMUQ_FT_CALIBRATE, IMUQ_ACK_BUSY, 0xBEEF}, r;
        uint16_t v;
        uint8_t b;
        n = imuq_pack_ack(&a, p, sizeof p);
        assert_int_equal(n, IMUQ_ACK_LEN);
        assert_int_equal(imuq_unpack_ack(p, n, &r), 0);
        assert_memory_equal(&a, &r, sizeof a);
        assert_int_equal(imuq_unpack_ack(p, 3, &r), -1);
        assert_int_equal(imuq_pack_u16(0x1234, p, sizeof p), 2);
        assert_int_equal(p[0], 0x34);
        assert_int_equal(imuq_unpack_u16(p, 2, &v), 0);
        assert_int_equal(v, 0x1234);
        assert_int_equal(imuq_unpack_u16(p, 1, &v), -1);
        assert_int_equal(imuq_pack_u8(1, p, 1), 1);
        assert_int_equal(imuq_unpack_u8(p, 1, &b), 0);
        assert_int_equal(b, 1);
        assert_int_equal(imuq_unpack_u8(p, 0, &b), -1);
    }
}

/* ---- protocol 3: the magnetometer parts ---- */
static void test_payload_magnetometer(void **state)
{
    uint8_t p[160];
    size_t n, i;
    (void)state;
    {
        imuq_raw_sample_t s = {7u, 1, 2, 3, 4, 5, 6, -32768, 32767, -2, IMUQ_RAW_MAG_NEW | IMUQ_RAW_MAG_SKIPPED, 1u}, r;
        n = imuq_pack_raw(&s, p, sizeof p);
        assert_int_equal(n, IMUQ_RAW_MAG_LEN);
        assert_int_equal(imuq_pack_raw(&s, p, IMUQ_RAW_MAG_LEN - 1u), 0);
        assert_int_equal(p[16], 0x00);
        assert_int_equal(p[17], 0x80);
        assert_int_equal(p[22], 0x05);
        assert_int_equal(imuq_unpack_raw(p, n, &r), 0);
        assert_int_equal(r.has_mag, 1);
        assert_int_equal(r.mx, -32768);
        assert_int_equal(r.my, 32767);
        assert_int_equal(r.mz, -2);
        assert_int_equal(r.mag_flags, 5);
        assert_int_equal(imuq_unpack_raw(p, IMUQ_RAW_MAG_LEN - 1u, &r), 0); /* a version 2 reader's view */
        assert_int_equal(r.has_mag, 0);
        assert_int_equal(r.mx, 0);
        assert_int_equal(r.mag_flags, 0);
        assert_int_equal(r.gz, 6);
    }
    {
        imuq_status_t s, r;
        memset(&s, 0, sizeof s);
        s.has_losses = 1u;
        s.losses.missed_samples = 3u;
        s.has_mag = 1u;
        s.mag_sensor = IMUQ_SENSOR_NO_RESPONSE;
        s.heading_flags = 0x8001u;
        s.mag_samples = 0xFFFFFFFFu;
        s.mag_overflows = 2u;
        s.mag_skipped = 3u;
        s.mag_errors = 4u;
        for (i = 0; i < 12u; i++) {
            s.mag_cal[i] = i == 11u ? INT32_MIN : (int32_t)i * -70000;
        }
        n = imuq_pack_status(&s, p, sizeof p);
        assert_int_equal(n, IMUQ_STATUS_MAG_LEN);
        assert_int_equal(imuq_pack_status(&s, p, IMUQ_STATUS_MAG_LEN - 1u), 0);
        assert_int_equal(p[56], IMUQ_SENSOR_NO_RESPONSE);
        assert_int_equal(p[58], 0x01);
        assert_int_equal(p[59], 0x80);
        assert_int_equal(imuq_unpack_status(p, n, &r), 0);
        assert_int_equal(r.has_mag, 1);
        assert_int_equal(r.losses.missed_samples, 3);
        assert_int_equal(r.mag_sensor, IMUQ_SENSOR_NO_RESPONSE);
        assert_int_equal(r.heading_flags, 0x8001u);
        assert_int_equal(r.mag_samples, 0xFFFFFFFFu);
        assert_int_equal(r.mag_overflows, 2);
        assert_int_equal(r.mag_skipped, 3);
        assert_int_equal(r.mag_errors, 4);
        for (i = 0; i < 12u; i++) {
            assert_int_equal(r.mag_cal[i], s.mag_cal[i]);
        }
        assert_int_equal(imuq_unpack_status(p, IMUQ_STATUS_LEN, &r), 0); /* a version 2 reader's view */
        assert_int_equal(r.has_mag, 0);
        assert_int_equal(r.has_losses, 1);
        assert_int_equal(r.mag_samples, 0);
        assert_int_equal(r.mag_cal[3], 0);
        s.has_losses = 0u; /* the magnetometer part follows the counters: without them, 32 bytes */
        assert_int_equal(imuq_pack_status(&s, p, sizeof p), IMUQ_STATUS_V1_LEN);
    }
    {
        imuq_hello_t h, r;
        memset(&h, 0, sizeof h);
        h.protocol_version = IMUQ_PROTOCOL_VERSION;
        h.board_len = 7;
        memcpy(h.board, "qemu-m0", 7);
        h.has_mag_info = 1u;
        h.mag_chip = IMUQ_MAG_QMC5883L;
        h.mag_id = 0xFF;
        h.mag_rate_hz = 100;
        h.mag_num = 1;
        h.mag_den = 30;
        for (i = 0; i < 12u; i++) {
            h.mag_cal[i] = (i == 3u || i == 7u || i == 11u) ? 65536 : -(int32_t)i;
        }
        n = imuq_pack_hello(&h, p, sizeof p);
        assert_int_equal(n, IMUQ_HELLO_LEN + 7u + IMUQ_HELLO_MAG_LEN);
        assert_int_equal(imuq_pack_hello(&h, p, n - 1u), 0);
        assert_int_equal(p[IMUQ_HELLO_LEN + 7u], IMUQ_MAG_QMC5883L);
        assert_int_equal(p[IMUQ_HELLO_LEN + 7u + 6u], 30);
        memset(&r, 0x5A, sizeof r);
        assert_int_equal(imuq_unpack_hello(p, n, &r), 0);
        assert_memory_equal(&h, &r, sizeof h);
        memset(&r, 0x5A, sizeof r);
        assert_int_equal(imuq_unpack_hello(p, n - 1u, &r), 0); /* the part cut: a version 2 device's HELLO */
        assert_int_equal(r.has_mag_info, 0);
        assert_int_equal(r.mag_chip, 0);
        assert_int_equal(r.mag_cal[3], 0);
        assert_int_equal(r.board_len, 7);
    }
    {
        imuq_magcal_part_t c = {3u, {INT32_MIN, 65536, -1}}, r;
        n = imuq_pack_magcal_part(&c, p, sizeof p);
        assert_int_equal(n, IMUQ_SET_MAGCAL_LEN);
        assert_int_equal(imuq_pack_magcal_part(&c, p, IMUQ_SET_MAGCAL_LEN - 1u), 0);
        assert_int_equal(imuq_unpack_magcal_part(p, n, &r), 0);
        assert_int_equal(r.part, 3);
        assert_int_equal(r.v[0], INT32_MIN);
        assert_int_equal(r.v[1], 65536);
        assert_int_equal(r.v[2], -1);
        assert_int_equal(imuq_unpack_magcal_part(p, n - 1u, &r), -1);
        p[0] = IMUQ_MAGCAL_PARTS;
        assert_int_equal(imuq_unpack_magcal_part(p, n, &r), -1);
    }
}

/* ---- text mode ---- */
/* Reference: round(|v| * 10^6 / 65536) half away from zero, computed in 64-bit. */
static void ref_format(int32_t v, char *out)
{
    int64_t m = v < 0 ? -(int64_t)v : (int64_t)v;
    int64_t micro = (m * 2000000 + 65536) / 131072;
    sprintf(out, "%s%lld.%06lld", v < 0 ? "-" : "", (long long)(micro / 1000000), (long long)(micro % 1000000));
}

static void test_text_format(void **state)
{
    char s[IMUQ_TEXT_LINE_MAX], r[64];
    size_t n;
    int32_t v;
    static const int32_t probes[] = {0, 1, -1, 512, -512, 65535, 65536, -32768, INT32_MIN, INT32_MAX, 46341};
    static const char *const want[] = {"0.000000", "0.000015", "-0.000015", "0.007813", "-0.007813",
                                       "0.999985", "1.000000", "-0.500000", "-32768.000000",
                                       "32767.999985", "0.707108"};
    size_t i;
    (void)state;
    for (i = 0; i < sizeof probes / sizeof probes[0]; i++) {
        n = imuq_format_q16(probes[i], s, sizeof s);
        s[n] = 0;
        assert_string_equal(s, want[i]);
    }
    /* every fraction, both signs, several integer parts, against the 64-bit reference */
    for (v = 0; v < 65536 * 3; v += 1) {
        int32_t x = v + (v >= 65536 * 2 ? 30000 * 65536 : 0);
        n = imuq_format_q16(x, s, sizeof s);
        s[n] = 0;
        ref_format(x, r);
        assert_string_equal(s, r);
        n = imuq_format_q16(-x, s, sizeof s);
        s[n] = 0;
        ref_format(-x, r);
        assert_string_equal(s, r);
    }
    /* capacity */
    assert_int_equal(imuq_format_q16(INT32_MIN, s, 13), 13);
    assert_int_equal(imuq_format_q16(INT32_MIN, s, 12), 0);
    {
        imuq_orientation_t o = {4294967295u, {INT32_MIN, INT32_MIN, INT32_MIN, INT32_MIN}, 0};
        imuq_raw_sample_t rs = {4294967295u, -32768, -32768, -32768, -32768, -32768, -32768, 0, 0, 0, 0u, 0u};
        size_t cap;
        n = imuq_text_orientation(&o, s, sizeof s);
        assert_int_equal(n, strlen("Q,4294967295") + 4u * strlen(",-32768.000000") + 2u);
        assert_true(n + 1u <= IMUQ_TEXT_LINE_MAX);
        for (cap = 0; cap <= n; cap++) {
            assert_int_equal(imuq_text_orientation(&o, s, cap), 0);
        }
        n = imuq_text_raw(&rs, s, sizeof s);
        assert_true(n + 1u <= IMUQ_TEXT_LINE_MAX);
        assert_string_equal(s, "R,4294967295,-32768,-32768,-32768,-32768,-32768,-32768\r\n");
        for (cap = 0; cap <= n; cap++) {
            assert_int_equal(imuq_text_raw(&rs, s, cap), 0);
        }
    }
    {
        imuq_orientation_t o = {1234, {65536, 0, -32768, 46341}, 0};
        n = imuq_text_orientation(&o, s, sizeof s);
        assert_string_equal(s, "Q,1234,1.000000,0.000000,-0.500000,0.707108\r\n");
        assert_int_equal(n, strlen(s));
    }
}

/* imuq_format_u32 / _i32 / _hex8 (the firmware's log lines) against snprintf, at the ends of the ranges and on a
 * sweep; a buffer one short writes nothing */
static void test_format_integers(void **state)
{
    static const int32_t probes[] = {0, 1, -1, 9, 10, -10, 99, 100, 65535, -65536, 999999999, 1000000000,
                                     -1000000000, INT32_MAX, INT32_MIN, INT32_MIN + 1};
    char s[16], r[16];
    size_t n, i;
    uint32_t u;
    (void)state;
    for (i = 0; i < sizeof probes / sizeof probes[0]; i++) {
        int32_t v = probes[i];
        uint32_t uv = (uint32_t)v;
        memset(s, 'z', sizeof s);
        n = imuq_format_i32(v, s, sizeof s);
        snprintf(r, sizeof r, "%ld", (long)v);
        assert_int_equal(n, strlen(r));
        assert_memory_equal(s, r, n);
        assert_int_equal(s[n], 'z'); /* no NUL, nothing beyond */
        memset(s, 'z', sizeof s);
        assert_int_equal(imuq_format_i32(v, s, n - 1u), 0);
        assert_int_equal(s[0], 'z');
        n = imuq_format_u32(uv, s, sizeof s);
        snprintf(r, sizeof r, "%lu", (unsigned long)uv);
        assert_int_equal(n, strlen(r));
        assert_memory_equal(s, r, n);
        memset(s, 'z', sizeof s);
        assert_int_equal(imuq_format_u32(uv, s, n - 1u), 0);
        assert_int_equal(s[0], 'z');
    }
    for (u = 0; u < 4000000000u; u += 999983u) {
        n = imuq_format_u32(u, s, sizeof s);
        snprintf(r, sizeof r, "%lu", (unsigned long)u);
        assert_int_equal(n, strlen(r));
        assert_memory_equal(s, r, n);
        n = imuq_format_i32((int32_t)(u - 2000000000u), s, sizeof s);
        snprintf(r, sizeof r, "%ld", (long)(int32_t)(u - 2000000000u));
        assert_int_equal(n, strlen(r));
        assert_memory_equal(s, r, n);
    }
    for (u = 0; u < 256u; u++) {
        n = imuq_format_hex8((uint8_t)u, s, sizeof s);
        snprintf(r, sizeof r, "0x%02x", (unsigned)u);
        assert_int_equal(n, 4);
        assert_memory_equal(s, r, 4);
        memset(s, 'z', sizeof s);
        assert_int_equal(imuq_format_hex8((uint8_t)u, s, 3), 0);
        assert_int_equal(s[0], 'z');
    }
    assert_int_equal(imuq_format_u32(0, s, 0), 0);
    assert_int_equal(imuq_format_i32(0, s, 0), 0);
}

/* ---- fuzz: random streams and mutations ---- */
#define FUZZ_MAX_FRAMES 24
#define FUZZ_STREAM (FUZZ_MAX_FRAMES * IMUQ_FRAME_MAX_WIRE)

typedef struct {
    uint8_t type;
    uint16_t seq;
    uint16_t len;
    uint8_t payload[IMUQ_FRAME_MAX_PAYLOAD];
    size_t start, end; /* wire span [start, end], end = its delimiter */
} fuzz_frame_t;

static fuzz_frame_t ff[FUZZ_MAX_FRAMES];
static uint8_t orig[FUZZ_STREAM], mut[FUZZ_STREAM * 3 + 64];
static uint8_t damaged[FUZZ_STREAM];
static unsigned long fuzz_cases, fuzz_intact, fuzz_spurious, fuzz_bytes;

static void fuzz_one(void)
{
    static uint8_t buf[IMUQ_FRAME_MAX_ENCODED];
    imuq_decoder_t d;
    imuq_frame_t f;
    size_t nframes = 1u + rnd_below(FUZZ_MAX_FRAMES);
    size_t olen = 0, mlen = 0, i, k, next = 0;
    uint32_t rate = rnd_below(4) == 0 ? 0u : 1u + rnd_below(200); /* mutation probability per byte, 1/1000 units */
    for (k = 0; k < nframes; k++) {
        size_t n;
        uint32_t shape = rnd_below(4);
        ff[k].type = (uint8_t)rnd();
        ff[k].seq = (uint16_t)rnd();
        ff[k].len = (uint16_t)(shape == 0 ? rnd_below(IMUQ_FRAME_MAX_PAYLOAD + 1u) : rnd_below(40));
        for (i = 0; i < ff[k].len; i++) {
            uint32_t x = rnd();
            ff[k].payload[i] = (uint8_t)(shape == 1 ? (x & 1u ? 0u : x >> 8) : shape == 2 ? 0xFFu : x >> 8);
        }
        n = imuq_frame_encode(ff[k].type, ff[k].seq, ff[k].payload, ff[k].len, orig + olen, FUZZ_STREAM - olen);
        assert_true(n > 0u);
        ff[k].start = olen;
        ff[k].end = olen + n - 1u;
        olen += n;
    }
    /* mutate: flip, replace (incl. with 0x00), delete, insert; damaged[i] marks the original bytes hit */
    for (i = 0; i < olen; i++) {
        uint32_t r = rnd_below(1000);
        damaged[i] = 0;
        if (r < rate) {
            uint32_t op = rnd_below(5);
            damaged[i] = 1;
            if (op == 0) {
                mut[mlen++] = (uint8_t)(orig[i] ^ (1u << rnd_below(8)));
            } else if (op == 1) {
                mut[mlen++] = 0;
            } else if (op == 2) {
                /* deleted */
            } else if (op == 3) {
                size_t m = 1u + rnd_below(8);
                while (m--) {
                    mut[mlen++] = (uint8_t)rnd();
                }
                mut[mlen++] = orig[i];
            } else {
                mut[mlen++] = (uint8_t)rnd();
            }
        } else {
            mut[mlen++] = orig[i];
        }
    }
    /* expected: frames with no damage in [start, end] and an undamaged delimiter before them */
    imuq_decoder_init(&d, buf, sizeof buf);
    i = 0;
    while (i < mlen) {
        int got;
        size_t chunk = 1u + rnd_below(rnd_below(2) ? 4u : 600u);
        size_t used;
        if (chunk > mlen - i) {
            chunk = mlen - i;
        }
        used = imuq_decoder_feed(&d, mut + i, chunk, &f, &got);
        assert_true(used >= 1u && used <= chunk);
        i += used;
        if (got) {
            /* find it among the frames not yet passed; intact frames skipped over are a failure */
            size_t j;
            int matched = 0;
            for (j = next; j < nframes; j++) {
                int intact = 1;
                size_t b;
                for (b = ff[j].start; b <= ff[j].end; b++) {
                    intact &= !damaged[b];
                }
                if (j > 0u && damaged[ff[j].start - 1u]) {
                    intact = 0;
                }
                if (f.type == ff[j].type && f.seq == ff[j].seq && f.len == ff[j].len &&
                    (f.len == 0u || memcmp(f.payload, ff[j].payload, f.len) == 0)) {
                    matched = 1;
                    next = j + 1u;
                    if (intact) {
                        fuzz_intact++;
                    }
                    break;
                }
                if (intact) {
                    fail_msg("intact frame %zu of %zu skipped (case %lu)", j, nframes, fuzz_cases);
                }
            }
            if (!matched) {
                fuzz_spurious++; /* a damaged fragment that happened to pass the CRC */
            }
        }
    }
    /* every intact frame after the last delivered one must have been delivered too */
    for (k = next; k < nframes; k++) {
        int intact = 1;
        size_t b;
        for (b = ff[k].start; b <= ff[k].end; b++) {
            intact &= !damaged[b];
        }
        if (k > 0u && damaged[ff[k].start - 1u]) {
            intact = 0;
        }
        if (intact) {
            fail_msg("intact frame %zu of %zu lost at the end (case %lu)", k, nframes, fuzz_cases);
        }
    }
    assert_int_equal(d.stats.bytes, (uint32_t)mlen);
    fuzz_bytes += mlen;
    fuzz_cases++;
}

static void test_fuzz_mutated_streams(void **state)
{
    int c;
    (void)state;
    rng_state = 0xC0FFEE01u;
    for (c = 0; c < 3000; c++) {
        fuzz_one();
    }
    print_message("fuzz: %lu cases, %lu bytes, %lu intact frames recovered, %lu spurious CRC passes\n",
                  fuzz_cases, fuzz_bytes, fuzz_intact, fuzz_spurious);
    assert_true(fuzz_intact > 10000u);
    assert_true(fuzz_spurious * 1000u < fuzz_intact); /* CRC-16: expect about 2^-16 per damaged frame */
}

/* Pure random byte streams, pushed one byte at a time and in chunks: the decoder is total and its counters
 * account for every delimiter. */
static void test_fuzz_random_bytes(void **state)
{
    static uint8_t buf[IMUQ_FRAME_MAX_ENCODED], data[4096], small[16];
    imuq_decoder_t d, ds;
    imuq_frame_t f;
    int c;
    (void)state;
    rng_state = 0xBADC0DE5u;
    for (c = 0; c < 400; c++) {
        size_t n = rnd_below(sizeof data), i;
        uint32_t zeros = 0, delivered = 0;
        uint32_t density = rnd_below(64);
        imuq_decoder_init(&d, buf, sizeof buf);
        imuq_decoder_init(&ds, small, sizeof small);
        for (i = 0; i < n; i++) {
            data[i] = (uint8_t)(rnd_below(64) < density ? 0u : rnd());
        }
        for (i = 0; i < n; i++) {
            if (data[i] == 0u) {
                zeros++;
            }
            delivered += (uint32_t)imuq_decoder_push(&d, data[i], &f);
            (void)imuq_decoder_push(&ds, data[i], &f);
            if (delivered && f.len > IMUQ_FRAME_MAX_PAYLOAD) {
                fail();
            }
        }
        assert_int_equal(d.stats.bytes, n);
        assert_int_equal(d.stats.frames, delivered);
        assert_true(d.stats.frames + d.stats.crc_errors + d.stats.cobs_errors + d.stats.short_frames +
                        d.stats.oversize <= zeros);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_crc_check_value),
        cmocka_unit_test(test_payload_magnetometer),
        cmocka_unit_test(test_cobs_vectors),
        cmocka_unit_test(test_cobs_roundtrip_runs),
        cmocka_unit_test(test_cobs_capacity),
        cmocka_unit_test(test_cobs_decode_errors),
        cmocka_unit_test(test_frame_roundtrip_all_lengths),
        cmocka_unit_test(test_frame_known_bytes),
        cmocka_unit_test(test_decoder_errors_counted),
        cmocka_unit_test(test_payload_roundtrips),
        cmocka_unit_test(test_text_format),
        cmocka_unit_test(test_format_integers),
        cmocka_unit_test(test_fuzz_mutated_streams),
        cmocka_unit_test(test_fuzz_random_bytes),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
