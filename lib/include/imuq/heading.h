/* Heading from a magnetometer beside the 6-axis filter: settings (integer units), flags, method (the file's
 * documentation block follows). */
#ifndef IMUQ_HEADING_H
#define IMUQ_HEADING_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** @file
 * The 9-axis attitude is the 6-axis filter's (imuq/ahrs.h), turned about earth "up" by a heading offset delta
 * learnt from the magnetometer (heading_q16.h integer path, heading_f32.h float path; the same phases in both):
 * - each magnetometer sample is rotated into the 6-axis filter's earth frame (whose heading drifts by the gyro's
 *   vertical bias only); its horizontal part gives the disagreement with delta, and delta follows it with the
 *   time constant tau_mag_us: only heading is corrected, never inclination;
 * - disturbance: the field's norm and dip (low-passed over current_tau_us) are compared with a reference learnt
 *   online (over ref_tau_us, while undisturbed); a sample off by more than norm_tol_pct of the norm or dip_tol_mdeg
 *   of dip is rejected (IMUQ_HEADING_FLAG_DISTURBED) and delta is held: the heading is the gyro's meanwhile;
 *   until a first field is accepted there is no reference and no other heading to hold: delta follows the field
 *   at half the gain (a device switched on beside a magnet, or one fixed to it, still turns towards north as the
 *   body-fixed part averages out over its turns);
 * - a new field (a magnet moved, a vehicle parked elsewhere) is accepted when its norm, dip and heading in the
 *   6-axis earth frame stay constant (within the tolerances) while the body turns for new_field_us (the first
 *   field: constant for new_field_first_us, turning or not), and its norm is one the Earth can have (IMUQ_HEADING_FIELD_MIN_UT ..
 *   IMUQ_HEADING_FIELD_MAX_UT): a field that turns with the body (stuck readings, a magnet on the board) or ten
 *   times the Earth's is never taken for north; when the first field is taken with the heading off it by half
 *   heading_tol_mdeg or more, the fast start (a running mean over the first tau_mag) begins again towards it;
 * - the heading test: once a field is accepted, a sample whose heading disagrees with delta by more than
 *   heading_tol_mdeg, or with the heading where its run within the tolerances began by more than half that, is
 *   disturbed too (the 6-axis heading drifts by the vertical bias, a fraction of a degree per
 *   minute: a field that turns with the body, a magnet on the board, fails this test while its norm and dip may
 *   pass); the disturbance is never corrected towards, however long it lasts: only a new field accepted as above
 *   ends it;
 * - the vertical gyro bias: the 6-axis filter cannot see the bias about the axis that is vertical while the body
 *   moves (a drone that never rests), so its heading drifts and a proportional delta lags the drift by bias x
 *   tau_mag. While the field is accepted and undisturbed, the disagreement also feeds an integral term: a bias
 *   vector in body axes, learnt along the body's current "up" (bv += dis k / (16 tau_mag) up, k = dt / tau_mag:
 *   an over-damped second-order loop, the integral's time constant ~15 tau_mag) and each component kept within
 *   IMUQ_HEADING_BIAS_MAX_MRADPS; delta then also turns by (up . bv) dt. In body axes, not as one earth-frame
 *   rate: a body that tilts brings another axis, with its own bias, to the vertical. It is not used while
 *   disturbed (delta held);
 * - unusable samples (all zero, a component at or beyond IMUQ_HEADING_MAG_MAX_UT, non-finite, or the same bits
 *   as the sample before IMUQ_HEADING_STUCK_REPEATS times in a row: a stuck sensor) are skipped and flagged; without any magnetometer sample the attitude is the 6-axis filter's, bit for bit.
 * The magnetometer arrives at its own rate (dt_us since the previous magnetometer sample). Method and
 * measurements: docs/FILTER.md. */

/* Flags (return of update and imuq_heading_get_flags_*): "sample" flags describe the last update only. */
#define IMUQ_HEADING_FLAG_VALID      0x0001u /**< state: delta set from an accepted field (heading is magnetic) */
#define IMUQ_HEADING_FLAG_DISTURBED  0x0002u /**< state: the field differs from its reference: delta held */
#define IMUQ_HEADING_FLAG_NEW_FIELD  0x0004u /**< sample: a new field was accepted as the reference */
#define IMUQ_HEADING_FLAG_REJECTED   0x0008u /**< sample: not used (zero, saturated, non-finite, or before the
                                                  6-axis filter is initialised) */
#define IMUQ_HEADING_FLAG_DT_CLAMPED 0x0010u /**< sample: dt beyond 1 s, used as 1 s */

/** A magnetometer component at or beyond this (uT) is saturated (the Earth's field is 25-65 uT). */
#define IMUQ_HEADING_MAG_MAX_UT 4096
/** A sample with the bits of the one before, this many times in a row, is a stuck sensor's (rejected). */
#define IMUQ_HEADING_STUCK_REPEATS 3
/** Each component of the heading's bias estimate is kept within +- this (mrad/s; 50 mrad/s = 2.9 deg/s). */
#define IMUQ_HEADING_BIAS_MAX_MRADPS 50
/** A new field is accepted only with a norm from this (uT; the geomagnetic field is 22-67 uT at the surface) ... */
#define IMUQ_HEADING_FIELD_MIN_UT 10
/** ... to this (uT). */
#define IMUQ_HEADING_FIELD_MAX_UT 200

/** Integer bookkeeping of a heading state, part of both twins (touch only through the functions). */
typedef struct {
    uint32_t und_us;         /**< us within the reference's tolerances in a row (saturates) */
    uint32_t cand_us;        /**< us turning with the candidate field constant (saturates) */
    uint32_t pend_us;        /**< us of skipped samples, added to the next used one's dt */
    uint16_t flags;          /**< flags of the last update (the state flags persist) */
    uint16_t und_set_cs;     /**< settings' undisturbed_us, in 10 ms (rounded) */
    uint16_t new_cs;         /**< settings' new_field_us, in 10 ms */
    uint16_t new_first_cs;   /**< settings' new_field_first_us, in 10 ms */
    uint16_t start_n;        /**< fast start: samples used so far (0: over; the gain is at least 1 / n) */
    uint16_t dip_tol13;      /**< settings' dip_tol_mdeg, rad x 2^13 (rounded) */
    uint16_t hd_tol13;       /**< settings' heading_tol_mdeg, rad x 2^13 (rounded) */
    int16_t cand_hd13;       /**< the candidate field's heading in the 6-axis earth frame, rad x 2^13 */
    uint16_t last_hash;      /**< a hash of the last sample's bits (a stuck magnetometer repeats them) */
    uint8_t norm_tol_pct;    /**< settings' norm_tol_pct */
    uint8_t repeats;         /**< samples in a row with the last one's bits (saturates) */
} imuq_heading_core_t;

/** Settings of the heading module, shared by both arithmetics; imuq_heading_settings_default() /
 * IMUQ_HEADING_SETTINGS_DEFAULT give the documented defaults; init clamps out-of-range values to the range given. */
typedef struct {
    uint32_t tau_mag_us;         /**< heading correction time constant [100 ms, 600 s] (9 s; the integer twin
                                      keeps this and ref_tau_us as 2^32 / tau, rounded) */
    uint32_t current_tau_us;     /**< low-pass of the field's norm and dip [0, 10 s] (150 ms) */
    uint32_t ref_tau_us;         /**< reference norm and dip learnt over [1 s, 600 s] (20 s) */
    uint32_t norm_tol_pct;       /**< disturbed: norm off its reference by more than this % [1, 100] (10) */
    uint32_t dip_tol_mdeg;       /**< disturbed: dip off its reference by more than this [500, 90 000] (10 000) */
    uint32_t undisturbed_us;     /**< back to undisturbed after this long within the tolerances [0, 60 s] (0.5 s;
                                      this and the next two are kept at 10 ms resolution, rounded) */
    uint32_t new_field_us;       /**< a new field is accepted after this long constant while turning [1 s, 600 s]
                                      (20 s) */
    uint32_t new_field_first_us; /**< ... the first field [0, 600 s] (5 s) */
    uint32_t new_field_rate_mdps; /**< "turning": the gyro's low-pass beyond this, mdeg/s [0, 1 000 000] (20 000) */
    uint32_t heading_tol_mdeg;   /**< disturbed: heading off delta by more than this [1 000, 180 000] (20 000) */
} imuq_heading_settings_t;

/** The defaults, as a constant initialiser. */
#define IMUQ_HEADING_SETTINGS_DEFAULT {9000000u, 150000u, 20000000u, 10u, 10000u, 500000u, 20000000u, 5000000u, \
                                       20000u, 20000u}
/** The defaults, as an object. */
extern const imuq_heading_settings_t imuq_heading_settings_default_value;
/** Fill *s with the defaults (s must not be NULL). */
void imuq_heading_settings_default(imuq_heading_settings_t *s);
/** sizeof(imuq_heading_settings_t), for bindings that mirror the struct. */
size_t imuq_heading_settings_size(void);

#ifdef __cplusplus
}
#endif

#endif
