/** @file
 * imuq release version: the one source of the version of the library, of the host package (host/pyproject.toml
 * reads these three lines), of the CMake, pkg-config and PlatformIO metadata and of the firmware's HELLO bytes. */
#ifndef IMUQ_VERSION_H
#define IMUQ_VERSION_H

#define IMUQ_VERSION_MAJOR 0 /**< major version number (integer literal) */
#define IMUQ_VERSION_MINOR 1 /**< minor version number (integer literal) */
#define IMUQ_VERSION_PATCH 0 /**< patch version number (integer literal) */

/** Helper of IMUQ_VERSION_STRING: "a.b.c" from its (already expanded) arguments. */
#define IMUQ_VERSION_STR_(a, b, c) #a "." #b "." #c
/** Helper of IMUQ_VERSION_STRING: expands its arguments, then IMUQ_VERSION_STR_. */
#define IMUQ_VERSION_XSTR_(a, b, c) IMUQ_VERSION_STR_(a, b, c)
/** The version as a string literal, "MAJOR.MINOR.PATCH". */
#define IMUQ_VERSION_STRING IMUQ_VERSION_XSTR_(IMUQ_VERSION_MAJOR, IMUQ_VERSION_MINOR, IMUQ_VERSION_PATCH)

#endif
