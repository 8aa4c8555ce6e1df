/* imuq wire protocol codec: CRC-16/CCITT-FALSE, COBS framing, incremental decoder, typed payloads, text lines. */
#include "imuq/frame.h"

#include <stddef.h>

/* ---- CRC-16/CCITT-FALSE, bitwise (no table: 0 bytes of RAM/flash for tables on the M0) ---------------------- */
uint16_t imuq_crc16_update(uint16_t crc, const uint8_t *data, size_t len)
{
    size_t i;
    for (i = 0; i < len; i++) {
        unsigned b;
        crc = (uint16_t)(crc ^ (uint16_t)((unsigned)data[i] << 8));
        for (b = 0; b < 8u; b++) {
            if (crc & 0x8000u) {
                crc = (uint16_t)((uint16_t)(crc << 1) ^ 0x1021u);
            } else {
                crc = (uint16_t)(crc << 1);
            }
        }
    }
    return crc;
}

uint16_t imuq_crc16(const uint8_t *data, size_t len)
{
    return imuq_crc16_update(0xFFFFu, data, len);
}

/* ---- COBS ------------------------------------------------------------------------------------------------ */
size_t imuq_cobs_encode(const uint8_t *in, size_t len, uint8_t *out, size_t cap)
{
    size_t o = 1;      /* next output position */
    size_t code_at = 0; /* where the current block's code byte goes */
    uint8_t code = 1;
    size_t i;
    if (cap < 1u) {
        return 0;
    }
    for (i = 0; i < len; i++) {
        if (in[i] != 0u) {
            if (o >= cap) {
                return 0;
            }
            out[o++] = in[i];
            code++;
        }
        if (in[i] == 0u || code == 0xFFu) {
            out[code_at] = code;
            code = 1;
            code_at = o;
            /* a full block at the very end needs no further code byte */
            if (in[i] == 0u || i + 1u < len) {
                if (o >= cap) {
                    return 0;
                }
                o++;
            }
        }
    }
    if (code_at < o) {
        out[code_at] = code;
    }
    return o;
}

size_t imuq_cobs_decode(const uint8_t *in, size_t len, uint8_t *out, size_t cap)
{
    size_t i = 0;
    size_t o = 0;
    while (i < len) {
        uint8_t code = in[i];
        size_t k;
        if (code == 0u || (size_t)code - 1u > len - i - 1u) {
            return IMUQ_COBS_ERROR;
        }
        i++;
        for (k = 1; k < code; k++) {
            if (in[i] == 0u || o >= cap) {
                return IMUQ_COBS_ERROR;
            }
            out[o++] = in[i++]; /* o < i always holds, so in-place decoding reads before it writes */
        }
        if (code != 0xFFu && i < len) {
            if (o >= cap) {
                return IMUQ_COBS_ERROR;
            }
            out[o++] = 0;
        }
    }
    return o;
}

/* ---- frames ---------------------------------------------------------------------------------------------- */
size_t imuq_frame_encode(uint8_t type, uint16_t seq, const uint8_t *payload, size_t len, uint8_t *out, size_t cap)
{
    uint8_t raw[IMUQ_FRAME_MAX_RAW];
    size_t i;
    size_t n;
    uint16_t crc;
    if (len > IMUQ_FRAME_MAX_PAYLOAD || (len > 0u && payload == NULL) || out == NULL) {
        return 0;
    }
    raw[0] = type;
    imuq_put_u16le(&raw[1], seq);
    for (i = 0; i < len; i++) {
        raw[IMUQ_FRAME_HEADER_LEN + i] = payload[i];
    }
    crc = imuq_crc16(raw, IMUQ_FRAME_HEADER_LEN + len);
    imuq_put_u16le(&raw[IMUQ_FRAME_HEADER_LEN + len], crc);
    if (cap < 2u) {
        return 0;
    }
    n = imuq_cobs_encode(raw, len + IMUQ_FRAME_OVERHEAD, out, cap - 1u);
    if (n == 0u) {
        return 0;
    }
    out[n] = 0;
    return n + 1u;
}

void imuq_decoder_init(imuq_decoder_t *d, uint8_t *buf, size_t cap)
{
    d->buf = buf;
    d->cap = (uint16_t)(cap > 0xFFFFu ? 0xFFFFu : cap);
    if (buf == NULL) {
        d->cap = 0;
    }
    d->n = 0;
    d->discard = 0;
    d->stats.bytes = 0;
    d->stats.frames = 0;
    d->stats.crc_errors = 0;
    d->stats.cobs_errors = 0;
    d->stats.short_frames = 0;
    d->stats.oversize = 0;
}

void imuq_decoder_reset(imuq_decoder_t *d)
{
    d->n = 0;
    d->discard = 0;
}

/* A delimiter arrived: decode buf[0..n) in place and check it. */
static int decoder_finish(imuq_decoder_t *d, imuq_frame_t *out)
{
    size_t n = d->n;
    size_t m;
    uint16_t crc;
    d->n = 0;
    if (d->discard) {
        d->discard = 0;
        d->stats.oversize++;
        return 0;
    }
    if (n == 0u) {
        return 0; /* empty frame (consecutive delimiters): resync filler, not an error */
    }
    m = imuq_cobs_decode(d->buf, n, d->buf, d->cap);
    if (m == IMUQ_COBS_ERROR) {
        d->stats.cobs_errors++;
        return 0;
    }
    if (m < IMUQ_FRAME_OVERHEAD) {
        d->stats.short_frames++;
        return 0;
    }
    if (m > IMUQ_FRAME_MAX_RAW) {
        d->stats.oversize++;
        return 0;
    }
    crc = imuq_crc16(d->buf, m - IMUQ_FRAME_CRC_LEN);
    if (crc != imuq_get_u16le(&d->buf[m - IMUQ_FRAME_CRC_LEN])) {
        d->stats.crc_errors++;
        return 0;
    }
    d->stats.frames++;
    out->type = d->buf[0];
    out->seq = imuq_get_u16le(&d->buf[1]);
    out->len = (uint16_t)(m - IMUQ_FRAME_OVERHEAD);
    out->payload = &d->buf[IMUQ_FRAME_HEADER_LEN];
    return 1;
}

int imuq_decoder_push(imuq_decoder_t *d, uint8_t byte, imuq_frame_t *out)
{
    d->stats.bytes++;
    if (byte == 0u) {
        return decoder_finish(d, out);
    }
    if (d->discard) {
        return 0;
    }
    if (d->n >= d->cap) {
        d->discard = 1;
        return 0;
    }
    d->buf[d->n++] = byte;
    return 0;
}

size_t imuq_decoder_feed(imuq_decoder_t *d, const uint8_t *data, size_t len, imuq_frame_t *out, int *got)
{
    size_t i;
    *got = 0;
    for (i = 0; i < len; i++) {
        if (imuq_decoder_push(d, data[i], out)) {
            *got = 1;
            return i + 1u;
        }
    }
    return len;
}

/* ---- little-endian fields -------------------------------------------------------------------------------- */
void imuq_put_u16le(uint8_t *p, uint16_t v)
{
    p[0] = (uint8_t)(v & 0xFFu);
    p[1] = (uint8_t)(v >> 8);
}

void imuq_put_u32le(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)(v & 0xFFu);
    p[1] = (uint8_t)((v >> 8) & 0xFFu);
    p[2] = (uint8_t)((v >> 16) & 0xFFu);
    p[3] = (uint8_t)(v >> 24);
}

uint16_t imuq_get_u16le(const uint8_t *p)
{
    return (uint16_t)((unsigned)p[0] | ((unsigned)p[1] << 8));
}

uint32_t imuq_get_u32le(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

/* Two's complement conversions without implementation-defined casts of out-of-range values. */
static uint32_t u32_of_i32(int32_t v)
{
    return (uint32_t)v; /* well defined: modulo 2^32 */
}

static int32_t i32_of_u32(uint32_t u)
{
    if (u <= 0x7FFFFFFFu) {
        return (int32_t)u;
    }
    return -(int32_t)(0xFFFFFFFFu - u) - 1;
}

static uint16_t u16_of_i16(int16_t v)
{
    return (uint16_t)v; /* well defined: modulo 2^16 */
}

static int16_t i16_of_u16(uint16_t u)
{
    if (u <= 0x7FFFu) {
        return (int16_t)u;
    }
    return (int16_t)(-(int32_t)(0xFFFFu - u) - 1);
}

static void put_i32(uint8_t *p, int32_t v)
{
    imuq_put_u32le(p, u32_of_i32(v));
}

static int32_t get_i32(const uint8_t *p)
{
    return i32_of_u32(imuq_get_u32le(p));
}

static void put_i16(uint8_t *p, int16_t v)
{
    imuq_put_u16le(p, u16_of_i16(v));
}

static int16_t get_i16(const uint8_t *p)
{
    return i16_of_u16(imuq_get_u16le(p));
}

/* the bytes of member m of the struct *p (of type T) */
#define AT(p, T, m) ((const unsigned char *)(p) + offsetof(T, m))
/* n consecutive 32-bit members of a struct from the first's bytes b (AT: the struct's address + offsetof; unsigned
 * or two's complement int32: the same bytes), little-endian (one loop, flash) */
static void put_words(uint8_t *out, const unsigned char *b, unsigned n)
{
    unsigned i;
    for (i = 0; i < n; i++) {
        imuq_put_u32le(&out[4u * i], *(const uint32_t *)(const void *)(b + 4u * i));
    }
}
/* the runs put_words takes are without padding */
typedef char imuq_status_runs_check[(offsetof(imuq_status_t, gyro_bias) - offsetof(imuq_status_t, t_us) == 16u &&
                                     offsetof(imuq_status_t, gyro_bias.z) - offsetof(imuq_status_t, t_us) == 24u &&
                                     offsetof(imuq_losses_t, missed_samples) == 20u &&
                                     offsetof(imuq_status_t, mag_cal) - offsetof(imuq_status_t, mag_samples) == 16u &&
                                     sizeof(int32_t) == 4u)
                                        ? 1
                                        : -1];

/* n consecutive 16-bit members (int16_t) from the first's bytes b, little-endian */
static void put_halves(uint8_t *out, const unsigned char *b, unsigned n)
{
    unsigned i;
    for (i = 0; i < n; i++) {
        put_i16(&out[2u * i], *(const int16_t *)(const void *)(b + 2u * i));
    }
}
typedef char imuq_raw_hello_runs_check[(offsetof(imuq_raw_sample_t, mz) - offsetof(imuq_raw_sample_t, ax) == 16u &&
                                        offsetof(imuq_hello_t, arith) - offsetof(imuq_hello_t, protocol_version) == 7u &&
                                        offsetof(imuq_orientation_t, q.z) - offsetof(imuq_orientation_t, t_us) == 16u)
                                           ? 1
                                           : -1];

/* ---- typed payloads -------------------------------------------------------------------------------------- */
size_t imuq_pack_hello(const imuq_hello_t *h, uint8_t *out, size_t cap)
{
    size_t blen = h->board_len > IMUQ_BOARD_NAME_MAX ? IMUQ_BOARD_NAME_MAX : h->board_len;
    size_t i;
    if (cap < IMUQ_HELLO_LEN + blen + (h->has_mag_info ? IMUQ_HELLO_MAG_LEN : 0u)) {
        return 0;
    }
    for (i = 0; i < 8u; i++) { /* protocol_version .. arith */
        out[i] = AT(h, imuq_hello_t, protocol_version)[i];
    }
    imuq_put_u16le(&out[8], h->sample_rate_hz);
    imuq_put_u16le(&out[10], h->output_rate_hz);
    imuq_put_u16le(&out[12], h->frame_mask);
    out[14] = h->reason;
    out[15] = (uint8_t)blen;
    for (i = 0; i < blen; i++) {
        out[IMUQ_HELLO_LEN + i] = (uint8_t)h->board[i];
    }
    if (h->has_mag_info) {
        uint8_t *m = &out[IMUQ_HELLO_LEN + blen];
        m[0] = h->mag_chip;
        m[1] = h->mag_id;
        imuq_put_u16le(&m[2], h->mag_rate_hz);
        imuq_put_u16le(&m[4], h->mag_num);
        imuq_put_u16le(&m[6], h->mag_den);
        put_words(&m[8], AT(h, imuq_hello_t, mag_cal), 12u);
        return IMUQ_HELLO_LEN + blen + IMUQ_HELLO_MAG_LEN;
    }
    return IMUQ_HELLO_LEN + blen;
}

int imuq_unpack_hello(const uint8_t *p, size_t len, imuq_hello_t *h)
{
    size_t i;
    size_t blen;
    if (len < IMUQ_HELLO_LEN) {
        return -1;
    }
    blen = p[15];
    if (blen > IMUQ_BOARD_NAME_MAX || IMUQ_HELLO_LEN + blen > len) {
        return -1;
    }
    {
        /* every byte, padding included: a struct unpacked twice from the same bytes compares equal */
        unsigned char *z = (unsigned char *)h;
        for (i = 0; i < sizeof *h; i++) {
            z[i] = 0;
        }
    }
    if (len >= IMUQ_HELLO_LEN + blen + IMUQ_HELLO_MAG_LEN) {
        const uint8_t *m = &p[IMUQ_HELLO_LEN + blen];
        h->has_mag_info = 1u;
        h->mag_chip = m[0];
        h->mag_id = m[1];
        h->mag_rate_hz = imuq_get_u16le(&m[2]);
        h->mag_num = imuq_get_u16le(&m[4]);
        h->mag_den = imuq_get_u16le(&m[6]);
        for (i = 0; i < 12u; i++) {
            h->mag_cal[i] = get_i32(&m[8u + 4u * i]);
        }
    }
    h->protocol_version = p[0];
    h->fw_major = p[1];
    h->fw_minor = p[2];
    h->fw_patch = p[3];
    h->sensor_id = p[4];
    h->gyro_range = p[5];
    h->accel_range = p[6];
    h->arith = p[7];
    h->sample_rate_hz = imuq_get_u16le(&p[8]);
    h->output_rate_hz = imuq_get_u16le(&p[10]);
    h->frame_mask = imuq_get_u16le(&p[12]);
    h->reason = p[14];
    h->board_len = (uint8_t)blen;
    for (i = 0; i < IMUQ_BOARD_NAME_MAX; i++) {
        h->board[i] = (char)(i < blen ? p[IMUQ_HELLO_LEN + i] : 0u);
    }
    return 0;
}

size_t imuq_pack_orientation(const imuq_orientation_t *o, uint8_t *out, size_t cap)
{
    if (cap < IMUQ_ORIENTATION_LEN) {
        return 0;
    }
    put_words(out, AT(o, imuq_orientation_t, t_us), 5u); /* t_us, q */
    imuq_put_u16le(&out[20], o->flags);
    return IMUQ_ORIENTATION_LEN;
}

int imuq_unpack_orientation(const uint8_t *p, size_t len, imuq_orientation_t *o)
{
    if (len < IMUQ_ORIENTATION_LEN) {
        return -1;
    }
    o->t_us = imuq_get_u32le(&p[0]);
    o->q.w = get_i32(&p[4]);
    o->q.x = get_i32(&p[8]);
    o->q.y = get_i32(&p[12]);
    o->q.z = get_i32(&p[16]);
    o->flags = imuq_get_u16le(&p[20]);
    return 0;
}

size_t imuq_pack_raw(const imuq_raw_sample_t *r, uint8_t *out, size_t cap)
{
    if (cap < (r->has_mag ? IMUQ_RAW_MAG_LEN : IMUQ_RAW_LEN)) {
        return 0;
    }
    imuq_put_u32le(&out[0], r->t_us);
    put_halves(&out[4], AT(r, imuq_raw_sample_t, ax), r->has_mag ? 9u : 6u); /* ax .. gz (mx .. mz) */
    if (r->has_mag) {
        out[22] = r->mag_flags;
        return IMUQ_RAW_MAG_LEN;
    }
    return IMUQ_RAW_LEN;
}

int imuq_unpack_raw(const uint8_t *p, size_t len, imuq_raw_sample_t *r)
{
    if (len < IMUQ_RAW_LEN) {
        return -1;
    }
    r->t_us = imuq_get_u32le(&p[0]);
    r->ax = get_i16(&p[4]);
    r->ay = get_i16(&p[6]);
    r->az = get_i16(&p[8]);
    r->gx = get_i16(&p[10]);
    r->gy = get_i16(&p[12]);
    r->gz = get_i16(&p[14]);
    r->has_mag = len >= IMUQ_RAW_MAG_LEN ? 1u : 0u;
    r->mx = r->has_mag ? get_i16(&p[16]) : 0;
    r->my = r->has_mag ? get_i16(&p[18]) : 0;
    r->mz = r->has_mag ? get_i16(&p[20]) : 0;
    r->mag_flags = r->has_mag ? p[22] : 0u;
    return 0;
}

size_t imuq_pack_status(const imuq_status_t *s, uint8_t *out, size_t cap)
{
    size_t len = s->has_losses ? (s->has_mag ? IMUQ_STATUS_MAG_LEN : IMUQ_STATUS_LEN) : IMUQ_STATUS_V1_LEN;
    if (cap < len) {
        return 0;
    }
    put_words(out, AT(s, imuq_status_t, t_us), 7u); /* t_us .. samples, gyro_bias */
    imuq_put_u16le(&out[28], s->filter_flags);
    out[30] = s->sensor;
    out[31] = s->state;
    if (s->has_losses) {
        put_words(&out[32], AT(s, imuq_status_t, losses), 6u);
        if (s->has_mag) {
            out[56] = s->mag_sensor;
            out[57] = 0;
            imuq_put_u16le(&out[58], s->heading_flags);
            put_words(&out[60], AT(s, imuq_status_t, mag_samples), 16u); /* the counters, mag_cal */
        }
    }
    return len;
}

int imuq_unpack_status(const uint8_t *p, size_t len, imuq_status_t *s)
{
    unsigned i;
    if (len < IMUQ_STATUS_V1_LEN) {
        return -1;
    }
    s->t_us = imuq_get_u32le(&p[0]);
    s->dropped_frames = imuq_get_u32le(&p[4]);
    s->i2c_errors = imuq_get_u32le(&p[8]);
    s->samples = imuq_get_u32le(&p[12]);
    s->gyro_bias.x = get_i32(&p[16]);
    s->gyro_bias.y = get_i32(&p[20]);
    s->gyro_bias.z = get_i32(&p[24]);
    s->filter_flags = imuq_get_u16le(&p[28]);
    s->sensor = p[30];
    s->state = p[31];
    s->has_losses = len >= IMUQ_STATUS_LEN ? 1u : 0u;
    s->losses.rx_overruns = s->has_losses ? imuq_get_u32le(&p[32]) : 0u;
    s->losses.cmd_errors = s->has_losses ? imuq_get_u32le(&p[36]) : 0u;
    s->losses.cmd_oversize = s->has_losses ? imuq_get_u32le(&p[40]) : 0u;
    s->losses.cmd_dropped = s->has_losses ? imuq_get_u32le(&p[44]) : 0u;
    s->losses.cmd_received = s->has_losses ? imuq_get_u32le(&p[48]) : 0u;
    s->losses.missed_samples = s->has_losses ? imuq_get_u32le(&p[52]) : 0u;
    s->has_mag = len >= IMUQ_STATUS_MAG_LEN ? 1u : 0u;
    s->mag_sensor = s->has_mag ? p[56] : 0u;
    s->heading_flags = s->has_mag ? imuq_get_u16le(&p[58]) : 0u;
    s->mag_samples = s->has_mag ? imuq_get_u32le(&p[60]) : 0u;
    s->mag_overflows = s->has_mag ? imuq_get_u32le(&p[64]) : 0u;
    s->mag_skipped = s->has_mag ? imuq_get_u32le(&p[68]) : 0u;
    s->mag_errors = s->has_mag ? imuq_get_u32le(&p[72]) : 0u;
    for (i = 0; i < 12u; i++) {
        s->mag_cal[i] = s->has_mag ? get_i32(&p[76u + 4u * i]) : 0;
    }
    return 0;
}

size_t imuq_pack_ack(const imuq_ack_t *a, uint8_t *out, size_t cap)
{
    if (cap < IMUQ_ACK_LEN) {
        return 0;
    }
    out[0] = a->cmd_type;
    out[1] = a->result;
    imuq_put_u16le(&out[2], a->cmd_seq);
    return IMUQ_ACK_LEN;
}

int imuq_unpack_ack(const uint8_t *p, size_t len, imuq_ack_t *a)
{
    if (len < IMUQ_ACK_LEN) {
        return -1;
    }
    a->cmd_type = p[0];
    a->result = p[1];
    a->cmd_seq = imuq_get_u16le(&p[2]);
    return 0;
}

size_t imuq_pack_magcal_part(const imuq_magcal_part_t *c, uint8_t *out, size_t cap)
{
    if (cap < IMUQ_SET_MAGCAL_LEN) {
        return 0;
    }
    out[0] = c->part;
    put_i32(&out[1], c->v[0]);
    put_i32(&out[5], c->v[1]);
    put_i32(&out[9], c->v[2]);
    return IMUQ_SET_MAGCAL_LEN;
}

int imuq_unpack_magcal_part(const uint8_t *p, size_t len, imuq_magcal_part_t *c)
{
    if (len < IMUQ_SET_MAGCAL_LEN || p[0] >= IMUQ_MAGCAL_PARTS) {
        return -1;
    }
    c->part = p[0];
    c->v[0] = get_i32(&p[1]);
    c->v[1] = get_i32(&p[5]);
    c->v[2] = get_i32(&p[9]);
    return 0;
}

size_t imuq_pack_u16(uint16_t v, uint8_t *out, size_t cap)
{
    if (cap < 2u) {
        return 0;
    }
    imuq_put_u16le(out, v);
    return 2;
}

int imuq_unpack_u16(const uint8_t *p, size_t len, uint16_t *v)
{
    if (len < 2u) {
        return -1;
    }
    *v = imuq_get_u16le(p);
    return 0;
}

size_t imuq_pack_u8(uint8_t v, uint8_t *out, size_t cap)
{
    if (cap < 1u) {
        return 0;
    }
    out[0] = v;
    return 1;
}

int imuq_unpack_u8(const uint8_t *p, size_t len, uint8_t *v)
{
    if (len < 1u) {
        return -1;
    }
    *v = p[0];
    return 0;
}

/* ---- plain-text mode ------------------------------------------------------------------------------------- */
/* Writes the decimal digits of u (no sign) at out[pos..]; returns the new position, or 0 if it does not fit. */
static size_t put_uint(char *out, size_t cap, size_t pos, uint32_t u, unsigned min_digits)
{
    char tmp[10];
    unsigned nd = 0;
    do {
        tmp[nd++] = (char)('0' + (int)(u % 10u));
        u /= 10u;
    } while (u != 0u);
    while (nd < min_digits) {
        tmp[nd++] = '0';
    }
    if (pos + nd > cap) {
        return 0;
    }
    while (nd > 0u) {
        out[pos++] = tmp[--nd];
    }
    return pos;
}

static size_t put_char(char *out, size_t cap, size_t pos, char c)
{
    if (pos >= cap) {
        return 0;
    }
    out[pos] = c;
    return pos + 1u;
}

/* Appends v at out[pos..]; 0 on overflow. */
static size_t put_q16(char *out, size_t cap, size_t pos, imuq_q16_t v)
{
    uint32_t mag = v < 0 ? 0u - (uint32_t)v : (uint32_t)v;
    uint32_t ip = mag >> 16;
    uint32_t frac = mag & 0xFFFFu;
    /* frac / 65536 * 10^6 = frac * 15625 / 1024 (exact); frac * 15625 < 2^30, + 512 rounds ties away from 0 */
    uint32_t micro = (frac * 15625u + 512u) >> 10;
    if (micro >= 1000000u) {
        micro -= 1000000u;
        ip += 1u;
    }
    if (v < 0) {
        pos = put_char(out, cap, pos, '-');
        if (pos == 0u) {
            return 0;
        }
    }
    pos = put_uint(out, cap, pos, ip, 1);
    if (pos == 0u) {
        return 0;
    }
    pos = put_char(out, cap, pos, '.');
    if (pos == 0u) {
        return 0;
    }
    return put_uint(out, cap, pos, micro, 6);
}

size_t imuq_format_q16(imuq_q16_t v, char *out, size_t cap)
{
    return put_q16(out, cap, 0, v);
}

/* Appends ",<v>" */
static size_t put_field_q16(char *out, size_t cap, size_t pos, imuq_q16_t v)
{
    if (pos == 0u) {
        return 0;
    }
    pos = put_char(out, cap, pos, ',');
    return pos == 0u ? 0 : put_q16(out, cap, pos, v);
}

size_t imuq_format_u32(uint32_t v, char *out, size_t cap)
{
    return put_uint(out, cap, 0, v, 1);
}

size_t imuq_format_i32(int32_t v, char *out, size_t cap)
{
    size_t n;
    if (v >= 0) {
        return put_uint(out, cap, 0, (uint32_t)v, 1);
    }
    if (cap < 2u) {
        return 0;
    }
    n = put_uint(out + 1, cap - 1u, 0, 0u - (uint32_t)v, 1); /* the digits first: nothing written if they do not fit */
    if (n == 0u) {
        return 0;
    }
    out[0] = '-';
    return n + 1u;
}

size_t imuq_format_hex8(uint8_t v, char *out, size_t cap)
{
    static const char hex[] = "0123456789abcdef";
    if (cap < 4u) {
        return 0;
    }
    out[0] = '0';
    out[1] = 'x';
    out[2] = hex[v >> 4];
    out[3] = hex[v & 0xFu];
    return 4;
}

static size_t put_field_int(char *out, size_t cap, size_t pos, int32_t v)
{
    size_t n;
    if (pos == 0u) {
        return 0;
    }
    pos = put_char(out, cap, pos, ',');
    if (pos == 0u) {
        return 0;
    }
    n = imuq_format_i32(v, out + pos, cap - pos);
    return n == 0u ? 0 : pos + n;
}

/* Appends "\r\n" and a NUL (not counted). */
static size_t put_eol(char *out, size_t cap, size_t pos)
{
    if (pos == 0u || pos + 3u > cap) {
        return 0;
    }
    out[pos++] = '\r';
    out[pos++] = '\n';
    out[pos] = '\0';
    return pos;
}

/* "<tag>,<t_us>" at out[0..]; 0 on overflow */
static size_t put_head(char *out, size_t cap, char tag, uint32_t t_us)
{
    size_t pos = put_char(out, cap, 0, tag);
    if (pos == 0u) {
        return 0;
    }
    pos = put_char(out, cap, pos, ',');
    return pos == 0u ? 0 : put_uint(out, cap, pos, t_us, 1);
}

size_t imuq_text_orientation(const imuq_orientation_t *o, char *out, size_t cap)
{
    const int32_t q[4] = {o->q.w, o->q.x, o->q.y, o->q.z};
    size_t pos = put_head(out, cap, 'Q', o->t_us);
    unsigned i;
    for (i = 0; i < 4u; i++) {
        pos = put_field_q16(out, cap, pos, q[i]);
    }
    return put_eol(out, cap, pos);
}

size_t imuq_text_raw(const imuq_raw_sample_t *r, char *out, size_t cap)
{
    const int16_t c[6] = {r->ax, r->ay, r->az, r->gx, r->gy, r->gz};
    size_t pos = put_head(out, cap, 'R', r->t_us);
    unsigned i;
    for (i = 0; i < 6u; i++) {
        pos = put_field_int(out, cap, pos, c[i]);
    }
    return put_eol(out, cap, pos);
}
