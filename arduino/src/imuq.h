/** @file
 * The imuq library for Arduino sketches: the whole C API (imuq/imuq.h; C linkage from C++). */
#ifndef IMUQ_ARDUINO_H
#define IMUQ_ARDUINO_H

#include "imuq/imuq.h"

#endif
