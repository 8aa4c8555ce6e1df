/** @file
 * The imuq device firmware as an Arduino library call: an MPU-6050 on Wire (address 0x68, INT on pin
 * IMUQ_INT_PIN), the Q16 filter, imuq's wire protocol on Serial at IMUQ_BAUD (docs/PROTOCOL.md: HELLO, RAW,
 * ORIENTATION, STATUS frames, host commands, calibration), the same application code as the Cortex-M firmware
 * (firmware/app), so `imuq stream`, `log`, `view` and a bit-exact `imuq replay` work with the board. */
#ifndef IMUQ_DEVICE_H
#define IMUQ_DEVICE_H

#ifdef __cplusplus
extern "C" {
#endif

/** Brings up Serial, Wire and the data-ready interrupt and streams; does not return (call it from setup()). */
void imuq_device_run(void);

#ifdef __cplusplus
}
#endif

#endif
