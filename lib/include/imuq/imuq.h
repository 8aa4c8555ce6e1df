/** @file
 * imuq umbrella header: includes the whole public API. */
#ifndef IMUQ_IMUQ_H
#define IMUQ_IMUQ_H

#include "imuq/version.h"
#include "imuq/types.h"
#include "imuq/q16.h"
#include "imuq/quat.h"
#include "imuq/frame.h"
#include "imuq/sensor.h"
#include "imuq/integrate_q16.h"
#include "imuq/integrate_f32.h"
#include "imuq/ahrs_q16.h"
#include "imuq/ahrs_f32.h"
#include "imuq/heading_q16.h"
#include "imuq/heading_f32.h"
#include "imuq/magcal.h"
#include "imuq/convention.h"

#endif
