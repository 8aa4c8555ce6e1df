"""Simulated MPU-6050-like IMU: deterministic motion profiles with exact truth, and a sensor model.

Every profile is a trajectory: an attitude q(t) and a position p(t) in closed form, whose derivatives give what
the sensors read (the body rate from q, the specific force from p'' = a_lin); position and velocity stay bounded
(a drone that accelerates also brakes and holds station: Burst is a displacement with zero velocity at both ends,
the hover sines are position oscillations, Motion.position / Motion.velocity give them). The drone profile adds
motor vibration: lines of translational and angular vibration at the motors' frequencies and their harmonics,
evaluated at the sample times (so a sample rate below twice a line's frequency aliases it, as a real IMU without
an anti-alias filter does). A magnetic field (MagField: strength, inclination, declination, disturbance events in
the earth frame) gives the magnetometer, in uT in body axes.

Truth is closed form. Every profile's attitude is a product of rotations about fixed axes,
q(t) = exp(th_1(t) a_1/2) * ... * exp(th_n(t) a_n/2), with analytic angle functions th_i(t) (constants, ramps,
sines, smooth steps); so q(t) is exact to float64 rounding, and the analytic body rate is
w(t) = sum_i R(q_{i+1} ... q_n)^T th_i'(t) a_i.

The ideal gyro sample k is the constant body rate that carries the truth exactly from the previous sample time to
this one, w_k = log(q(t_{k-1})* q(t_k)) / dt_k (it equals the mean body rate over the interval to second order): the
replay convention "each sample's rate holds over the interval since the previous sample" then reproduces the truth
with float64 exponential-map integration. The accelerometer reads specific force in the body frame at t_k,
R(q)^T (a_lin + g z), g = 9.80665 m/s^2, ENU (a device at rest, level, reads +g on z).

Sensor model (noise=True, SensorModel): per-axis scale error, constant bias plus a random-walk (drifting) bias,
white noise from the datasheet densities over the Nyquist band, rounding to 16-bit counts at the chosen full-scale
range (the datasheet sensitivities, as lib/include/imuq/sensor.h) and saturation at -32768..32767; the reported SI values are counts * LSB.
noise=False: the ideal values unquantised (raw counts are still given, rounded and saturated).

Determinism: numpy Generator streams spawned from the seed, one for the motion schedule (drone manoeuvres), one
for the sensor, one for the magnetometer's noise and one for the magnetic disturbance schedule, so noise=False and
noise=True runs with the same seed share the same motion and field.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np
from numpy.typing import NDArray

from . import rotation as rot
from . import telemetry

G = 9.80665
DEG = math.pi / 180.0
GYRO_RANGES_DPS = (250, 500, 1000, 2000)
ACCEL_RANGES_G = (2, 4, 8, 16)
X = np.array([1.0, 0.0, 0.0])
Y = np.array([0.0, 1.0, 0.0])
Z = np.array([0.0, 0.0, 1.0])

F64 = NDArray[np.float64]


# Scale convention (shared with lib/include/imuq/sensor.h and the firmware): the datasheet's nominal sensitivities,
# 131, 65.5, 32.8, 16.4 LSB per deg/s and 16384 .. 2048 LSB per g (imuq.telemetry holds the one table).
GYRO_LSB_PER_DPS = dict(zip(GYRO_RANGES_DPS, telemetry.GYRO_LSB_PER_DPS))
ACCEL_LSB_PER_G = dict(zip(ACCEL_RANGES_G, telemetry.ACCEL_LSB_PER_G))


def gyro_lsb(range_dps: int) -> float:
    """Gyro resolution in rad/s per count at a full-scale range (1 / the datasheet's LSB per deg/s)."""
    if range_dps not in GYRO_RANGES_DPS:
        raise ValueError(f"gyro range must be one of {GYRO_RANGES_DPS} deg/s, got {range_dps}")
    return DEG / GYRO_LSB_PER_DPS[range_dps]


def accel_lsb(range_g: int) -> float:
    """Accelerometer resolution in m/s^2 per count at a full-scale range (range/32768 g: a power of two)."""
    if range_g not in ACCEL_RANGES_G:
        raise ValueError(f"accel range must be one of {ACCEL_RANGES_G} g, got {range_g}")
    return G / ACCEL_LSB_PER_G[range_g]


def quantize(values: F64, lsb: float) -> NDArray[np.int16]:
    """Round to the nearest count (numpy rounding, ties to even) and saturate to the int16 range."""
    c = np.round(np.asarray(values, dtype=np.float64) / lsb)
    return np.clip(c, -32768, 32767).astype(np.int16)


# ----------------------------------------------------------------------------------------------------------------
# Analytic scalar signals: value and time derivative, vectorised over a sorted time array.

class Term:
    def value(self, t: F64) -> F64:
        raise NotImplementedError

    def deriv(self, t: F64) -> F64:
        raise NotImplementedError


@dataclass
class Const(Term):
    c: float

    def value(self, t: F64) -> F64:
        return np.full_like(t, self.c)

    def deriv(self, t: F64) -> F64:
        return np.zeros_like(t)


@dataclass
class Ramp(Term):
    """rate * t."""
    rate: float

    def value(self, t: F64) -> F64:
        return self.rate * t

    def deriv(self, t: F64) -> F64:
        return np.full_like(t, self.rate)


@dataclass
class Sine(Term):
    """amp * (sin(2 pi f t + phase) - sin(phase)): zero at t = 0."""
    amp: float
    freq_hz: float
    phase: float = 0.0

    def value(self, t: F64) -> F64:
        return self.amp * (np.sin(2 * math.pi * self.freq_hz * t + self.phase) - math.sin(self.phase))

    def deriv(self, t: F64) -> F64:
        w = 2 * math.pi * self.freq_hz
        return self.amp * w * np.cos(w * t + self.phase)


@dataclass
class Steps(Term):
    """Sum of smooth steps (t must be sorted ascending): step j moves by total_j over [t0_j, t0_j + T_j] with
    s(u) = u - sin(2 pi u)/(2 pi): rate total/T (1 - cos 2 pi u), peak 2 total/T, zero rate and zero angular
    acceleration jump at both ends."""
    t0: List[float] = field(default_factory=list)
    dur: List[float] = field(default_factory=list)
    total: List[float] = field(default_factory=list)

    def add(self, t0: float, dur: float, total: float) -> None:
        self.t0.append(t0)
        self.dur.append(dur)
        self.total.append(total)

    def _eval(self, t: F64, derivative: bool) -> F64:
        out = np.zeros_like(t)
        if not self.t0 or t.shape[0] == 0:
            return out
        t0 = np.asarray(self.t0)
        end = t0 + np.asarray(self.dur)
        total = np.asarray(self.total)
        lo, hi = float(t[0]), float(t[-1])
        if not derivative:
            out += float(np.sum(total[end <= lo]))  # steps finished before this block
        after = np.zeros(t.shape[0] + 1)
        for j in np.nonzero((t0 < hi) & (end > lo))[0]:  # only the steps this block overlaps
            s0, d, tot = float(t0[j]), float(self.dur[j]), float(total[j])
            i0 = int(np.searchsorted(t, s0, side="right"))
            i1 = int(np.searchsorted(t, s0 + d, side="left"))
            u = (t[i0:i1] - s0) / d
            if derivative:
                out[i0:i1] += tot / d * (1.0 - np.cos(2 * math.pi * u))
            else:
                out[i0:i1] += tot * (u - np.sin(2 * math.pi * u) / (2 * math.pi))
                after[i1] += tot
        if not derivative:
            out += np.cumsum(after)[:-1]
        return out

    def value(self, t: F64) -> F64:
        return self._eval(t, False)

    def deriv(self, t: F64) -> F64:
        return self._eval(t, True)


@dataclass
class Signal:
    terms: List[Term]

    def value(self, t: F64) -> F64:
        out = np.zeros_like(t)
        for term in self.terms:
            out += term.value(t)
        return out

    def deriv(self, t: F64) -> F64:
        out = np.zeros_like(t)
        for term in self.terms:
            out += term.deriv(t)
        return out


@dataclass
class Burst:
    """A move of the position by disp (earth frame, m) over [t0, t0 + dur] that starts and ends at rest:
    p = disp s(u), s(u) = u - sin(2 pi u) / (2 pi) (Steps' smooth step), so the acceleration
    disp 2 pi / dur^2 sin(2 pi u) accelerates over the first half and brakes over the second (peak
    2 pi |disp| / dur^2); the velocity is zero at both ends."""
    t0: float
    dur: float
    disp: Tuple[float, float, float]

    @staticmethod
    def with_peak(t0: float, dur: float, peak_vec: Sequence[float]) -> "Burst":
        """The move whose acceleration peaks at peak_vec (m/s^2)."""
        return Burst(t0, dur, tuple(float(v) * dur * dur / (2 * math.pi) for v in peak_vec))  # type: ignore


@dataclass
class SineAccel:
    """Earth-frame linear acceleration amp * sin(2 pi f t + phase) along vec: the position oscillation
    -vec / (2 pi f)^2 sin(2 pi f t + phase) (bounded, zero mean velocity)."""
    vec: Tuple[float, float, float]
    freq_hz: float
    phase: float = 0.0


@dataclass
class Motion:
    """Attitude q(t) = prod_i exp(signal_i(t) axis_i / 2) and position p(t) (earth frame, m, relative to the
    start's mean): bursts (moves that brake to rest), the hover sines and the motor vibration (both position
    oscillations); the linear acceleration a_lin = p''."""
    factors: List[Tuple[F64, Signal]]
    bursts: List[Burst] = field(default_factory=list)
    accel_sines: List[SineAccel] = field(default_factory=list)
    vibration: List[SineAccel] = field(default_factory=list)

    def quat(self, t: F64) -> F64:
        t = np.asarray(t, dtype=np.float64)
        q = np.zeros(t.shape + (4,))
        q[..., 0] = 1.0
        for axis, sig in self.factors:
            q = rot.mul(q, rot.from_axis_angle(axis, sig.value(t)))
        return q

    def body_rate(self, t: F64) -> F64:
        """Analytic body-frame angular rate (rad/s)."""
        t = np.asarray(t, dtype=np.float64)
        w = np.zeros(t.shape + (3,))
        suffix = np.zeros(t.shape + (4,))
        suffix[..., 0] = 1.0
        for axis, sig in reversed(self.factors):
            w += rot.rotate_inv(suffix, sig.deriv(t)[..., None] * axis)
            suffix = rot.mul(rot.from_axis_angle(axis, sig.value(t)), suffix)
        return w

    def _translation(self, t: F64, order: int) -> F64:
        """The order-th time derivative of the position (0: m, 1: m/s, 2: m/s^2), earth frame; t sorted."""
        t = np.asarray(t, dtype=np.float64)
        out = np.zeros(t.shape + (3,))
        for s in self.accel_sines + self.vibration:
            w = 2 * math.pi * s.freq_hz
            ph = w * t + s.phase
            f = (-np.sin(ph) / (w * w), -np.cos(ph) / w, np.sin(ph))[order]
            out += f[..., None] * np.asarray(s.vec)
        for b in self.bursts:
            d = np.asarray(b.disp)
            i0 = int(np.searchsorted(t, b.t0, side="right"))
            i1 = int(np.searchsorted(t, b.t0 + b.dur, side="left"))
            u = (t[i0:i1] - b.t0) / b.dur
            tw = 2 * math.pi
            if order == 0:
                out[i0:i1] += (u - np.sin(tw * u) / tw)[:, None] * d
                out[i1:] += d  # held at the new station after the move
            elif order == 1:
                out[i0:i1] += ((1.0 - np.cos(tw * u)) / b.dur)[:, None] * d
            else:
                out[i0:i1] += (tw / (b.dur * b.dur) * np.sin(tw * u))[:, None] * d
        return out

    def position(self, t: F64) -> F64:
        """Earth-frame position (m), t sorted ascending."""
        return self._translation(t, 0)

    def velocity(self, t: F64) -> F64:
        """Earth-frame velocity (m/s), t sorted ascending."""
        return self._translation(t, 1)

    def lin_acc(self, t: F64) -> F64:
        """Earth-frame linear acceleration (m/s^2): the second derivative of the position; t sorted."""
        return self._translation(t, 2)

    def specific_force(self, t: F64, q: Optional[F64] = None) -> F64:
        """What an ideal accelerometer reads: R(q)^T (a_lin + g z), body frame, m/s^2."""
        if q is None:
            q = self.quat(t)
        return rot.rotate_inv(q, self.lin_acc(t) + G * Z)


# ----------------------------------------------------------------------------------------------------------------
# Profiles. Each builder takes the duration, a Generator (motion stream) and its parameters.

ProfileBuilder = Callable[..., Motion]


@dataclass
class Profile:
    name: str
    description: str
    builder: ProfileBuilder
    defaults: Dict[str, Any]


def _zyx(yaw: Signal, pitch: Signal, roll: Signal) -> List[Tuple[F64, Signal]]:
    return [(Z, yaw), (Y, pitch), (X, roll)]


def _static(duration: float, rng: np.random.Generator, roll_deg: float, pitch_deg: float,
            tremor_deg: float) -> Motion:
    a = tremor_deg * DEG
    return Motion(
        factors=_zyx(Signal([Sine(a, 7.3, 0.4), Sine(0.5 * a, 11.9, 1.1)]),
                     Signal([Const(pitch_deg * DEG), Sine(a, 8.7, 2.0), Sine(0.5 * a, 12.3, 0.3)]),
                     Signal([Const(roll_deg * DEG), Sine(a, 9.1, 0.9), Sine(0.5 * a, 10.7, 2.5)])),
        accel_sines=[SineAccel((0.02, 0.0, 0.0), 9.3), SineAccel((0.0, 0.02, 0.0), 10.1, 1.0),
                     SineAccel((0.0, 0.0, 0.03), 8.1, 2.0)])


def _slow(duration: float, rng: np.random.Generator, yaw_dps: float) -> Motion:
    return Motion(
        factors=_zyx(Signal([Ramp(yaw_dps * DEG), Sine(20 * DEG, 0.031)]),
                     Signal([Sine(25 * DEG, 0.043, 0.5)]),
                     Signal([Sine(30 * DEG, 0.05, 0.0), Sine(5 * DEG, 0.21, 1.0)])),
        accel_sines=[SineAccel((0.1, 0.0, 0.0), 0.13), SineAccel((0.0, 0.1, 0.0), 0.17, 1.0)])


def _drift(duration: float, rng: np.random.Generator, yaw_dps: float) -> Motion:
    return Motion(
        factors=_zyx(Signal([Ramp(yaw_dps * DEG), Sine(10 * DEG, 1 / 300.0)]),
                     Signal([Sine(5 * DEG, 1 / 137.0, 0.5)]),
                     Signal([Sine(6 * DEG, 1 / 91.0, 1.3)])))


def _constant(duration: float, rng: np.random.Generator, axis: Sequence[float], rate_dps: float) -> Motion:
    ax = np.asarray(axis, dtype=np.float64)
    n = float(np.linalg.norm(ax))
    if ax.shape != (3,) or not n > 0 or not math.isfinite(n):
        raise ValueError(f"axis must be 3 finite numbers, not all zero, got {tuple(axis)}")
    return Motion(factors=[(ax / n, Signal([Ramp(rate_dps * DEG)]))])


def _coning(duration: float, rng: np.random.Generator, half_angle_deg: float, freq_hz: float) -> Motion:
    # q(t) = Rz(W t) Rx(beta) Rz(-W t): the body z axis sweeps a cone of half-angle beta about earth z at freq_hz.
    w = 2 * math.pi * freq_hz
    return Motion(factors=[(Z, Signal([Ramp(w)])), (X, Signal([Const(half_angle_deg * DEG)])),
                           (Z, Signal([Ramp(-w)]))])


def _drone(duration: float, rng: np.random.Generator, max_rate_dps: float, burst_g: float, vibration_g: float,
           motor_hz: float) -> Motion:
    """Hover wobble plus a seeded schedule of flips (roll/pitch 360 deg), yaw spins and snap tilts, peak body rate
    up to about max_rate_dps; linear-acceleration bursts up to burst_g, each a dash that brakes to rest, held
    there, then a dash back to the station (position and velocity stay bounded); motor vibration of vibration_g RMS
    (translation) at four motors near motor_hz and their second harmonics, with 0.001 deg of angular vibration per
    line."""
    # independent streams for manoeuvres, bursts, phases and vibration: a longer run extends a shorter one unchanged
    rng_m, rng_b, rng_p = (np.random.default_rng(int(s)) for s in rng.integers(0, 2**63, size=3))
    rng_v = np.random.default_rng(int(rng.integers(0, 2**63)))
    yaw = Steps()
    pitch = Steps()
    roll = Steps()
    peak = max_rate_dps * DEG * 0.93  # leave room for the hover wobble on top
    t = 1.0
    while t < duration:
        kind = rng_m.choice(["roll_flip", "pitch_flip", "yaw_spin", "snap"], p=[0.3, 0.25, 0.2, 0.25])
        sign = 1.0 if rng_m.random() < 0.5 else -1.0
        if kind in ("roll_flip", "pitch_flip"):
            total = sign * 2 * math.pi
            dur = 2 * abs(total) / (peak * rng_m.uniform(0.85, 1.0))
            (roll if kind == "roll_flip" else pitch).add(t, dur, total)
        elif kind == "yaw_spin":
            total = sign * rng_m.uniform(math.pi, 3 * math.pi)
            dur = 2 * abs(total) / (peak * rng_m.uniform(0.5, 0.8))
            yaw.add(t, dur, total)
        else:
            total = sign * rng_m.uniform(20, 45) * DEG
            dur = 2 * abs(total) / (peak * rng_m.uniform(0.3, 0.6))
            hold = rng_m.uniform(0.2, 0.6)
            target = roll if rng_m.random() < 0.5 else pitch
            target.add(t, dur, total)
            target.add(t + dur + hold, dur, -total)
            dur = 2 * dur + hold
        t += dur + rng_m.uniform(1.0, 2.5)
    bursts = []
    t = 0.7
    peak_max = burst_g * G
    while t < duration:
        d = rng_b.uniform(0.2, 0.6)
        mag = rng_b.uniform(0.3, 1.0) * peak_max
        direction = rng_b.normal(size=3) * np.array([0.6, 0.6, 1.0])
        direction /= np.linalg.norm(direction)
        out = Burst.with_peak(t, d, mag * direction)
        hold = rng_b.uniform(0.3, 2.0)
        # the way back: a similar dash, never above burst_g
        d_back = rng_b.uniform(0.8, 1.25) * d
        d_back = max(d_back, math.sqrt(2 * math.pi * float(np.linalg.norm(out.disp)) / peak_max)
                     if peak_max > 0 else d_back)
        back = Burst(t + d + hold, d_back, tuple(-v for v in out.disp))  # type: ignore[arg-type]
        bursts += [out, back]
        t += d + hold + d_back + rng_b.uniform(1.0, 3.0)
    ph = rng_p.uniform(0, 2 * math.pi, size=6)
    # motor vibration: 4 motors spread +-6 % about motor_hz, each with its second harmonic at half the amplitude;
    # the lines' amplitudes give vibration_g RMS in all (sum of A^2 / 2 over the lines)
    freqs = np.concatenate([motor_hz * np.array([0.94, 0.98, 1.02, 1.06]),
                            2 * motor_hz * np.array([0.94, 0.98, 1.02, 1.06])])
    rel = np.concatenate([np.ones(4), np.full(4, 0.5)])
    amp = rel * vibration_g * G * math.sqrt(2.0 / float(np.sum(rel * rel)))
    vib = []
    vib_rot: List[List[Term]] = [[], [], []]
    for f, a in zip(freqs, amp):
        direction = rng_v.normal(size=3) * np.array([0.5, 0.5, 1.0])
        direction /= np.linalg.norm(direction)
        vib.append(SineAccel(tuple(a * direction), float(f), float(rng_v.uniform(0, 2 * math.pi))))
        for axis in range(3):
            vib_rot[axis].append(Sine(0.001 * DEG * (1.0 if vibration_g > 0 else 0.0), float(f),
                                      float(rng_v.uniform(0, 2 * math.pi))))
    return Motion(
        factors=_zyx(Signal([Sine(15 * DEG, 0.11, ph[0]), yaw] + vib_rot[2]),
                     Signal([Sine(10 * DEG, 0.37, ph[1]), Sine(3 * DEG, 1.3, ph[2]), pitch] + vib_rot[1]),
                     Signal([Sine(12 * DEG, 0.29, ph[3]), Sine(3 * DEG, 1.7, ph[4]), roll] + vib_rot[0])),
        bursts=bursts,
        accel_sines=[SineAccel((0.3, 0.0, 0.0), 0.23, ph[5]), SineAccel((0.0, 0.3, 0.1), 0.31, ph[0])],
        vibration=vib)


PROFILES: Dict[str, Profile] = {p.name: p for p in [
    Profile("static", "at rest, tilted (roll 4, pitch -3 deg), with 7-12 Hz tremor", _static,
            {"roll_deg": 4.0, "pitch_deg": -3.0, "tremor_deg": 0.02}),
    Profile("slow", "slow rotation: yaw ramp plus +-30 deg roll/pitch swings (< 25 deg/s)", _slow,
            {"yaw_dps": 10.0}),
    Profile("drone", "aggressive drone flight: flips and spins up to ~1000 deg/s, dashes up to 1.5 g that brake "
                     "and hold station, motor vibration (0.1 g RMS near 170 Hz and harmonics)",
            _drone, {"max_rate_dps": 1000.0, "burst_g": 1.5, "vibration_g": 0.1, "motor_hz": 170.0}),
    Profile("coning", "coning: body z sweeps a cone about earth z", _coning,
            {"half_angle_deg": 5.0, "freq_hz": 10.0}),
    Profile("drift", "long slow run for drift: ~0.5 deg/s yaw, slow small tilts", _drift, {"yaw_dps": 0.5}),
    Profile("constant", "constant rate about a fixed axis, from identity", _constant,
            {"axis": (1.0, 2.0, 3.0), "rate_dps": 90.0}),
]}


def make_motion(profile: str, duration_s: float, seed: int = 0, **params: Any) -> Motion:
    """The motion of a profile (the seed drives the drone schedule); params override the profile's defaults."""
    if profile not in PROFILES:
        raise ValueError(f"unknown profile {profile!r} (known: {', '.join(PROFILES)})")
    p = PROFILES[profile]
    unknown = set(params) - set(p.defaults)
    if unknown:
        raise ValueError(f"profile {profile!r} has no parameter {', '.join(sorted(unknown))}"
                         f" (it takes: {', '.join(p.defaults) or 'none'})")
    kw = dict(p.defaults)
    kw.update(params)
    motion_rng = np.random.default_rng(np.random.SeedSequence(seed).spawn(2)[0])
    return p.builder(float(duration_s), motion_rng, **kw)


# ----------------------------------------------------------------------------------------------------------------
# Magnetic field

@dataclass
class MagEvent:
    """A disturbance of the field: earth-frame vector vec (uT) * sin^2(pi u) over [t0, t0 + dur] (a steel
    structure, a car, a magnet passed by: the field's strength and dip change, then come back)."""
    t0: float
    dur: float
    vec: Tuple[float, float, float]


@dataclass
class MagField:
    """The Earth's field in ENU (uT): strength field_ut, inclination (dip, positive: the field points down, as in
    the northern hemisphere), declination (magnetic north east of true north, which is the truth's y axis: with a
    declination a 9-axis estimate's heading is off the truth by it unless corrected), plus disturbance events."""
    field_ut: float = 50.0
    inclination_deg: float = 60.0
    declination_deg: float = 0.0
    events: List[MagEvent] = field(default_factory=list)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.field_ut) and 0 < self.field_ut < 1000):
            raise ValueError(f"field strength must be in (0, 1000) uT, got {self.field_ut}")
        if not (math.isfinite(self.inclination_deg) and -90 <= self.inclination_deg <= 90):
            raise ValueError(f"inclination must be within -90..90 deg, got {self.inclination_deg}")
        if not (math.isfinite(self.declination_deg) and -180 <= self.declination_deg <= 180):
            raise ValueError(f"declination must be within -180..180 deg, got {self.declination_deg}")

    def reference(self) -> F64:
        """The undisturbed field (3,) ENU uT."""
        i, d = self.inclination_deg * DEG, self.declination_deg * DEG
        h = self.field_ut * math.cos(i)
        return np.array([h * math.sin(d), h * math.cos(d), -self.field_ut * math.sin(i)])

    def earth(self, t: F64) -> F64:
        """The field (n, 3) ENU uT at the sorted times t."""
        t = np.asarray(t, dtype=np.float64)
        b = np.broadcast_to(self.reference(), t.shape + (3,)).copy()
        for e in self.events:
            i0 = int(np.searchsorted(t, e.t0, side="right"))
            i1 = int(np.searchsorted(t, e.t0 + e.dur, side="left"))
            u = (t[i0:i1] - e.t0) / e.dur
            b[i0:i1] += (np.sin(math.pi * u) ** 2)[:, None] * np.asarray(e.vec)
        return b

    def disturbed(self, t: F64) -> NDArray[np.bool_]:
        """(n,) True inside a disturbance event."""
        t = np.asarray(t, dtype=np.float64)
        out = np.zeros(t.shape, bool)
        for e in self.events:
            out |= (t > e.t0) & (t < e.t0 + e.dur)
        return out


def mag_events(duration_s: float, count: int, strength_ut: float, seed: int = 0) -> List[MagEvent]:
    """count disturbance events spread over the run (one per equal slice, at a seeded place in it, 2-8 s long,
    strength_ut * 0.5..1 in a seeded direction), from the seed's own stream (the motion and noise unchanged)."""
    if count < 0:
        raise ValueError(f"the number of disturbance events must be >= 0, got {count}")
    rng = np.random.default_rng(np.random.SeedSequence(seed).spawn(4)[3])
    out = []
    if count == 0 or duration_s <= 0:
        return out
    slot = duration_s / count
    for k in range(count):
        dur = min(float(rng.uniform(2.0, 8.0)), 0.8 * slot)
        t0 = k * slot + float(rng.uniform(0.1, 0.9)) * (slot - dur)
        v = rng.normal(size=3)
        v *= strength_ut * float(rng.uniform(0.5, 1.0)) / float(np.linalg.norm(v))
        out.append(MagEvent(t0, dur, (float(v[0]), float(v[1]), float(v[2]))))
    return out


# ----------------------------------------------------------------------------------------------------------------
# Sensor model

@dataclass
class SensorModel:
    """MPU-6050-like error model. Densities from the datasheet (PS-MPU-6000A rev 3.4); biases and scale errors
    are those of a part after a factory-style calibration (raw datasheet tolerances, +-20 deg/s gyro offset and
    +-50 mg accel offset, would make any 6-axis filter's inclination meaningless)."""
    gyro_noise_density_dps: float = 0.005      # deg/s/sqrt(Hz) (datasheet: rate noise spectral density)
    accel_noise_density_ug: float = 400.0      # ug/sqrt(Hz) (datasheet: power spectral density)
    gyro_bias_sigma_dps: float = 0.5           # constant bias per axis, deg/s (1 sigma)
    gyro_bias_walk_dps: float = 0.003          # drifting bias: random walk, deg/s per sqrt(s)
    accel_bias_sigma_mg: float = 2.0           # constant bias per axis, mg (1 sigma)
    accel_bias_walk_mg: float = 0.02           # random walk, mg per sqrt(s)
    gyro_scale_sigma: float = 0.002            # relative scale error per axis (1 sigma)
    accel_scale_sigma: float = 0.002
    mag_noise_ut: float = 0.3                  # magnetometer white noise per sample, uT (1 sigma; QMC5883L-like)
    mag_hard_iron_ut: Tuple[float, float, float] = (0.0, 0.0, 0.0)   # m_raw = soft m + hard: an uncalibrated part
    mag_soft_iron: Tuple[float, ...] = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)  # row-major 3x3

    def ideal(self) -> "SensorModel":
        """No noise, bias or scale error; the magnetometer exact (no hard or soft iron)."""
        zero = {f.name: 0.0 for f in fields(self) if not f.name.startswith("mag_")}
        return SensorModel(**zero, mag_noise_ut=0.0)


@dataclass
class SimResult:
    """One simulated recording. gyro/accel are what the sensor reports (after the sensor model; = counts * LSB
    when noise is on), raw_* the int16 counts, truth_q the exact body->earth attitude at t."""
    t: F64                      # (N,) s
    t_us: NDArray[np.int64]     # (N,) integer microseconds (t = t_us / 1e6)
    gyro: F64                   # (N,3) rad/s
    accel: F64                  # (N,3) m/s^2
    raw_gyro: NDArray[np.int16]  # (N,3) counts
    raw_accel: NDArray[np.int16]  # (N,3) counts
    truth_q: F64                # (N,4) w,x,y,z body->earth
    true_gyro: F64              # (N,3) ideal gyro sample (rate carrying truth from t_{k-1} to t_k), rad/s
    true_accel: F64             # (N,3) ideal specific force at t_k, body frame, m/s^2
    gyro_bias: F64              # (N,3) the bias added (rad/s), zeros without noise
    mag: F64 = field(default_factory=lambda: np.zeros((0, 3)))       # (N,3) magnetometer, uT, body axes
    true_mag: F64 = field(default_factory=lambda: np.zeros((0, 3)))  # (N,3) the field in body axes, uT
    profile: str = ""
    rate_hz: float = 0.0
    seed: int = 0
    noise: bool = True
    gyro_range_dps: int = 2000
    accel_range_g: int = 16

    @property
    def gyro_lsb(self) -> float:
        return gyro_lsb(self.gyro_range_dps)

    @property
    def accel_lsb(self) -> float:
        return accel_lsb(self.accel_range_g)

    def __len__(self) -> int:
        return int(self.t.shape[0])


class Simulator:
    """Sequential sample source: next(n) returns the next n samples. Concatenating blocks gives exactly what one
    big block would (the noise streams are consumed in order), so a device model can pull samples as it goes."""

    def __init__(self, profile: str, rate_hz: float, duration_s: float = 3600.0, seed: int = 0,
                 noise: bool = True, gyro_range_dps: int = 2000, accel_range_g: int = 16,
                 sensor: Optional[SensorModel] = None, mag_field: Optional[MagField] = None,
                 **params: Any) -> None:
        if not (isinstance(rate_hz, (int, float)) and math.isfinite(rate_hz) and 0 < rate_hz <= 1e6):
            raise ValueError(f"rate must be a positive number of Hz up to 1e6, got {rate_hz}")
        if not (math.isfinite(duration_s) and duration_s >= 0):
            raise ValueError(f"duration must be a finite number of seconds >= 0, got {duration_s}")
        self.glsb = gyro_lsb(gyro_range_dps)
        self.alsb = accel_lsb(accel_range_g)
        self.profile, self.rate_hz, self.seed, self.noise = profile, float(rate_hz), int(seed), bool(noise)
        self.gyro_range_dps, self.accel_range_g = gyro_range_dps, accel_range_g
        self.motion = make_motion(profile, duration_s, seed, **params)
        self.model = sensor if sensor is not None else SensorModel()
        if not noise:
            self.model = self.model.ideal()
        rng = np.random.default_rng(np.random.SeedSequence(seed).spawn(2)[1])
        m = self.model
        self._rng = rng
        self._gyro_scale = 1.0 + m.gyro_scale_sigma * rng.standard_normal(3)
        self._accel_scale = 1.0 + m.accel_scale_sigma * rng.standard_normal(3)
        self._gyro_bias = m.gyro_bias_sigma_dps * DEG * rng.standard_normal(3)
        self._accel_bias = m.accel_bias_sigma_mg * 1e-3 * G * rng.standard_normal(3)
        self._walk = np.zeros(6)  # bias random-walk state (gyro rad/s, accel m/s^2)
        self.k = 0  # index of the next sample
        self.mag_field = mag_field if mag_field is not None else MagField()
        self.magnetometer = MagSensor(self.mag_field, self.model, seed, stream=2)

    def time_us(self, k: NDArray[np.int64]) -> NDArray[np.int64]:
        """Sample k's timestamp: round(k * 1e6 / rate) microseconds (so dt jitters by 1 us when 1e6/rate is not
        an integer, like a real timer)."""
        return np.floor(k * (1e6 / self.rate_hz) + 0.5).astype(np.int64)

    def next(self, n: int) -> SimResult:
        k = np.arange(self.k, self.k + n, dtype=np.int64)
        self.k += n
        t_us = self.time_us(k)
        t = t_us / 1e6
        t_prev = self.time_us(k - 1) / 1e6  # sample 0 also gets the rate over the interval before it
        q = self.motion.quat(t)
        q_prev = self.motion.quat(t_prev)
        dt = (t - t_prev)[:, None]
        w = rot.to_rotvec(rot.mul(rot.conj(q_prev), q)) / dt
        f = self.motion.specific_force(t, q)
        m, rng = self.model, self._rng
        nyq = math.sqrt(self.rate_hz / 2.0)
        gn = m.gyro_noise_density_dps * DEG * nyq
        an = m.accel_noise_density_ug * 1e-6 * G * nyq
        gw = m.gyro_bias_walk_dps * DEG * math.sqrt(1.0 / self.rate_hz)
        aw = m.accel_bias_walk_mg * 1e-3 * G * math.sqrt(1.0 / self.rate_hz)
        if self.noise:
            # one row of 12 normals per sample (gyro walk, accel walk, gyro noise, accel noise): blocks of any
            # size consume the stream identically
            z = rng.standard_normal((n, 12))
            # random walks accumulated sequentially from the run's start (bit-identical for any block split)
            walk = np.cumsum(np.vstack([self._walk, np.hstack([gw * z[:, 0:3], aw * z[:, 3:6]])]), axis=0)[1:]
            if n:
                self._walk = walk[-1].copy()
            gb = self._gyro_bias + walk[:, 0:3]
            ab = self._accel_bias + walk[:, 3:6]
            g_meas = self._gyro_scale * w + gb + gn * z[:, 6:9]
            a_meas = self._accel_scale * f + ab + an * z[:, 9:12]
            raw_g, raw_a = quantize(g_meas, self.glsb), quantize(a_meas, self.alsb)
            gyro, accel = raw_g * self.glsb, raw_a * self.alsb
        else:
            gb = np.zeros((n, 3))
            raw_g, raw_a = quantize(w, self.glsb), quantize(f, self.alsb)
            gyro, accel = w.copy(), f.copy()
        true_m, meas_m = self.magnetometer.sample(t, q)
        return SimResult(t=t, t_us=t_us, gyro=gyro, accel=accel, raw_gyro=raw_g, raw_accel=raw_a, truth_q=q,
                         true_gyro=w, true_accel=f, gyro_bias=gb, mag=meas_m, true_mag=true_m,
                         profile=self.profile, rate_hz=self.rate_hz,
                         seed=self.seed, noise=self.noise, gyro_range_dps=self.gyro_range_dps,
                         accel_range_g=self.accel_range_g)


class MagSensor:
    """The magnetometer: m_raw = soft (R(q)^T B_earth(t)) + hard + white noise (SensorModel's mag_* fields), uT,
    body axes. Its noise comes from its own stream of the seed (stream 2: the samples beside the IMU's; stream 4:
    a separate file at its own rate), consumed in order (blocks concatenate to one run)."""

    def __init__(self, mag_field: MagField, model: SensorModel, seed: int = 0, stream: int = 2) -> None:
        self.field, self.model = mag_field, model
        self._rng = np.random.default_rng(np.random.SeedSequence(seed).spawn(5)[stream])
        self._soft = np.asarray(model.mag_soft_iron, np.float64).reshape(3, 3)
        self._hard = np.asarray(model.mag_hard_iron_ut, np.float64).reshape(3)

    def sample(self, t: F64, q: F64) -> Tuple[F64, F64]:
        """(true field in body axes (n, 3), measured (n, 3)) at the sorted times t with attitudes q (n, 4)."""
        true_m = rot.rotate_inv(q, self.field.earth(t))
        z = self._rng.standard_normal((len(t), 3))
        meas = true_m @ self._soft.T + self._hard + self.model.mag_noise_ut * z
        return true_m, meas


def sample_count(rate_hz: float, duration_s: float) -> int:
    """Samples at t = 0, 1/rate, ... while t < duration (at least one)."""
    return max(1, int(math.ceil(duration_s * rate_hz - 1e-9)))


def simulate(profile: str, rate_hz: float, duration_s: float, seed: int = 0, noise: bool = True,
             gyro_range_dps: int = 2000, accel_range_g: int = 16, *, sensor: Optional[SensorModel] = None,
             mag_field: Optional[MagField] = None, **params: Any) -> SimResult:
    """Simulate `duration_s` seconds of `profile` sampled at `rate_hz` (see the module docstring).
    Keyword extras: sensor (a SensorModel), mag_field (a MagField; default 50 uT, dip 60 deg, no declination, no
    disturbance) and the profile's parameters (PROFILES[name].defaults)."""
    s = Simulator(profile, rate_hz, duration_s, seed, noise, gyro_range_dps, accel_range_g, sensor, mag_field,
                  **params)
    return s.next(sample_count(s.rate_hz, duration_s))
