/* app: the portable firmware application: sensor bring-up, the per-sample loop (read the sensor -> one library
 * update -> the frames), output decimation, status, host commands, the schedule of the gyro-bias calibrations.
 * Touches no register (hal.h only). */
#include "app.h"

#include "hal.h"
#include "imuq/frame.h"
#include "imuq/q16.h"

#define SENSOR_RETRY_US 1000000u
#define MAX_BAD_READS 100u /* consecutive failed reads -> the sensor is brought up again */

#define FW_STR_(x) #x
#define FW_STR(x) FW_STR_(x)
/* FW_MOUNT must name one of the 24 mountings (the library would treat any other value as the identity) */
typedef char fw_mount_is_valid[(FW_MOUNT) >= 0 && (FW_MOUNT) < IMUQ_MOUNT_COUNT ? 1 : -1];

/* ---- log lines: the library's formatters (imuq/frame.h) into a line buffer, NUL-terminated for link_log ---- */
typedef struct {
    char s[LINK_MAX_TEXT + 1u]; /* a TEXT frame's longest message and its NUL */
    size_t n;                      /* characters so far; one byte stays free for the NUL */
} line_t;

static void add_str(line_t *l, const char *str)
{
    while (*str != '\0' && l->n + 1u < sizeof l->s) {
        l->s[l->n++] = *str++;
    }
}

static void add_u32(line_t *l, uint32_t v) { l->n += imuq_format_u32(v, &l->s[l->n], sizeof l->s - 1u - l->n); }
static void add_i32(line_t *l, int32_t v) { l->n += imuq_format_i32(v, &l->s[l->n], sizeof l->s - 1u - l->n); }
static void add_hex8(line_t *l, uint8_t v) { l->n += imuq_format_hex8(v, &l->s[l->n], sizeof l->s - 1u - l->n); }

static const char *line_text(line_t *l)
{
    l->s[l->n] = '\0';
    return l->s;
}

static void log_msg(app_t *a, const char *msg)
{
    if (a->frame_mask & IMUQ_SEL_TEXT) {
        (void)link_log(&a->link, msg, LINK_PERIODIC);
    }
}

/* ---- frames ---- */
static void send_hello(app_t *a, uint8_t reason)
{
    const hal_board_info_t *bi = hal_board_info();
    imuq_hello_t h;
    h.protocol_version = IMUQ_PROTOCOL_VERSION;
    h.fw_major = FW_VERSION_MAJOR;
    h.fw_minor = FW_VERSION_MINOR;
    h.fw_patch = FW_VERSION_PATCH;
    h.sensor_id = a->imu.who_am_i;
    h.gyro_range = a->cfg.gyro_fs;
    h.accel_range = a->cfg.accel_fs;
    h.arith = FW_ARITH;
    h.sample_rate_hz = (uint16_t)a->sample_rate;
    h.output_rate_hz = (uint16_t)(a->sample_rate / a->decim);
    h.frame_mask = a->frame_mask;
    h.reason = reason;
    uint8_t n = 0;
    while (bi->name[n] != '\0' && n < IMUQ_BOARD_NAME_MAX) {
        h.board[n] = bi->name[n];
        n++;
    }
    h.board_len = n;
    const app_mag_t *m = &a->mag;
    h.has_mag_info = 1u;
    h.mag_chip = m->present ? IMUQ_MAG_QMC5883L : IMUQ_MAG_NONE;
    h.mag_id = m->dev.chip_id;
    h.mag_rate_hz = (uint16_t)qmc5883l_rate_hz(&m->cfg);
    h.mag_num = (uint16_t)m->num;
    h.mag_den = (uint16_t)m->den;
    for (unsigned i = 0; i < 12u; i++) {
        h.mag_cal[i] = m->cal[i];
    }
    uint8_t buf[IMUQ_HELLO_LEN + IMUQ_BOARD_NAME_MAX + IMUQ_HELLO_MAG_LEN];
    size_t len = imuq_pack_hello(&h, buf, sizeof buf);
    if (!a->link.text_mode) {
        (void)link_send(&a->link, IMUQ_FT_HELLO, buf, len, LINK_ANSWER);
    } else if (a->frame_mask & IMUQ_SEL_TEXT) {
        line_t l;
        l.n = 0;
        add_str(&l, "imuq fw ");
        add_str(&l, bi->name);
        add_str(&l, " sensor ");
        add_hex8(&l, a->imu.who_am_i);
        add_str(&l, a->mag.present ? " mag qmc5883l" : " mag none");
        (void)link_log(&a->link, line_text(&l), LINK_ANSWER);
    }
}

static void send_status(app_t *a, uint32_t t_us, link_class_t c)
{
    if (a->link.text_mode) {
        return;
    }
    imuq_ahrs_output_t out;
    FW_AHRS(get_output)(&a->ahrs, &out);
    imuq_status_t s;
    s.t_us = t_us;
    s.dropped_frames = a->link.dropped;
    s.i2c_errors = a->imu.i2c_errors;
    s.samples = a->samples;
    s.gyro_bias = out.bias;
    s.filter_flags = (uint16_t)(out.flags & 0xFFFFu);
    s.sensor = a->sensor;
    s.state = (uint8_t)((a->streaming ? IMUQ_STATE_STREAMING : 0u) |
                        (((out.flags & IMUQ_AHRS_FLAG_CALIBRATING) || a->cal_pending) ? IMUQ_STATE_CALIBRATING : 0u) |
                        (a->link.text_mode ? IMUQ_STATE_TEXT_MODE : 0u));
    s.has_losses = 1u;
    link_rx_losses(&a->link, &s.losses);
    s.losses.rx_overruns = hal_uart_rx_overruns();
    s.losses.missed_samples = a->missed;
    const app_mag_t *m = &a->mag;
    s.has_mag = m->present ? 1u : 0u;
    s.mag_sensor = m->sensor;
    s.heading_flags = m->hflags;
    s.mag_samples = m->samples;
    s.mag_overflows = m->dev.overflows;
    s.mag_skipped = m->dev.skipped;
    s.mag_errors = m->dev.i2c_errors;
    for (unsigned i = 0; i < 12u; i++) {
        s.mag_cal[i] = m->cal[i];
    }
    uint8_t buf[IMUQ_STATUS_MAG_LEN];
    size_t len = imuq_pack_status(&s, buf, sizeof buf);
    (void)link_send(&a->link, IMUQ_FT_STATUS, buf, len, c);
}

static void send_ack(app_t *a, const link_cmd_t *cmd, uint8_t result)
{
    if (a->link.text_mode) {
        line_t l;
        l.n = 0;
        add_str(&l, "ack ");
        add_hex8(&l, cmd->type);
        add_str(&l, " result ");
        add_u32(&l, result);
        (void)link_log(&a->link, line_text(&l), LINK_ANSWER);
        return;
    }
    imuq_ack_t ack = {cmd->type, result, cmd->seq};
    uint8_t buf[IMUQ_ACK_LEN];
    size_t len = imuq_pack_ack(&ack, buf, sizeof buf);
    (void)link_send(&a->link, IMUQ_FT_ACK, buf, len, LINK_ANSWER);
}

/* ---- sensor ---- */
static bool sensor_bringup(app_t *a)
{
    mpu6050_status_t st = mpu6050_init(&a->imu, &a->cfg);
    a->bad_reads = 0;
    if (st == MPU6050_OK) {
        a->sensor = IMUQ_SENSOR_OK;
        a->sample_rate = mpu6050_sample_rate_hz(&a->cfg);
        return true;
    }
    a->sensor = (st == MPU6050_ERR_WHO_AM_I) ? IMUQ_SENSOR_WRONG_ID : IMUQ_SENSOR_NO_RESPONSE;
    return false;
}

static void report_sensor_failure(app_t *a)
{
    line_t l;
    l.n = 0;
    add_str(&l, "mpu6050: ");
    if (a->sensor == IMUQ_SENSOR_WRONG_ID) {
        add_str(&l, "wrong chip: WHO_AM_I is ");
        add_hex8(&l, a->imu.who_am_i);
        add_str(&l, ", expected 0x68");
    } else if (a->sensor == IMUQ_SENSOR_NO_DATA_READY) {
        add_str(&l, "no data-ready interrupt within ");
        add_u32(&l, FW_DRDY_TIMEOUT_MS);
        add_str(&l, " ms (is INT wired?)");
    } else {
        add_str(&l, "no response at ");
        add_hex8(&l, a->cfg.addr7);
        add_str(&l, " (i2c errors ");
        add_u32(&l, a->imu.i2c_errors);
        add_str(&l, ")");
    }
    add_str(&l, "; retrying every second");
    log_msg(a, line_text(&l));
}

/* ---- calibration: the app schedules the windows and logs them; the library decides stillness and the bias ---- */
/* Arms a calibration over ms; it starts after delay_ms of samples have passed (calibration_open). */
static void calibration_request(app_t *a, uint32_t ms, uint32_t delay_ms)
{
    uint32_t n = ms * a->sample_rate / 1000u;
    a->cal_pending = n < (uint32_t)IMUQ_AHRS_CAL_MIN_SAMPLES ? (uint32_t)IMUQ_AHRS_CAL_MIN_SAMPLES : n;
    a->cal_delay = delay_ms * a->sample_rate / 1000u;
}

/* Before the update of the sample stamped t_us: a pending window whose delay has passed starts here. */
static void calibration_open(app_t *a, uint32_t t_us)
{
    if (a->cal_pending == 0u) {
        return;
    }
    if (a->cal_delay != 0u) {
        a->cal_delay--;
        return;
    }
    a->cal_left = a->cal_pending;
    a->cal_pending = 0;
    FW_AHRS(calibrate_start)(&a->ahrs);
    /* "cal start <t_us> samples <n>": a replay calls calibrate_start right before the sample stamped t_us */
    line_t l;
    l.n = 0;
    add_str(&l, "cal start ");
    add_u32(&l, t_us);
    add_str(&l, " samples ");
    add_u32(&l, a->cal_left);
    log_msg(a, line_text(&l));
}

/* After the sample stamped t_us (its update and its frames): the window's last sample closes it. The library's
 * calibrate_finish refuses a window in which the sensor moved (its rest test, gyro and accelerometer) and then
 * keeps the bias. */
static void calibration_close(app_t *a, uint32_t t_us)
{
    if (a->cal_left == 0u || --a->cal_left != 0u) {
        return;
    }
    int32_t r = FW_AHRS(calibrate_finish)(&a->ahrs);
    /* "cal end <t_us of the last sample> result <r> ...": calibrate_finish right after that sample */
    line_t l;
    l.n = 0;
    add_str(&l, "cal end ");
    add_u32(&l, t_us);
    add_str(&l, " result ");
    add_i32(&l, r);
    add_str(&l, r > 0 ? " bias set" : (r == IMUQ_AHRS_CAL_MOVED ? " bias unchanged: moved" : " bias unchanged"));
    log_msg(a, line_text(&l));
}

/* A fresh filter: the default settings with the sensor's ranges, identity attitude, zero bias. */
static void filter_start(app_t *a)
{
    imuq_ahrs_settings_t s;
    imuq_ahrs_settings_default(&s);
    s.gyro_range = (imuq_gyro_range_t)a->cfg.gyro_fs;
    s.accel_range = (imuq_accel_range_t)a->cfg.accel_fs;
    FW_AHRS(init)(&a->ahrs, &s);
#if FW_MAG
    FW_HEADING(init)(&a->mag.heading, NULL);
#endif
    a->mag.have_last = false;
    a->mag.hflags = 0;
    a->mag.next_poll_us = hal_micros();
    a->have_last = false;
    a->decim_count = 0;
    a->status_count = 0;
}

/* ---- magnetometer: found at boot or not; polled at its own rate beside the MPU-6050's samples ---- */
/* m->cal (the wire's Q16.16) into the library's calibration of the filter's arithmetic. */
static void magcal_load(app_mag_t *m)
{
#if FW_MAG
    for (unsigned i = 0; i < 12u; i++) {
#ifdef IMUQ_FW_ARITH_F32
        float v = (float)m->cal[i] / 65536.0f;
#else
        int32_t v = m->cal[i];
#endif
        if (i < 3u) {
            m->magcal.offset[i] = v;
        } else {
            m->magcal.matrix[i - 3u] = v;
        }
    }
#else
    (void)m;
#endif
}

static void mag_init(app_mag_t *m)
{
    for (unsigned i = 0; i < 12u; i++) {
        m->cal[i] = (i == 3u || i == 7u || i == 11u) ? 65536 : 0; /* offset 0, matrix identity */
    }
    m->cal_parts = 0;
    magcal_load(m);
    m->samples = 0;
    qmc5883l_config_default(&m->cfg);
    qmc5883l_scale(&m->cfg, &m->num, &m->den);
    m->period_us = 1000000u / qmc5883l_rate_hz(&m->cfg);
#if FW_MAG
    qmc5883l_status_t st = qmc5883l_init(&m->dev, &m->cfg);
#else
    qmc5883l_status_t st = QMC5883L_ERR_BUS; /* built without the magnetometer: never probed */
#endif
    m->present = st == QMC5883L_OK;
    m->sensor = st == QMC5883L_OK ? IMUQ_SENSOR_OK
                                  : (st == QMC5883L_ERR_CHIP_ID ? IMUQ_SENSOR_WRONG_ID : IMUQ_SENSOR_NO_RESPONSE);
}

static void mag_report(app_t *a)
{
    const app_mag_t *m = &a->mag;
    line_t l;
    l.n = 0;
    if (m->present) {
        add_str(&l, "qmc5883l: found, ");
        add_u32(&l, qmc5883l_rate_hz(&m->cfg));
        add_str(&l, " Hz, 1/");
        add_u32(&l, m->den);
        add_str(&l, " uT per count: 9-axis");
    } else if (!FW_MAG) {
        add_str(&l, "qmc5883l: not built in (FW_MAG=0): 6-axis");
    } else {
        add_str(&l, m->sensor == IMUQ_SENSOR_WRONG_ID ? "qmc5883l: wrong chip id " : "qmc5883l: none at 0x0d");
        if (m->sensor == IMUQ_SENSOR_WRONG_ID) {
            add_hex8(&l, m->dev.chip_id);
        }
        add_str(&l, ": 6-axis");
    }
    log_msg(a, line_text(&l));
}

/* After the 6-axis update of the sample stamped t_us: when a reading is due, poll the chip; a new reading goes,
 * in uT and calibrated, to the heading filter with dt since the last one it got (0 on the first), and into the
 * RAW frame r of this sample with its flags. An out-of-range (OVL) reading is sent in RAW, flagged and counted, and
 * not given to the filter; not ready: polled again at the next sample. */
static void mag_sample(app_t *a, uint32_t t_us, imuq_raw_sample_t *r)
{
    app_mag_t *m = &a->mag;
    r->has_mag = m->present ? 1u : 0u;
#if FW_MAG
    if (!m->present || !((int32_t)(t_us - m->next_poll_us) >= 0)) {
        return;
    }
    int16_t c[3];
    bool skipped;
    qmc5883l_status_t st = qmc5883l_read(&m->dev, c, &skipped);
    if (st == QMC5883L_NOT_READY) {
        return;
    }
    m->next_poll_us = t_us + m->period_us - m->period_us / 4u; /* a little before the next reading is due */
    if (st == QMC5883L_ERR_BUS) {
        m->sensor = IMUQ_SENSOR_NO_RESPONSE;
        return;
    }
    m->sensor = IMUQ_SENSOR_OK;
    r->mx = c[0];
    r->my = c[1];
    r->mz = c[2];
    r->mag_flags = (uint8_t)(skipped ? IMUQ_RAW_MAG_SKIPPED : 0u);
    if (st == QMC5883L_OVERFLOW) {
        r->mag_flags |= IMUQ_RAW_MAG_OVERFLOW;
        return;
    }
    r->mag_flags |= IMUQ_RAW_MAG_NEW;
    uint32_t dt = m->have_last ? t_us - m->last_t_us : 0u;
    m->last_t_us = t_us;
    m->have_last = true;
#ifdef IMUQ_FW_ARITH_F32
    imuq_vec3_f32_t ut = imuq_magcal_apply_f32(&m->magcal, imuq_mag_counts_to_ut_f32(c, m->num, m->den));
#else
    imuq_vec3_q16_t ut = imuq_magcal_apply_q16(&m->magcal, imuq_mag_counts_to_ut_q16(c, m->num, m->den));
#endif
    m->hflags = (uint16_t)(FW_HEADING(update)(&m->heading, &a->ahrs, ut, dt) & 0xFFFFu);
    m->samples++;
#else
    (void)a;
    (void)t_us;
#endif
}

/* SET_MAGCAL: one part into the stage; with all parts there, the calibration is applied (from the next reading on). */
static uint8_t magcal_part(app_t *a, const link_cmd_t *f)
{
    imuq_magcal_part_t c;
    if (imuq_unpack_magcal_part(f->payload, f->len, &c) != 0) {
        return IMUQ_ACK_BAD_ARG;
    }
    app_mag_t *m = &a->mag;
    for (unsigned i = 0; i < 3u; i++) {
        m->cal_stage[3u * c.part + i] = c.v[i];
    }
    m->cal_parts = (uint8_t)(m->cal_parts | (1u << c.part));
    if (m->cal_parts == (1u << IMUQ_MAGCAL_PARTS) - 1u) {
        for (unsigned i = 0; i < 12u; i++) {
            m->cal[i] = m->cal_stage[i];
        }
        m->cal_parts = 0;
        magcal_load(m);
    }
    return IMUQ_ACK_OK;
}

/* ---- commands ---- */
static void handle_command(app_t *a, const link_cmd_t *f)
{
    uint16_t v16 = 0;
    uint8_t v8 = 0;
    uint8_t res = IMUQ_ACK_OK;
    switch (f->type) {
    case IMUQ_FT_SET_RATE:
        if (imuq_unpack_u16(f->payload, f->len, &v16) != 0 || v16 == 0u || v16 > a->sample_rate) {
            res = IMUQ_ACK_BAD_ARG;
        } else {
            uint32_t d = (a->sample_rate + v16 / 2u) / v16;
            a->decim = (uint16_t)(d < 1u ? 1u : d);
            a->decim_count = 0;
        }
        break;
    case IMUQ_FT_SET_FRAMES:
        if (imuq_unpack_u16(f->payload, f->len, &v16) != 0 ||
            (v16 & ~(uint16_t)(IMUQ_SEL_ORIENTATION | IMUQ_SEL_RAW | IMUQ_SEL_STATUS | IMUQ_SEL_TEXT)) != 0u) {
            res = IMUQ_ACK_BAD_ARG;
        } else {
            a->frame_mask = v16;
        }
        break;
    case IMUQ_FT_START:
        a->streaming = true;
        break;
    case IMUQ_FT_STOP:
        a->streaming = false;
        break;
    case IMUQ_FT_CALIBRATE:
        if (imuq_unpack_u16(f->payload, f->len, &v16) != 0) {
            res = IMUQ_ACK_BAD_ARG;
        } else if (a->cal_left != 0u || a->cal_pending != 0u || a->sensor != IMUQ_SENSOR_OK) {
            res = IMUQ_ACK_BUSY;
        }
        break;
    case IMUQ_FT_RESET:
    case IMUQ_FT_QUERY:
        break;
    case IMUQ_FT_SET_TEXT_MODE:
        if (imuq_unpack_u8(f->payload, f->len, &v8) != 0 || v8 > 1u) {
            res = IMUQ_ACK_BAD_ARG;
        }
        break;
    case IMUQ_FT_SET_MAGCAL:
        res = magcal_part(a, f);
        break;
    default:
        res = IMUQ_ACK_UNKNOWN;
        break;
    }
    send_ack(a, f, res);
    if (res != IMUQ_ACK_OK) {
        return;
    }
    if (f->type == IMUQ_FT_CALIBRATE) {
        calibration_request(a, v16 != 0u ? v16 : FW_CAL_DEFAULT_MS, 0u);
    } else if (f->type == IMUQ_FT_QUERY) {
        send_hello(a, IMUQ_HELLO_QUERY);
        send_status(a, hal_micros(), LINK_ANSWER);
    } else if (f->type == IMUQ_FT_SET_TEXT_MODE) {
        link_set_text_mode(&a->link, v8 != 0u);
    } else if (f->type == IMUQ_FT_RESET) {
        uint32_t t0 = hal_micros();
        while (!hal_uart_tx_idle() && (uint32_t)(hal_micros() - t0) < 100000u) {
        }
        hal_reset();
    }
}

/* ---- one sample ---- */
/* 1. The sensor: the 15-byte burst, in body axes (FW_MOUNT). false: no new sample (counted as missed). */
static bool read_sensor(app_t *a, imuq_raw_t *raw)
{
    mpu6050_sample_t s;
    mpu6050_status_t st = mpu6050_read_sample(&a->imu, &s);
    if (st == MPU6050_ERR_NOT_READY) {
        /* DATA_RDY clear: the previous burst already read this sample (it came between that data-ready and that
         * read): nothing new to give the filter, and the sample of this data-ready is lost (counted). */
        a->missed++;
        return false;
    }
    if (st == MPU6050_ERR_BUS) {
        a->missed++;
        if (++a->bad_reads >= MAX_BAD_READS) {
            log_msg(a, "mpu6050: reads keep failing, bringing it up again");
            a->sensor = IMUQ_SENSOR_NO_RESPONSE;
            a->retry_at_us = hal_micros();
        }
        return false;
    }
    a->bad_reads = 0;
    imuq_raw_t r = {s.ax, s.ay, s.az, s.gx, s.gy, s.gz};
    /* the identity mounting (the default) calls nothing */
    *raw = (FW_MOUNT) == IMUQ_MOUNT_PXPYPZ ? r : imuq_mount_remap_raw(r, (imuq_mount_t)(FW_MOUNT));
    return true;
}

/* 3. The frames of the sample stamped t_us: RAW (the counts the filter got), ORIENTATION every decim samples,
 * STATUS once a second; the filter's outputs in the wire's formats come from the library (get_output). */
static void send_frames(app_t *a, const imuq_raw_sample_t *rs)
{
    const uint32_t t_us = rs->t_us;
    if (!a->streaming) {
        return;
    }
    if (a->frame_mask & IMUQ_SEL_RAW) {
        const imuq_raw_sample_t r = *rs;
        if (a->link.text_mode) {
            char line[IMUQ_TEXT_LINE_MAX];
            size_t n = imuq_text_raw(&r, line, sizeof line);
            (void)link_send_line(&a->link, line, n, LINK_PERIODIC);
        } else {
            uint8_t buf[IMUQ_RAW_MAG_LEN];
            size_t n = imuq_pack_raw(&r, buf, sizeof buf);
            (void)link_send(&a->link, IMUQ_FT_RAW, buf, n, LINK_PERIODIC);
        }
    }
    if ((a->frame_mask & IMUQ_SEL_ORIENTATION) && ++a->decim_count >= a->decim) {
        a->decim_count = 0;
        imuq_ahrs_output_t out;
        FW_AHRS(get_output)(&a->ahrs, &out);
        imuq_orientation_t o = {t_us, out.q, (uint16_t)(out.flags & 0xFFFFu)};
#if FW_MAG
        if (a->mag.present) { /* 9-axis: the 6-axis attitude turned by the heading (the 6-axis one, bit for bit,
                                 until the heading has a field) */
#ifdef IMUQ_FW_ARITH_F32
            imuq_quat_f32_t q9 = FW_HEADING(get_quat)(&a->mag.heading, &a->ahrs);
            o.q.w = imuq_f32_to_q16(q9.w);
            o.q.x = imuq_f32_to_q16(q9.x);
            o.q.y = imuq_f32_to_q16(q9.y);
            o.q.z = imuq_f32_to_q16(q9.z);
#else
            o.q = FW_HEADING(get_quat)(&a->mag.heading, &a->ahrs);
#endif
        }
#endif
        if (a->link.text_mode) {
            char line[IMUQ_TEXT_LINE_MAX];
            size_t n = imuq_text_orientation(&o, line, sizeof line);
            (void)link_send_line(&a->link, line, n, LINK_PERIODIC);
        } else {
            uint8_t buf[IMUQ_ORIENTATION_LEN];
            size_t n = imuq_pack_orientation(&o, buf, sizeof buf);
            (void)link_send(&a->link, IMUQ_FT_ORIENTATION, buf, n, LINK_PERIODIC);
        }
    }
    if ((a->frame_mask & IMUQ_SEL_STATUS) && ++a->status_count >= a->sample_rate) {
        a->status_count = 0;
        send_status(a, t_us, LINK_PERIODIC);
    }
}

/* One sample: read the sensor -> one library update -> the frames (a calibration window opens right before an
 * update and closes right after a sample's frames: the "cal start/end" lines say at which samples). */
static void process_sample(app_t *a, uint32_t t_us)
{
    uint32_t c0 = hal_ticks();
    imuq_raw_t raw;
    if (!read_sensor(a, &raw)) {
        return;
    }
    uint32_t c1 = hal_ticks();
    uint32_t dt = a->have_last ? t_us - a->last_t_us : 1000000u / a->sample_rate; /* the first: one period */
    a->last_t_us = t_us;
    a->have_last = true;
    calibration_open(a, t_us);
    (void)FW_AHRS(update_raw)(&a->ahrs, raw, dt);
    a->samples++;
    imuq_raw_sample_t rs = {t_us, raw.ax, raw.ay, raw.az, raw.gx, raw.gy, raw.gz, 0, 0, 0, 0u, 0u};
    mag_sample(a, t_us, &rs);
    uint32_t c2 = hal_ticks();
    send_frames(a, &rs);
    calibration_close(a, t_us);
    uint32_t c3 = hal_ticks();
    a->cost.samples++;
    a->cost.read += c1 - c0;
    a->cost.filter += c2 - c1;
    a->cost.frame += c3 - c2;
}

/* Data-ready events while the sensor is not up mean nothing, and a pending one ends every hal_sleep_until at once:
 * dropped before such a sleep. (A chip that ran on through a reset of the board, in flight, still pulses INT before
 * its bring-up; without this the start-up wait and the retry wait would spin instead of sleeping.) */
static void data_ready_drop(void)
{
    uint32_t t_dummy;
    (void)hal_data_ready_take(&t_dummy);
}

/* The sensor has just been (re)started: a fresh filter, the boot calibration once the gyro has settled. */
static void sensor_ready(app_t *a)
{
    filter_start(a);
    log_msg(a, "mount " FW_STR(FW_MOUNT)); /* the mounting the RAW frames and the filter are in (body axes) */
    data_ready_drop(); /* forget events from before the filter existed */
    calibration_request(a, FW_BOOT_CAL_MS, FW_CAL_SETTLE_MS);
    a->drdy_deadline_us = hal_micros() + FW_DRDY_TIMEOUT_MS * 1000u;
}

static bool reached(uint32_t now, uint32_t t)
{
    return (int32_t)(now - t) >= 0;
}

/* A bring-up attempt while the sensor is down (retry_at_us has come). */
static void sensor_retry(app_t *a, uint32_t now)
{
    uint8_t before = a->sensor;
    if (sensor_bringup(a)) {
        log_msg(a, before == IMUQ_SENSOR_NO_DATA_READY ? "mpu6050: brought up again" : "mpu6050: found");
        sensor_ready(a);
    } else {
        report_sensor_failure(a);
        send_status(a, now, LINK_PERIODIC);
        a->retry_at_us = now + SENSOR_RETRY_US;
    }
}

/* The sensor answers but no data-ready came in FW_DRDY_TIMEOUT_MS: report it and bring it up again each second. */
static void data_ready_missing(app_t *a, uint32_t now)
{
    a->sensor = IMUQ_SENSOR_NO_DATA_READY;
    report_sensor_failure(a);
    send_status(a, now, LINK_PERIODIC);
    a->retry_at_us = now + SENSOR_RETRY_US;
}

void app_run(app_t *a)
{
    link_init(&a->link); /* the receiver first: a command already waiting in the UART is not dropped */
    hal_init();
    hal_watchdog_start(); /* kicked on every pass of the loop below: a loop that hangs resets the chip */
    a->link.text_mode = FW_TEXT_MODE != 0;
    mpu6050_config_default(&a->cfg);
    a->frame_mask = FW_DEFAULT_FRAMES;
    a->streaming = true;
    a->sample_rate = mpu6050_sample_rate_hz(&a->cfg);
    a->decim = (uint16_t)(a->sample_rate / FW_OUTPUT_RATE_HZ);
    a->samples = 0;
    a->cal_left = 0;
    a->cal_pending = 0;
    a->cal_delay = 0;
    a->missed = 0;
    a->mag.present = false;
    a->mag.dev.chip_id = 0;
    a->mag.dev.i2c_errors = a->mag.dev.overflows = a->mag.dev.skipped = 0;
    filter_start(a); /* a defined filter state for STATUS before the sensor is first up */

    /* The sensor powers up with the board: no access before its start-up time (hal_micros counts from hal_init,
     * which is at most a few ms after power-up; waiting the whole maximum from there is on the safe side). */
    while (!reached(hal_micros(), MPU6050_STARTUP_US)) {
        data_ready_drop();
        hal_sleep_until(MPU6050_STARTUP_US);
    }
    hal_watchdog_kick();
    bool ok = sensor_bringup(a);
    mag_init(&a->mag);
    send_hello(a, IMUQ_HELLO_BOOT);
    mag_report(a);
    if (ok) {
        sensor_ready(a);
    } else {
        report_sensor_failure(a);
        a->retry_at_us = hal_micros() + SENSOR_RETRY_US;
        send_status(a, hal_micros(), LINK_ANSWER);
    }

    for (;;) {
        hal_watchdog_kick();
        /* a command is taken only when its whole answer fits the TX ring: it waits in the queue otherwise (and a
         * full queue drops new commands, counted), never is it half answered or dropped unseen; at most
         * FW_CMDS_PER_PASS per pass, so that a flood of commands does not make the next sample late */
        link_cmd_t cmd;
        for (unsigned k = 0; k < FW_CMDS_PER_PASS && link_answer_room() && link_next_command(&a->link, &cmd); k++) {
            handle_command(a, &cmd);
        }
        uint32_t now = hal_micros();
        /* commands still waiting: at once when they can be answered, else in 1 ms (the UART drains the TX ring
         * without waking the app) */
        bool waiting = link_command_waiting(&a->link);
        bool busy = waiting && link_answer_room();
        uint32_t soon = now + 1000u;
        if (a->sensor != IMUQ_SENSOR_OK) {
            if (reached(now, a->retry_at_us)) {
                sensor_retry(a, now);
            } else if (!busy) {
                /* the retry comes from this deadline, not from an interrupt */
                data_ready_drop();
                hal_sleep_until(waiting && !reached(soon, a->retry_at_us) ? soon : a->retry_at_us);
            }
            continue;
        }
        uint32_t t_us;
        uint32_t n = hal_data_ready_take(&t_us);
        if (n == 0u) {
            if (reached(now, a->drdy_deadline_us)) {
                data_ready_missing(a, now);
            } else if (!busy) {
                hal_sleep_until(waiting && !reached(soon, a->drdy_deadline_us) ? soon : a->drdy_deadline_us);
            }
            continue;
        }
        a->drdy_deadline_us = t_us + FW_DRDY_TIMEOUT_MS * 1000u;
        a->missed += n - 1u;
        process_sample(a, t_us);
#ifdef FW_BENCH_SAMPLES
        if (a->cost.samples >= FW_BENCH_SAMPLES) {
            return;
        }
#endif
    }
}
