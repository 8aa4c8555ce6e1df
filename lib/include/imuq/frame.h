/** @file
 * imuq wire protocol codec: CRC-16/CCITT-FALSE, COBS framing, incremental decoder, typed payloads, text lines.
 *
 * Contract (docs/PROTOCOL.md is the full specification and matches these constants):
 * - A frame on the wire is COBS(type u8 | seq u16 LE | payload | crc u16 LE) followed by one 0x00 delimiter.
 * - CRC is CRC-16/CCITT-FALSE: poly 0x1021, init 0xFFFF, not reflected, xorout 0x0000; check("123456789") = 0x29B1.
 *   It covers type, seq and payload (everything before it).
 * - All multi-byte fields are little-endian; signed fields are two's complement.
 * - Integer-only, freestanding, no malloc, no global state: every buffer and state struct belongs to the caller.
 * - Bad input never traps: encoders return 0 when the output does not fit, decoders return an error code or
 *   count and drop the frame.
 * - Pointers must be valid (no NULL checks) unless a function says otherwise. */
#ifndef IMUQ_FRAME_H
#define IMUQ_FRAME_H

#include <stddef.h>
#include <stdint.h>

#include "imuq/types.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Protocol version (3). Version 2: STATUS carries the device's loss counters after the 32 bytes of version 1
 * (IMUQ_STATUS_LEN); the device starts its output, and its first binary frame after text mode, with a 0x00.
 * Version 3: the magnetometer: HELLO's magnetometer part after the board name (IMUQ_HELLO_MAG_LEN: chip, scale,
 * calibration; chip IMUQ_MAG_NONE on a 6-axis board), RAW with the magnetometer counts (IMUQ_RAW_MAG_LEN, from a
 * board with a magnetometer), STATUS with the magnetometer part (IMUQ_STATUS_MAG_LEN, idem), the SET_MAGCAL
 * command. Every addition is at the end of a payload: a receiver of an older version reads what it knows and
 * ignores the rest (longer payloads are allowed since version 1). */
#define IMUQ_PROTOCOL_VERSION 3u

#define IMUQ_FRAME_HEADER_LEN 3u    /**< bytes of type + seq */
#define IMUQ_FRAME_CRC_LEN 2u       /**< bytes of the CRC */
#define IMUQ_FRAME_OVERHEAD 5u      /**< header + crc */
#define IMUQ_FRAME_MAX_PAYLOAD 250u /**< longest payload imuq_frame_encode takes and the decoder delivers */
#define IMUQ_FRAME_MAX_RAW (IMUQ_FRAME_OVERHEAD + IMUQ_FRAME_MAX_PAYLOAD) /**< 255: unencoded frame */
/** Upper bound of COBS output for n input bytes (one code byte per started 254-byte block). */
#define IMUQ_COBS_MAX_ENCODED(n) ((n) + (n) / 254u + 1u)
#define IMUQ_FRAME_MAX_ENCODED IMUQ_COBS_MAX_ENCODED(IMUQ_FRAME_MAX_RAW) /**< 257, without the delimiter */
#define IMUQ_FRAME_MAX_WIRE (IMUQ_FRAME_MAX_ENCODED + 1u)                 /**< 258, with the 0x00 delimiter */
/** Wire size of a frame with a payload of n bytes (exact when n + 5 < 254, an upper bound otherwise). */
#define IMUQ_FRAME_WIRE_LEN(n) (IMUQ_COBS_MAX_ENCODED((n) + IMUQ_FRAME_OVERHEAD) + 1u)

#define IMUQ_COBS_ERROR ((size_t)-1) /**< imuq_cobs_decode's error return (SIZE_MAX) */

/** Frame types. Device -> host have the top bit clear, host -> device have it set. */
enum {
    IMUQ_FT_HELLO = 0x01,        /**< device identity and settings (imuq_hello_t) */
    IMUQ_FT_ORIENTATION = 0x02,  /**< quaternion and flags (imuq_orientation_t) */
    IMUQ_FT_RAW = 0x03,          /**< sensor counts (imuq_raw_sample_t) */
    IMUQ_FT_STATUS = 0x04,       /**< counters, bias, state (imuq_status_t) */
    IMUQ_FT_TEXT = 0x05,         /**< log line, 0..250 bytes UTF-8, no terminator */
    IMUQ_FT_ACK = 0x06,          /**< answer to a command (imuq_ack_t) */
    IMUQ_FT_SET_RATE = 0x81,     /**< command: orientation output rate, Hz (u16) */
    IMUQ_FT_SET_FRAMES = 0x82,   /**< command: IMUQ_SEL_* mask of the streamed frames (u16) */
    IMUQ_FT_START = 0x83,        /**< command: start the periodic frames (no payload) */
    IMUQ_FT_STOP = 0x84,         /**< command: stop the periodic frames (no payload) */
    IMUQ_FT_CALIBRATE = 0x85,    /**< command: gyro bias calibration, u16 ms (0: device default) */
    IMUQ_FT_RESET = 0x86,        /**< command: reboot; a boot HELLO follows (no payload) */
    IMUQ_FT_QUERY = 0x87,        /**< command: answered by ACK, HELLO (reason query), STATUS */
    IMUQ_FT_SET_TEXT_MODE = 0x88, /**< command: 0 binary frames, 1 plain-text lines (u8) */
    IMUQ_FT_SET_MAGCAL = 0x89    /**< command: one part of the magnetometer calibration (imuq_magcal_part_t) */
};

/* Payload sizes (fixed part; receivers accept longer payloads and ignore the extra bytes). */
#define IMUQ_HELLO_LEN 16u        /**< HELLO fixed part, + board_len board name bytes */
#define IMUQ_BOARD_NAME_MAX 32u   /**< longest board name in HELLO */
#define IMUQ_ORIENTATION_LEN 22u  /**< ORIENTATION payload */
#define IMUQ_RAW_LEN 16u          /**< RAW payload */
#define IMUQ_STATUS_LEN 56u    /**< protocol 2: version 1's 32 bytes + the loss counters */
#define IMUQ_STATUS_V1_LEN 32u /**< the shortest STATUS accepted: a protocol 1 device's, without the counters */
#define IMUQ_ACK_LEN 4u           /**< ACK payload */
#define IMUQ_SET_RATE_LEN 2u      /**< SET_RATE payload (u16 Hz) */
#define IMUQ_SET_FRAMES_LEN 2u    /**< SET_FRAMES payload (u16 mask) */
#define IMUQ_CALIBRATE_LEN 2u     /**< CALIBRATE payload (u16 ms) */
#define IMUQ_SET_TEXT_MODE_LEN 1u /**< SET_TEXT_MODE payload (u8) */
#define IMUQ_HELLO_MAG_LEN 56u    /**< protocol 3: HELLO's magnetometer part, after the board name */
#define IMUQ_RAW_MAG_LEN 23u      /**< protocol 3: RAW with the magnetometer (IMUQ_RAW_LEN + 7) */
#define IMUQ_STATUS_MAG_LEN 124u  /**< protocol 3: STATUS with the magnetometer part (IMUQ_STATUS_LEN + 68) */
#define IMUQ_SET_MAGCAL_LEN 13u   /**< SET_MAGCAL payload: part u8, 3 x i32 Q16.16 */
#define IMUQ_MAGCAL_PARTS 4u      /**< SET_MAGCAL parts: 0 the offset, 1..3 the matrix rows */

/* Frame selection mask bits (SET_FRAMES, HELLO.frame_mask): which periodic frames the device streams. */
#define IMUQ_SEL_ORIENTATION 0x0001u /**< stream ORIENTATION frames */
#define IMUQ_SEL_RAW 0x0002u         /**< stream RAW frames */
#define IMUQ_SEL_STATUS 0x0004u      /**< stream STATUS frames */
#define IMUQ_SEL_TEXT 0x0008u        /**< stream TEXT frames */

/* HELLO.arith */
#define IMUQ_ARITH_Q16 0u /**< HELLO.arith: the filter runs the Q16 (integer) path */
#define IMUQ_ARITH_F32 1u /**< HELLO.arith: the filter runs the float path */
/* HELLO.reason */
#define IMUQ_HELLO_BOOT 0u  /**< sent unsolicited after reset: the sequence number restarts at 0 */
#define IMUQ_HELLO_QUERY 1u /**< answer to QUERY */
/* HELLO.mag_chip: the magnetometer the device reads */
#define IMUQ_MAG_NONE 0u     /**< HELLO.mag_chip: no magnetometer: the device runs 6-axis */
#define IMUQ_MAG_QMC5883L 1u /**< HELLO.mag_chip: QST QMC5883L at 0x0D (GY-271, GY-87) */
#define IMUQ_MAG_AK8963 2u   /**< HELLO.mag_chip: AK8963 of an MPU-9250 (bypass mode) */
/* RAW.mag_flags: what the magnetometer gave at this sample */
#define IMUQ_RAW_MAG_NEW 0x01u      /**< RAW.mag_flags: a new reading (mx..mz), given to the heading filter */
#define IMUQ_RAW_MAG_OVERFLOW 0x02u /**< RAW.mag_flags: a new reading the chip flagged out of range (clipped):
                                         not given to the filter */
#define IMUQ_RAW_MAG_SKIPPED 0x04u  /**< RAW.mag_flags: the chip overwrote a reading unread before this one */
/* STATUS.sensor */
#define IMUQ_SENSOR_OK 0u          /**< STATUS.sensor: ok */
#define IMUQ_SENSOR_NO_RESPONSE 1u /**< STATUS.sensor: no response (I2C) */
#define IMUQ_SENSOR_WRONG_ID 2u    /**< STATUS.sensor: wrong WHO_AM_I */
/** STATUS.sensor: the sensor answered but its data-ready interrupt never came (INT not wired?) */
#define IMUQ_SENSOR_NO_DATA_READY 3u
/* STATUS.state bits */
#define IMUQ_STATE_STREAMING 0x01u   /**< STATUS.state: streaming the periodic frames */
#define IMUQ_STATE_CALIBRATING 0x02u /**< STATUS.state: a bias calibration is running */
#define IMUQ_STATE_TEXT_MODE 0x04u   /**< STATUS.state: plain-text mode */
/* ACK.result */
#define IMUQ_ACK_OK 0u      /**< ACK.result: ok */
#define IMUQ_ACK_BAD_ARG 1u /**< ACK.result: bad argument */
#define IMUQ_ACK_UNKNOWN 2u /**< ACK.result: unknown command */
#define IMUQ_ACK_BUSY 3u    /**< ACK.result: busy (e.g. CALIBRATE while one runs) */

/* ---- CRC and COBS ---------------------------------------------------------------------------------------- */
/** CRC-16/CCITT-FALSE of len bytes continued from crc; start with crc = 0xFFFF, chain calls over consecutive
 * chunks (len 0 returns crc; data may then be NULL). */
uint16_t imuq_crc16_update(uint16_t crc, const uint8_t *data, size_t len);
/** CRC-16/CCITT-FALSE of len bytes: imuq_crc16_update(0xFFFF, data, len); "123456789" -> 0x29B1. */
uint16_t imuq_crc16(const uint8_t *data, size_t len);

/** COBS-encode len bytes (no delimiter written). Returns the encoded length (>= 1; 1 for len 0), 0 if it does
 * not fit in cap (out may then hold a partial encoding). in and out must not overlap. The output contains no 0x00. */
size_t imuq_cobs_encode(const uint8_t *in, size_t len, uint8_t *out, size_t cap);
/** COBS-decode len bytes (delimiter excluded). Returns the decoded length or IMUQ_COBS_ERROR (a 0x00 byte, a code
 * that runs past the end, or output longer than cap). out may equal in (in-place decoding is safe). */
size_t imuq_cobs_decode(const uint8_t *in, size_t len, uint8_t *out, size_t cap);

/* ---- frames ---------------------------------------------------------------------------------------------- */
/** Encodes one complete wire frame (COBS + trailing 0x00) into out. Returns its length, or 0 when len exceeds
 * IMUQ_FRAME_MAX_PAYLOAD, payload is NULL with len > 0, out is NULL or the frame does not fit in cap
 * (IMUQ_FRAME_WIRE_LEN(len) always suffices). payload may be NULL when len is 0. */
size_t imuq_frame_encode(uint8_t type, uint16_t seq, const uint8_t *payload, size_t len, uint8_t *out, size_t cap);

/** A decoded frame; payload points into the decoder's buffer and stays valid until the next push/feed. */
typedef struct {
    uint8_t type;           /**< frame type (IMUQ_FT_*, or any other value received) */
    uint16_t seq;           /**< sequence number */
    uint16_t len;           /**< payload length, 0..IMUQ_FRAME_MAX_PAYLOAD */
    const uint8_t *payload; /**< len payload bytes, in the decoder's buffer */
} imuq_frame_t;

/** Decoder counters; every byte pushed ends up in exactly one delivered frame, one counted error, or an empty
 * frame (consecutive 0x00). All counters wrap modulo 2^32. */
typedef struct {
    uint32_t bytes;        /**< bytes pushed */
    uint32_t frames;       /**< valid frames delivered */
    uint32_t crc_errors;   /**< COBS-valid, long enough, CRC mismatch */
    uint32_t cobs_errors;  /**< invalid COBS (a code byte pointing past the delimiter) */
    uint32_t short_frames; /**< decoded to fewer than 5 bytes (header + crc) */
    uint32_t oversize;     /**< more bytes before a delimiter than the buffer holds, or payload > MAX_PAYLOAD */
} imuq_decoder_stats_t;

/** Incremental decoder. The caller provides the buffer (IMUQ_FRAME_MAX_ENCODED bytes take every legal frame;
 * a device that only receives short commands may give less, longer frames then count as oversize). */
typedef struct {
    uint8_t *buf;     /**< caller storage for one encoded frame (decoded in place) */
    uint16_t cap;     /**< usable bytes of buf (0 when buf is NULL) */
    uint16_t n;       /**< encoded bytes collected since the last delimiter */
    uint8_t discard;  /**< 1: the current frame overflowed, skip to the next delimiter */
    imuq_decoder_stats_t stats; /**< counters since imuq_decoder_init */
} imuq_decoder_t;

/** buf/cap: caller storage (cap is clamped to 65535; buf NULL gives cap 0: every frame then counts as oversize).
 * Resets counters. */
void imuq_decoder_init(imuq_decoder_t *d, uint8_t *buf, size_t cap);
/** Forgets a partially received frame (counters stay). */
void imuq_decoder_reset(imuq_decoder_t *d);
/** Pushes one byte; returns 1 and fills *out when it completes a valid frame, else 0 (*out untouched). Total: any
 * byte accepted. */
int imuq_decoder_push(imuq_decoder_t *d, uint8_t byte, imuq_frame_t *out);
/** Pushes up to len bytes, stopping right after the first byte that completes a valid frame. Returns the number
 * of bytes consumed; *got is 1 if *out holds a frame, else 0. Call again with the rest of the chunk. */
size_t imuq_decoder_feed(imuq_decoder_t *d, const uint8_t *data, size_t len, imuq_frame_t *out, int *got);

/* ---- typed payloads (pack returns the payload length written, 0 if cap is too small, writing nothing then;
 *      unpack returns 0 on success, -1 if the payload is too short or malformed, the struct untouched then;
 *      unpack ignores bytes beyond the fixed part) --------------------------------------------------------- */
/** HELLO payload (IMUQ_HELLO_LEN bytes + board_len board name bytes). */
typedef struct {
    uint8_t protocol_version; /**< IMUQ_PROTOCOL_VERSION */
    uint8_t fw_major;         /**< firmware version major */
    uint8_t fw_minor;         /**< firmware version minor */
    uint8_t fw_patch;         /**< firmware version patch */
    uint8_t sensor_id;        /**< WHO_AM_I read from the sensor (0x68 for an MPU-6050), 0 if none answered */
    uint8_t gyro_range;       /**< FS_SEL 0..3 = +-250/500/1000/2000 dps */
    uint8_t accel_range;      /**< AFS_SEL 0..3 = +-2/4/8/16 g */
    uint8_t arith;            /**< IMUQ_ARITH_Q16 or IMUQ_ARITH_F32: the filter path running */
    uint16_t sample_rate_hz;  /**< sensor / filter rate */
    uint16_t output_rate_hz;  /**< orientation frame rate */
    uint16_t frame_mask;      /**< IMUQ_SEL_* currently streamed */
    uint8_t reason;           /**< IMUQ_HELLO_BOOT or IMUQ_HELLO_QUERY */
    uint8_t board_len;        /**< 0..IMUQ_BOARD_NAME_MAX (pack clamps a larger value to IMUQ_BOARD_NAME_MAX) */
    char board[IMUQ_BOARD_NAME_MAX]; /**< ASCII, not NUL-terminated (board_len bytes; unpack zero-fills the rest) */
    uint8_t has_mag_info;     /**< 1: the magnetometer part below is sent / was received (protocol 3) */
    uint8_t mag_chip;         /**< IMUQ_MAG_*: IMUQ_MAG_NONE on a 6-axis board */
    uint8_t mag_id;           /**< the chip id read (0xFF for a QMC5883L), 0 if none */
    uint16_t mag_rate_hz;     /**< magnetometer output data rate, Hz */
    uint16_t mag_num;         /**< counts -> uT = counts x mag_num / mag_den (imuq_mag_counts_to_ut_q16) */
    uint16_t mag_den;         /**< (see mag_num) */
    int32_t mag_cal[12];      /**< calibration in use: offset x, y, z (uT) then the 3x3 matrix row-major, Q16.16 */
} imuq_hello_t;

/** ORIENTATION payload (IMUQ_ORIENTATION_LEN bytes). */
typedef struct {
    uint32_t t_us;  /**< sample timestamp, microseconds since boot, wraps modulo 2^32 */
    imuq_quat_q16_t q;   /**< body -> earth (ENU), Q16.16 */
    uint16_t flags; /**< filter flags (low 16 bits of the filter's flag word) */
} imuq_orientation_t;

/** RAW payload (IMUQ_RAW_LEN bytes; IMUQ_RAW_MAG_LEN with the magnetometer): MPU-6050 counts in body axes (after
 * the firmware's mounting), then (protocol 3) the magnetometer's counts, chip axes, and mag_flags. */
typedef struct {
    uint32_t t_us; /**< sample timestamp, microseconds since boot, wraps modulo 2^32 */
    int16_t ax;    /**< accelerometer x, counts */
    int16_t ay;    /**< accelerometer y, counts */
    int16_t az;    /**< accelerometer z, counts */
    int16_t gx;    /**< gyro x, counts */
    int16_t gy;    /**< gyro y, counts */
    int16_t gz;    /**< gyro z, counts */
    int16_t mx;    /**< magnetometer x, counts (0 unless mag_flags has NEW or OVERFLOW) */
    int16_t my;    /**< magnetometer y, counts */
    int16_t mz;    /**< magnetometer z, counts */
    uint8_t mag_flags; /**< IMUQ_RAW_MAG_* bits */
    uint8_t has_mag;   /**< 1: mx..mag_flags are sent / were received (IMUQ_RAW_MAG_LEN bytes); 0: 16 bytes */
} imuq_raw_sample_t;

/** What the device lost, counted since boot (every counter wraps modulo 2^32): STATUS bytes 32..55 (protocol 2). */
typedef struct {
    uint32_t rx_overruns;    /**< received bytes the UART lost before the receive interrupt took them */
    uint32_t cmd_errors;     /**< command frames received damaged: CRC error, bad COBS, fewer than 5 bytes */
    uint32_t cmd_oversize;   /**< command frames longer than the device's command buffer */
    uint32_t cmd_dropped;    /**< valid commands dropped without an ACK: the device's command queue was full */
    uint32_t cmd_received;   /**< valid command frames received (each one is ACKed or counted in cmd_dropped) */
    uint32_t missed_samples; /**< sensor samples lost: a data-ready overrun, or a burst read failed / found no data */
} imuq_losses_t;

/** STATUS payload (IMUQ_STATUS_LEN bytes, IMUQ_STATUS_V1_LEN in protocol 1). */
typedef struct {
    uint32_t t_us;            /**< timestamp, microseconds since boot, wraps modulo 2^32 */
    uint32_t dropped_frames;  /**< frames not sent because the TX buffer was full (they still took a seq) */
    uint32_t i2c_errors;      /**< I2C errors and timeouts */
    uint32_t samples;         /**< sensor samples processed by the filter */
    imuq_vec3_q16_t gyro_bias;     /**< estimated gyro bias, rad/s, Q16.16 */
    uint16_t filter_flags;    /**< filter flags (low 16 bits of the filter's flag word) */
    uint8_t sensor;           /**< IMUQ_SENSOR_* */
    uint8_t state;            /**< IMUQ_STATE_* bits */
    uint8_t has_losses;       /**< 1: losses below is sent / was received (IMUQ_STATUS_LEN bytes); 0: the 32-byte
                                 payload of protocol 1 (pack writes IMUQ_STATUS_V1_LEN, unpack zeroes losses) */
    imuq_losses_t losses;     /**< the loss counters (protocol 2) */
    uint8_t has_mag;          /**< 1: the magnetometer part below is sent / was received (IMUQ_STATUS_MAG_LEN
                                 bytes; needs has_losses); 0: not */
    uint8_t mag_sensor;       /**< IMUQ_SENSOR_* of the magnetometer */
    uint16_t heading_flags;   /**< the heading module's flags after its last update (IMUQ_HEADING_FLAG_*) */
    uint32_t mag_samples;     /**< magnetometer readings given to the heading filter */
    uint32_t mag_overflows;   /**< readings the chip flagged out of range (not given to the filter) */
    uint32_t mag_skipped;     /**< readings the chip overwrote unread (its DOR flag) */
    uint32_t mag_errors;      /**< failed I2C transactions with the magnetometer */
    int32_t mag_cal[12];      /**< calibration in use: offset x, y, z (uT) then the matrix row-major, Q16.16 */
} imuq_status_t;

/** ACK payload (IMUQ_ACK_LEN bytes). */
typedef struct {
    uint8_t cmd_type; /**< the command frame type acknowledged */
    uint8_t result;   /**< IMUQ_ACK_* */
    uint16_t cmd_seq; /**< the command frame's sequence number */
} imuq_ack_t;

/** HELLO: IMUQ_HELLO_LEN + board_len (clamped to IMUQ_BOARD_NAME_MAX) bytes, + IMUQ_HELLO_MAG_LEN if has_mag_info;
 * 0 if cap is too small. */
size_t imuq_pack_hello(const imuq_hello_t *h, uint8_t *out, size_t cap);
/** HELLO: 0, or -1 if len < IMUQ_HELLO_LEN, board_len > IMUQ_BOARD_NAME_MAX or the name runs past len;
 * has_mag_info = the magnetometer part follows the name whole (else it and the mag fields are 0). */
int imuq_unpack_hello(const uint8_t *p, size_t len, imuq_hello_t *h);
/** ORIENTATION: IMUQ_ORIENTATION_LEN bytes; 0 if cap is too small. */
size_t imuq_pack_orientation(const imuq_orientation_t *o, uint8_t *out, size_t cap);
/** ORIENTATION: 0, or -1 if len < IMUQ_ORIENTATION_LEN. */
int imuq_unpack_orientation(const uint8_t *p, size_t len, imuq_orientation_t *o);
/** RAW: IMUQ_RAW_MAG_LEN bytes if has_mag, else IMUQ_RAW_LEN; 0 if cap is too small. */
size_t imuq_pack_raw(const imuq_raw_sample_t *r, uint8_t *out, size_t cap);
/** RAW: 0, or -1 if len < IMUQ_RAW_LEN; has_mag = len >= IMUQ_RAW_MAG_LEN (else the mag fields are 0). */
int imuq_unpack_raw(const uint8_t *p, size_t len, imuq_raw_sample_t *r);
/** STATUS: IMUQ_STATUS_MAG_LEN bytes if has_losses and has_mag, IMUQ_STATUS_LEN if has_losses, else
 * IMUQ_STATUS_V1_LEN; 0 if cap is too small. */
size_t imuq_pack_status(const imuq_status_t *s, uint8_t *out, size_t cap);
/** STATUS: 0, or -1 if len < IMUQ_STATUS_V1_LEN; has_losses = len >= IMUQ_STATUS_LEN (else losses zeroed),
 * has_mag = len >= IMUQ_STATUS_MAG_LEN (else the mag fields are 0). */
int imuq_unpack_status(const uint8_t *p, size_t len, imuq_status_t *s);
/** One SET_MAGCAL command: part 0 sets the offset (uT), parts 1..3 the matrix rows 0..2, Q16.16; the device
 * applies the calibration when it holds all IMUQ_MAGCAL_PARTS parts received since the last one it applied. */
typedef struct {
    uint8_t part;     /**< 0..IMUQ_MAGCAL_PARTS - 1 */
    int32_t v[3];     /**< the offset or the matrix row, Q16.16 */
} imuq_magcal_part_t;
/** SET_MAGCAL: IMUQ_SET_MAGCAL_LEN bytes; 0 if cap is too small. */
size_t imuq_pack_magcal_part(const imuq_magcal_part_t *c, uint8_t *out, size_t cap);
/** SET_MAGCAL: 0, or -1 if len < IMUQ_SET_MAGCAL_LEN or part >= IMUQ_MAGCAL_PARTS. */
int imuq_unpack_magcal_part(const uint8_t *p, size_t len, imuq_magcal_part_t *c);
/** ACK: IMUQ_ACK_LEN bytes; 0 if cap is too small. */
size_t imuq_pack_ack(const imuq_ack_t *a, uint8_t *out, size_t cap);
/** ACK: 0, or -1 if len < IMUQ_ACK_LEN. */
int imuq_unpack_ack(const uint8_t *p, size_t len, imuq_ack_t *a);
/* One-field command payloads. */
size_t imuq_pack_u16(uint16_t v, uint8_t *out, size_t cap); /**< SET_RATE (Hz), SET_FRAMES (mask), CALIBRATE (ms) */
int imuq_unpack_u16(const uint8_t *p, size_t len, uint16_t *v); /**< u16 LE: 0, or -1 if len < 2 */
size_t imuq_pack_u8(uint8_t v, uint8_t *out, size_t cap);   /**< SET_TEXT_MODE (0 binary, 1 text) */
int imuq_unpack_u8(const uint8_t *p, size_t len, uint8_t *v);   /**< u8: 0, or -1 if len < 1 */

/* Little-endian field helpers (also used by the firmware); no bounds check: p must hold 2 / 4 bytes. */
void imuq_put_u16le(uint8_t *p, uint16_t v);   /**< writes v to p[0..1], little-endian */
void imuq_put_u32le(uint8_t *p, uint32_t v);   /**< writes v to p[0..3], little-endian */
uint16_t imuq_get_u16le(const uint8_t *p);     /**< reads p[0..1], little-endian */
uint32_t imuq_get_u32le(const uint8_t *p);     /**< reads p[0..3], little-endian */

/* ---- plain-text mode ------------------------------------------------------------------------------------- */
/** Longest line written by the formatters below, including `"\r\n"` and a terminating NUL. */
#define IMUQ_TEXT_LINE_MAX 96u
/** Formats a Q16.16 value as decimal with exactly 6 fraction digits, rounded to nearest, ties away from zero
 * (exact: integer arithmetic on the exact binary value). Writes no NUL; returns the length (<= 13), 0 if
 * cap is too small (out may hold a partial prefix then). Examples: 65536 -> "1.000000", -32768 -> "-0.500000",
 * 1 -> "0.000015". */
size_t imuq_format_q16(imuq_q16_t v, char *out, size_t cap);
/** v in decimal (exact). Writes no NUL; returns the length (1..10), 0 (nothing written) if cap is too small. */
size_t imuq_format_u32(uint32_t v, char *out, size_t cap);
/** v in decimal, a '-' first when negative (exact, INT32_MIN included). Writes no NUL; returns the length
 * (1..11), 0 (nothing written) if cap is too small. */
size_t imuq_format_i32(int32_t v, char *out, size_t cap);
/** v as "0x" and two lowercase hex digits (0x07 -> "0x07"). Writes no NUL; returns 4, 0 (nothing written) if cap
 * is below 4. */
size_t imuq_format_hex8(uint8_t v, char *out, size_t cap);
/** `"Q,<t_us>,<w>,<x>,<y>,<z>\r\n"` + NUL (w..z as imuq_format_q16); returns the length without the NUL, 0 if cap
 * is too small (out may hold a partial line then). */
size_t imuq_text_orientation(const imuq_orientation_t *o, char *out, size_t cap);
/** `"R,<t_us>,<ax>,<ay>,<az>,<gx>,<gy>,<gz>\r\n"` + NUL (integer counts); same return rule. */
size_t imuq_text_raw(const imuq_raw_sample_t *r, char *out, size_t cap);

#ifdef __cplusplus
}
#endif

#endif
