/* The device firmware's build settings on Arduino (AVR at 16 MHz): included first by every device source of the
 * generated library (mk/arduino.mk), before the firmware's own defaults. */
#ifndef IMUQ_ARDUINO_CONFIG_H
#define IMUQ_ARDUINO_CONFIG_H

/* 50 Hz samples: the Q16 update's worst case on an ATmega (the estimator block, docs/PERFORMANCE.md) is below
 * the 20 ms period with the sensor read and the frames, so no sample is missed and a replay is bit for bit */
#ifndef MPU6050_DEFAULT_SMPLRT_DIV
#define MPU6050_DEFAULT_SMPLRT_DIV 19
#endif
#ifndef FW_OUTPUT_RATE_HZ
#define FW_OUTPUT_RATE_HZ 50u
#endif
/* the MPU-6050's INT (data ready, active high) on an external-interrupt pin: 2 on the Uno and the Mega */
#ifndef IMUQ_INT_PIN
#define IMUQ_INT_PIN 2
#endif
/* no magnetometer support (FW_MAG, firmware/app/app.h): the heading module would not fit beside the filter on an
 * ATmega328P, and its STATUS part would take most of the Uno's 256-byte TX ring (kept free for answers) */
#ifndef FW_MAG
#define FW_MAG 0
#endif
/* 500000 baud is exact at 16 MHz (U2X, UBRR 3); imuq stream --baud 500000 */
#ifndef IMUQ_BAUD
#define IMUQ_BAUD 500000UL
#endif
/* the TX ring in front of Serial: room for the periodic frames plus the answers kept free for commands */
#ifndef IMUQ_TX_RING
#if defined(__AVR_ATmega328P__)
#define IMUQ_TX_RING 256u /* 2 KB of RAM */
#else
#define IMUQ_TX_RING 512u
#endif
#endif

#endif
