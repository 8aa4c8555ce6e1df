/** @file
 * Quaternion API: the float and Q16.16 twins (quat_*_f32 / quat_*_q16). */
#ifndef IMUQ_QUAT_H
#define IMUQ_QUAT_H

#include "imuq/quat_f32.h"
#include "imuq/quat_q16.h"

#endif
