/* The mailbox between an AVR test program and tests/avr/simavr_run.c: the program writes the address of its
 * mailbox (int32 words, little-endian) to GPIOR1/GPIOR2, then rings GPIOR0 with one of the codes below; the runner
 * handles each ring inside the simulated write (reads results, writes the next command into the mailbox) and
 * notes the cycle counter, so a START..END pair times exactly the code between the two rings. */
#ifndef IMUQ_AVR_MAILBOX_H
#define IMUQ_AVR_MAILBOX_H

#define MB_RING_NEXT 1u   /* ready: the runner puts the next command into MB_CMD (MB_STOP: none left) */
#define MB_RING_START 2u  /* timing starts */
#define MB_RING_END 3u    /* timing ends */
#define MB_RING_RESULT 4u /* results are in the mailbox */

#define MB_WORDS 24u
#define MB_CMD 0u         /* the command word */
#define MB_STOP 0         /* no more commands: the program ends */

/* golden vectors (avr_golden.c): in[8] = words 2..9; out: n at 10, out[9] = words 11..19 */
#define MB_G_RUN 1
#define MB_G_OP 1u
#define MB_G_IN 2u
#define MB_G_N 10u
#define MB_G_OUT 11u

/* filter (avr_filter.c): raw counts ax, ay, az, gx, gy, gz = words 1..6, dt_us = 7; out: quaternion (Q16 or float
 * bits) words 8..11, flags 12. The four entries of bench/filter_bench.c: */
#define MB_F_INIT 1        /* init the four filters with the default settings */
#define MB_F_Q16_RAW 2     /* imuq_ahrs_update_raw_q16 */
#define MB_F_Q16 3         /* imuq_ahrs_update_q16 on rate25 (2000 dps) and Q16 g (16 g) converted on the device */
#define MB_F_F32_RAW 4     /* imuq_ahrs_update_raw_f32 */
#define MB_F_F32 5         /* imuq_ahrs_update_f32 on rad/s (2000 dps) and g (counts / 2048) */
#define MB_F_NOP 6         /* START and END with nothing between: the rings' own cycles */
#define MB_F_Q16_MAG 7     /* 9-axis: imuq_ahrs_update_raw_q16, then imuq_heading_update_q16 when MB_F_MDT != 0;
                              out: imuq_heading_get_quat_q16, the heading's flags at MB_F_HFLAGS */
#define MB_F_RAW 1u
#define MB_F_DT 7u
#define MB_F_Q 8u
#define MB_F_FLAGS 12u
#define MB_F_MAG 13u       /* magnetometer x, y, z (uT Q16), words 13..15 */
#define MB_F_MDT 16u       /* us since the previous magnetometer sample (0: none with this update) */
#define MB_F_HFLAGS 17u

/* The heading settings of the 9-axis entry, on the AVR and the host alike: the defaults but for a first field
 * taken after 0.2 s and tau_mag 1 s (the run is 1.6 s long: the field accepted, the fast start over, the bias
 * term and a disturbance within it) */
#define MB_HEADING_SETTINGS {1000000u, 150000u, 20000000u, 10u, 10000u, 500000u, 20000000u, 200000u, 20000u, \
                             20000u}

#endif
