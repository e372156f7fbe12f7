"""Online identification of bridge frequencies from the test car's IMU stream.

The estimator the ROS node runs, and that ``vbi identify`` runs on a bag: the same code, so a
live run, a replay and an offline pass over the same samples give the same estimates.

Samples of one IMU channel (body y, "lateral", or body z, "vertical"; specific force in
m/s^2) are kept, by the stamps they arrive with (irregular, with gaps: a field IMU's;
each analysis puts them on a uniform grid first, :mod:`sim_core.sensors.resample`), while
the car is on the bridge, which the odometry tells: an IMU sample at
time ``t`` is classified by the car's station ``x(t)`` interpolated linearly between the
odometry samples around ``t``, and only once odometry has reached ``t`` — so the result does
not depend on how the two streams interleave in transport. Every ``hop_s`` of on-bridge
record, the last ``window_s`` (at least ``min_window_s``) is Hann-windowed, zero-padded and
transformed (:func:`~sim_core.identify.spectrum.amplitude_spectrum`), and the largest peaks in
the band are refined by log-parabolic interpolation (Yang et al. 2004's indirect method reads
the bridge frequencies off these peaks; the seed's Fig. 8). When the car leaves the bridge a
final estimate of the whole crossing (capped at ``window_s``) is made. A jump back in time
(a looping replay) resets everything.

Two methods (``method``):

* ``"welch"`` (default; issue #8): the record is cut into ``segment_s`` windows overlapping
  by ``overlap_fraction``, whose periodograms are averaged (:mod:`~sim_core.identify.
  averaging`), over the crossing so far and, with ``combine_passes``, over every completed
  crossing since the last reset. Each estimate reports how many windows and passes it
  combined. With ``remove_vehicle``, the test car's own response is first taken out. On the
  lateral channel the averaged signal is the lateral contact-point acceleration recovered
  from the IMU's lateral specific force and gyro through the car's known sway equation
  (:mod:`~sim_core.identify.vehicle_removal`, after Yang et al. 2018's contact-point
  response), which cancels the car's resonances. On the vertical channel it is the front
  axle's deck acceleration from the car's bounce and pitch rows, with the road profile
  cancelled by the two axles (``cancel_roughness``; the car's speed is the least-squares
  slope of its stations over the pass, :mod:`~sim_core.identify.vertical_contact`). The
  estimator then needs the car's model (:meth:`OnlineEstimator.for_scenario`). On the
  lateral channel with ``wind_compensation``, the car's response to the wind on its own body
  is taken out too, from the roof anemometer's readings (:meth:`OnlineEstimator.add_anemometer`;
  :mod:`~sim_core.identify.wind_compensation`: side-force coefficients fitted per pass, no
  aerodynamic data of the car assumed); a pass without anemometer readings is analysed
  without it (``Estimate.wind_compensated`` says which). Peaks carry
  the confidence of :mod:`~sim_core.identify.confidence` (SNR over a statistical threshold,
  prominence, support and spread across windows): *confirmed* or *tentative*. With
  ``span_breaks_m`` (the map's pylons and piers; :meth:`EstimatorConfig.for_map` sets them
  on the lateral channel) each span's parts of the passes are averaged too, and a peak
  that one span's average confirms confirms the whole average's peak within ``near_hz``,
  or is added: a mode that lives on one span (KPH's L2 on the side span) is confirmed from
  that span's windows (docs/estimator.md, "Confirms span by span").
* ``"window"``: one Hann-windowed record of at most ``window_s`` (the paper's single FFT of
  a crossing). Confidence (approximate, a heuristic): ``snr_db`` is the peak over the
  median amplitude of the band, ``confidence = clip((snr_db - 3) / 12, 0, 1)``; a peak is
  *confirmed* when its confidence reaches ``confirm_confidence`` and the previous estimate
  had a peak within ``stability_hz``.

Prominence is scipy.signal's topographic prominence of the peak bin of the amplitude
spectrum, in the channel's unit. For ``"welch"``, ``confidence`` is the SNR's margin over
the confirmation threshold mapped to 0..1 (0.5 at the threshold, 1 at 6 dB above it),
times the support, a heuristic summary of the measures that decide the status.
"""

from __future__ import annotations

from array import array
from collections import deque
from dataclasses import dataclass, field, replace
from itertools import pairwise
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.signal import peak_prominences

from sim_core.config import ConfigBase, param
from sim_core.errors import ConfigError
from sim_core.identify.averaging import AveragedSpectrum, AveragingConfig, average_psd, combine
from sim_core.identify.confidence import ConfidenceConfig, assess_peaks
from sim_core.identify.errors import IdentifyError
from sim_core.identify.gating import gap_gate
from sim_core.identify.spectrum import Spectrum, amplitude_spectrum, find_peaks_in_band
from sim_core.identify.vehicle_removal import LateralContactModel, recover_lateral_contact
from sim_core.identify.vertical_contact import (
    VerticalContactModel,
    VerticalRecoveryConfig,
    recover_vertical_contact,
)
from sim_core.identify.wind_compensation import compensate_wind, side_force_regressors
from sim_core.sensors.resample import gap_mask, uniform_grid

NS_PER_S = 1_000_000_000
CHANNEL_AXIS = {"lateral": 1, "vertical": 2}
#: How far (sim time) the IMU may run ahead of the last anemometer reading before the
#: estimator stops holding IMU samples back for the wind record, ns: a replay at 10 times
#: real time on a busy machine delivers the anemometer up to a few wall seconds behind the
#: IMU (2 s of sim time was not enough), while an anemometer that has stopped is given up on.
WIND_WAIT_NS = 30 * NS_PER_S
#: Window of one periodogram for the vertical channel (``EstimatorConfig.vertical``), s.
VERTICAL_SEGMENT_S = 24.0


@dataclass(frozen=True, kw_only=True)
class EstimatorConfig(ConfigBase):
    """Sliding-window FFT estimator settings (ROS parameters of the estimator node)."""

    channel: str = param(
        "lateral", doc="IMU channel: body y or body z", choices=("lateral", "vertical")
    )
    window_s: float = param(30.0, unit="s", doc="longest analysed record", gt=0.0)
    min_window_s: float = param(
        10.0, unit="s", doc="shortest record that gives an estimate", gt=0.0
    )
    hop_s: float = param(1.0, unit="s", doc="sim time between estimates", gt=0.0)
    band_low_hz: float = param(0.3, unit="Hz", doc="lower edge of the search band", ge=0.0)
    band_high_hz: float = param(2.0, unit="Hz", doc="upper edge of the search band", gt=0.0)
    peak_count: int = param(
        4,
        doc="peaks reported per estimate (lateral: L1 and L2 among the car's and the other "
        "modes' peaks; vertical: 2)",
        ge=1,
        le=16,
    )
    pad_factor: int = param(8, doc="zero padding: FFT length >= pad_factor x record", ge=1, le=64)
    bridge_start_m: float = param(0.0, unit="m", doc="station where the deck begins (map x)")
    bridge_end_m: float = param(510.0, unit="m", doc="station where the deck ends (map x)")
    span_breaks_m: tuple[float, ...] = param(
        (),
        unit="m",
        doc="stations where one span ends and the next begins (the map's pylons and piers): "
        "method welch also averages and confirms peaks span by span",
    )
    stability_hz: float = param(
        0.02, unit="Hz", doc="peak drift allowed between estimates", gt=0.0
    )
    confirm_confidence: float = param(
        0.5, doc="confidence needed to confirm a peak (method window)", ge=0.0, le=1.0
    )
    method: str = param(
        "welch",
        doc="welch: windows and passes averaged; window: one record of window_s",
        choices=("welch", "window"),
    )
    segment_s: float = param(
        12.0, unit="s", doc="window of one periodogram (method welch)", gt=0.0
    )
    overlap_fraction: float = param(
        0.5, doc="overlap of successive periodogram windows (method welch)", ge=0.0, lt=1.0
    )
    combine_passes: bool = param(
        True, doc="average over every crossing since the last reset (method welch)"
    )
    remove_vehicle: bool = param(
        True,
        doc="method welch: analyse the contact-point response (the car's own sway and roll, "
        "or bounce and pitch, removed through its model)",
    )
    cancel_roughness: bool = param(
        True,
        doc="vertical channel with remove_vehicle: cancel the road profile with the two "
        "axles (the car's speed from the odometry)",
    )
    floor_halfwidth_hz: float = param(
        0.0,
        unit="Hz",
        doc="method welch: each peak's noise floor is the median PSD within this distance "
        "of it (ConfidenceConfig.floor_halfwidth_hz); 0: the whole band's median",
        ge=0.0,
    )
    wind_compensation: bool = param(
        True,
        doc="lateral channel with remove_vehicle: take out the car's response to the wind on "
        "its body, from the roof anemometer (side-force coefficients fitted per pass)",
    )

    def check(self) -> None:
        if self.band_high_hz <= self.band_low_hz:
            raise ConfigError(
                f"band_high_hz = {self.band_high_hz} must exceed band_low_hz = {self.band_low_hz}"
            )
        if self.min_window_s > self.window_s:
            raise ConfigError(
                f"min_window_s = {self.min_window_s} exceeds window_s = {self.window_s}"
            )
        if self.bridge_end_m <= self.bridge_start_m:
            raise ConfigError("bridge_end_m must exceed bridge_start_m")
        breaks = self.span_breaks_m
        if any(b <= a for a, b in pairwise(breaks)) or any(
            not self.bridge_start_m < b < self.bridge_end_m for b in breaks
        ):
            raise ConfigError(
                f"span_breaks_m = {list(breaks)} must increase strictly inside the deck "
                f"({self.bridge_start_m:g}, {self.bridge_end_m:g}) m"
            )

    @property
    def removes_vehicle(self) -> bool:
        """The contact-point response is analysed (method welch and remove_vehicle)."""
        return self.method == "welch" and self.remove_vehicle

    @property
    def compensates_wind(self) -> bool:
        """The lateral contact response is wind-compensated when anemometer data come."""
        return self.removes_vehicle and self.channel == "lateral" and self.wind_compensation

    @classmethod
    def vertical(cls, **overrides: Any) -> EstimatorConfig:
        """Settings for the vertical channel: band 0.2-0.65 Hz and ``VERTICAL_SEGMENT_S``
        windows; ``overrides`` win.

        The band: the first vertical mode of a long-span deck lies below the lateral
        default's 0.3 Hz (KPH: V1 0.280 Hz, V2 0.543 Hz), and on KPH a main-span vertical mode
        (0.692 Hz), a pylon mode (0.696 Hz) and the main span's torsion (0.754 Hz) dominate
        the vertical channel above (the car rides 9.75 m off the deck's axis, so torsion
        moves it up and down); widen the band to see them. The
        windows: 24 s, about one crossing at 72 km/h, separate V1 from V2 (a 12 s Hann
        window's main lobe, +-0.17 Hz, merges them).
        """
        values: dict[str, Any] = {
            "channel": "vertical",
            "band_low_hz": 0.2,
            "band_high_hz": 0.65,
            "segment_s": VERTICAL_SEGMENT_S,
            "peak_count": 2,
        }
        values.update(overrides)
        return cls(**values)

    @classmethod
    def for_channel(cls, channel: str, **overrides: Any) -> EstimatorConfig:
        """The defaults of ``channel`` ("lateral": the class defaults; "vertical":
        :meth:`vertical`) with ``overrides``.

        Raises:
            ConfigError: an unknown channel.
        """
        if channel == "vertical":
            return cls.vertical(**overrides)
        return cls(**{"channel": channel, **overrides})

    @classmethod
    def for_map(cls, channel: str, scenario: Any, **overrides: Any) -> EstimatorConfig:
        """The defaults of ``channel`` (:meth:`for_channel`) on ``scenario``'s map: the deck
        from 0 to its length, and on the lateral channel its spans (``span_breaks_m``: the
        pylon), so that a mode that lives on one span is confirmed from that span's records;
        ``overrides`` win (a deck narrowed by ``bridge_start_m`` / ``bridge_end_m`` keeps
        the map's breaks that lie inside it). On the lateral channel a test car without a
        sway DOF (the sprung mass of the paper's eq. 1) is not removed
        (``remove_vehicle = False``): it has no sway and roll to remove.

        Raises:
            ConfigError: an unknown channel.
        """
        values: dict[str, Any] = {"bridge_end_m": float(scenario.deck_length_m)}
        if channel == "lateral" and not _has_sway(scenario):
            values["remove_vehicle"] = False  # no sway and roll to remove (eq. 1's mass)
        values.update(overrides)
        if channel == "lateral" and "span_breaks_m" not in overrides:
            values["span_breaks_m"] = breaks_inside(
                getattr(scenario, "span_breaks_m", ()),
                values.get("bridge_start_m", 0.0),
                values["bridge_end_m"],
            )
        return cls.for_channel(channel, **values)

    def averaging(self) -> AveragingConfig:
        """The Welch settings of method welch."""
        return AveragingConfig(
            window_s=self.segment_s,
            overlap_fraction=self.overlap_fraction,
            pad_factor=self.pad_factor,
            band_low_hz=self.band_low_hz,
            band_high_hz=self.band_high_hz,
            peak_count=self.peak_count,
            # A record shorter than a window is used whole once it gives an estimate.
            min_segment_s=min(self.min_window_s, self.segment_s),
        )


@dataclass(frozen=True)
class PeakResult:
    """One identified peak; amplitude and prominence in the channel's unit (m/s^2)."""

    frequency_hz: float
    amplitude: float
    prominence: float
    snr_db: float
    confidence: float
    confirmed: bool


@dataclass(frozen=True)
class Estimate:
    """An estimate over one analysed record.

    Attributes:
        window_start_ns, window_end_ns: sim time of the first and last sample analysed.
        window_length_s: record length (samples x spacing).
        sample_rate_hz: rate inferred from the sample stamps.
        peaks: sorted by frequency.
        spectrum: the amplitude spectrum analysed.
        final: made at the end of a crossing, over the whole crossing.
        pass_index: 0-based count of crossings since the last reset.
        windows_combined, passes_combined: periodograms and crossings averaged (1 and 1
            for method window).
        wind_compensated: the car's response to the wind on its body was taken out of the
            current crossing's record (anemometer readings covered it).
    """

    window_start_ns: int
    window_end_ns: int
    window_length_s: float
    sample_rate_hz: float
    peaks: tuple[PeakResult, ...]
    spectrum: Spectrum
    final: bool
    pass_index: int
    windows_combined: int = 1
    passes_combined: int = 1
    wind_compensated: bool = False


@dataclass
class _Pass:
    """The current crossing's on-bridge samples, in typed buffers (an estimate copies them
    into arrays at C speed; a list of floats or of pairs converts a hundred times slower).
    ``gyro`` holds (roll rate, pitch rate, yaw rate) triples interleaved, only when the car is
    removed."""

    t_ns: array[int] = field(default_factory=lambda: array("q"))
    value: array[float] = field(default_factory=lambda: array("d"))
    gyro: array[float] = field(default_factory=lambda: array("d"))
    x_m: array[float] = field(default_factory=lambda: array("d"))
    last_hop_ns: int | None = None
    #: Without hop estimates: each hop's samples and last anemometer stamp (None: none yet).
    hops: list[tuple[int, int | None]] = field(default_factory=list)


def _column(buffer: array[Any], dtype: type[np.generic], n: int, width: int = 1) -> NDArray[Any]:
    """The first ``n`` rows of a buffer as a new array ((n,), or (n, width) interleaved)."""
    out = np.frombuffer(buffer, dtype=dtype, count=n * width).copy()
    return out.reshape(n, width) if width > 1 else out


class OnlineEstimator:
    """Feed IMU and odometry samples in any interleaving; collect estimates as they come.

    Both ``add_*`` methods return the estimates that the new sample completed (often none).

    With ``hop_estimates=False`` only the final estimate of each crossing is made (an offline
    scoring reads nothing else): it is the one the estimator makes with its hop estimates,
    bit for bit. Of the hops a final depends on, only those are analysed when it is made:
    method window confirms the final's peaks against the last hop's, and method welch
    combines a crossing whose final estimate fails with the average of its latest hop that
    gave one.
    """

    def __init__(
        self,
        config: EstimatorConfig,
        vehicle: LateralContactModel | VerticalContactModel | None = None,
        *,
        mast_height_m: float = 0.0,
        hop_estimates: bool = True,
    ) -> None:
        """Args:
            config: the settings.
            vehicle: the test car's sway equation (lateral channel) or bounce and pitch
                rows (vertical channel) and IMU mount, needed when ``config.removes_vehicle``
                (see :meth:`for_scenario`).
            mast_height_m: the anemometer head above the mass centre, m (for the wind
                compensation: its sway from the body's roll is taken out).
            hop_estimates: False: only the crossings' final estimates are made (the same
                finals; see the class docstring).

        Raises:
            IdentifyError: the vehicle is needed but not given, or is not the channel's.
        """
        if config.removes_vehicle and vehicle is None:
            raise IdentifyError(
                "remove_vehicle needs the test car's model: build the estimator with "
                "OnlineEstimator.for_scenario(config, scenario), or set remove_vehicle false"
            )
        wanted = CONTACT_MODEL[config.channel]
        if config.removes_vehicle and not isinstance(vehicle, wanted):
            raise IdentifyError(
                f"the {config.channel} channel needs a {wanted.__name__}, not "
                f"{type(vehicle).__name__}"
            )
        self.config = config
        self.vehicle = vehicle if config.removes_vehicle else None
        self.mast_height_m = float(mast_height_m)
        self.hop_estimates = bool(hop_estimates)
        self._axis = CHANNEL_AXIS[config.channel]
        self._averaging = config.averaging()
        self._hop_ns = round(config.hop_s * NS_PER_S)
        self.reset()

    @classmethod
    def for_scenario(
        cls, config: EstimatorConfig, scenario: Any, *, hop_estimates: bool = True
    ) -> OnlineEstimator:
        """An estimator that knows ``scenario``'s test car and IMU mount (for
        ``remove_vehicle``; the model is taken only when the config uses it)."""
        if not config.removes_vehicle:
            return cls(config, None, hop_estimates=hop_estimates)
        anemometer = getattr(scenario, "anemometer", None)
        return cls(
            config,
            CONTACT_MODEL[config.channel].from_scenario(scenario),
            mast_height_m=anemometer.mount_z_m if anemometer is not None else 0.0,
            hop_estimates=hop_estimates,
        )

    def reset(self) -> None:
        """Forget all samples and estimates (also done on a jump back in time)."""
        self._pending: deque[tuple[int, float, float, float, float]] = deque()
        self._odom: deque[tuple[int, float]] = deque()
        self._wind: deque[tuple[int, tuple[float, float, float]]] = deque()
        self._last_wind_ns: int | None = None
        self._pass = _Pass()
        self._on_bridge = False
        self._passes = 0
        self._last_imu_ns: int | None = None
        self._last_odom_ns: int | None = None
        self._previous_peaks: tuple[PeakResult, ...] = ()
        self._completed: list[AveragedSpectrum] = []
        self._pass_average: AveragedSpectrum | None = None
        # per span of the map (span_breaks_m): the completed crossings' and the current one's
        self._completed_spans: list[list[AveragedSpectrum]] = [
            []
            for _ in range(len(self.config.span_breaks_m) + 1 if self.config.span_breaks_m else 0)
        ]
        self._span_averages: list[AveragedSpectrum | None] = []
        self.resets = getattr(self, "resets", -1) + 1

    @property
    def passes_completed(self) -> int:
        """Crossings completed since the last reset."""
        return self._passes

    @property
    def pass_spectra(self) -> tuple[AveragedSpectrum, ...]:
        """Method welch with ``combine_passes``: each completed crossing's own averaged
        spectrum, in order (for :func:`~sim_core.identify.confidence.jackknife_frequency`);
        empty otherwise."""
        return tuple(self._completed)

    def add_imu(
        self,
        t_ns: int,
        specific_force_mps2: NDArray[np.float64],
        angular_velocity_rps: NDArray[np.float64] | None = None,
    ) -> list[Estimate]:
        """Add one IMU sample (body FLU specific force, m/s^2, and angular velocity, rad/s)
        stamped ``t_ns``; the angular velocity is needed when the car is removed.

        Raises:
            IdentifyError: the car is removed and no angular velocity is given.
        """
        if self._last_imu_ns is not None and t_ns < self._last_imu_ns:
            self.reset()
        self._last_imu_ns = t_ns
        if self.vehicle is None:
            self._pending.append((t_ns, float(specific_force_mps2[self._axis]), 0.0, 0.0, 0.0))
        else:
            if angular_velocity_rps is None:
                raise IdentifyError("remove_vehicle needs the IMU's angular velocity")
            rate = angular_velocity_rps
            value = float(specific_force_mps2[self._axis])
            yaw = float(rate[2]) if len(rate) > 2 else 0.0
            self._pending.append((t_ns, value, float(rate[0]), float(rate[1]), yaw))
        return self._drain()

    def add_anemometer(self, t_ns: int, relative_body_mps: NDArray[np.float64]) -> list[Estimate]:
        """Add one roof-anemometer reading: the air velocity relative to the car (3,) body
        FLU, m/s (``/vehicle/anemometer``); used only when the wind is compensated.

        Once a reading has come, IMU samples are analysed only when the anemometer has
        reached their stamp too (as with the odometry), so the estimates do not depend on
        how the streams interleave; if the IMU runs :data:`WIND_WAIT_NS` ahead of the last
        reading, the estimator stops waiting for it.
        """
        if not self.config.compensates_wind:
            return []
        if self._last_wind_ns is not None and t_ns <= self._last_wind_ns:
            if t_ns < self._last_wind_ns:  # a looping replay: start the wind record again
                self._settle_hops()
                self._wind.clear()
            else:
                return []
        self._last_wind_ns = t_ns
        r = relative_body_mps
        self._wind.append((t_ns, (float(r[0]), float(r[1]), float(r[2]))))
        out = self._drain()
        if not self._on_bridge:
            # Off the deck, only readings from the oldest IMU sample still to analyse on can
            # be needed (the next crossing's record starts at one of them).
            oldest = self._pending[0][0] if self._pending else self._last_imu_ns
            while oldest is not None and len(self._wind) > 1 and self._wind[1][0] <= oldest:
                self._wind.popleft()
        return out

    def _wind_record(
        self, t: NDArray[np.int64], until_ns: int | None = None
    ) -> NDArray[np.float64] | None:
        """The anemometer interpolated to the stamps ``t`` (K, 3), or None when its readings
        do not cover them (to within one reading's spacing at either end); ``until_ns``:
        only the readings stamped up to it (those a past hop had)."""
        while len(self._wind) > 1 and self._wind[1][0] <= t[0]:
            self._wind.popleft()
        readings = self._wind if until_ns is None else [w for w in self._wind if w[0] <= until_ns]
        if len(readings) < 4:
            return None
        stamps = np.fromiter((w[0] for w in readings), dtype=np.int64, count=len(readings))
        spacing = int(np.median(np.diff(stamps)))
        if stamps[0] > t[0] + spacing or stamps[-1] < t[-1] - spacing:
            return None
        values = np.array([w[1] for w in readings], dtype=np.float64)
        tt = (t - t[0]).astype(np.float64)
        ts = (stamps - t[0]).astype(np.float64)
        return np.column_stack([np.interp(tt, ts, values[:, k]) for k in range(3)])

    def add_odometry(self, t_ns: int, x_m: float) -> list[Estimate]:
        """Add one odometry sample: the car's station along the deck axis (map x), m."""
        if self._last_odom_ns is not None and t_ns < self._last_odom_ns:
            self.reset()
        if self._last_odom_ns is not None and t_ns == self._last_odom_ns:
            return []
        self._last_odom_ns = t_ns
        self._odom.append((t_ns, float(x_m)))
        return self._drain()

    def _drain(self) -> list[Estimate]:
        """Analyse the pending IMU samples that odometry (and the anemometer, while it is
        waited for) has reached: the hot path, called for every sample of every stream."""
        pending = self._pending
        limit = self._last_odom_ns
        if limit is None or not pending:
            return []
        # an IMU sample later than the last anemometer reading waits for it, unless the IMU
        # is WIND_WAIT_NS ahead (neither stamp changes while draining)
        wind = self._last_wind_ns
        if (
            wind is not None
            and wind < limit
            and (self._last_imu_ns is None or self._last_imu_ns - wind < WIND_WAIT_NS)
        ):
            limit = wind
        if pending[0][0] > limit:
            return []
        return self._analyse(limit)

    def _analyse(self, limit: int) -> list[Estimate]:
        """Analyse the pending IMU samples stamped up to ``limit``, one at a time."""
        out: list[Estimate] = []
        pending = self._pending
        cfg = self.config
        start_m, end_m = cfg.bridge_start_m, cfg.bridge_end_m
        min_window_s = cfg.min_window_s
        hop_ns = self._hop_ns
        with_gyro = self.vehicle is not None
        odom = self._odom
        crossing = self._pass
        while pending:
            t_ns, value, roll_rate, pitch_rate, yaw_rate = pending[0]
            if t_ns > limit:
                break
            pending.popleft()
            # the car's station at t_ns, odometry interpolated
            while len(odom) >= 2 and odom[1][0] <= t_ns:
                odom.popleft()
            if not odom or t_ns < odom[0][0]:
                continue  # before the first odometry sample: cannot be placed
            if len(odom) == 1:
                if t_ns != odom[0][0]:
                    continue
                x = odom[0][1]
            else:
                (t0, x0), (t1, x1) = odom[0], odom[1]
                x = x0 + (x1 - x0) * (t_ns - t0) / (t1 - t0)
            on_bridge = start_m <= x <= end_m
            if on_bridge:
                crossing.t_ns.append(t_ns)
                crossing.value.append(value)
                if with_gyro:
                    crossing.gyro.append(roll_rate)
                    crossing.gyro.append(pitch_rate)
                    crossing.gyro.append(yaw_rate)
                crossing.x_m.append(x)
                # an estimate every hop_s once the record reaches min_window_s
                if (t_ns - crossing.t_ns[0]) / NS_PER_S >= min_window_s and (
                    crossing.last_hop_ns is None or t_ns - crossing.last_hop_ns >= hop_ns
                ):
                    crossing.last_hop_ns = t_ns
                    if self.hop_estimates:
                        estimate = self._estimate(final=False)
                        if estimate is not None:
                            out.append(estimate)
                    else:  # analysed only if the final estimate depends on it
                        crossing.hops.append((len(crossing.t_ns), self._last_wind_ns))
            elif self._on_bridge:
                final = self._final_estimate()
                if final is not None:
                    out.append(final)
                if self._pass_average is not None and cfg.combine_passes:
                    self._completed.append(self._pass_average)
                    for done, span in zip(
                        self._completed_spans, self._span_averages, strict=False
                    ):
                        if span is not None:
                            done.append(span)
                self._pass_average = None
                self._span_averages = []
                self._passes += 1
                self._pass = crossing = _Pass()
            self._on_bridge = on_bridge
        return out

    def _final_estimate(self) -> Estimate | None:
        """The crossing's final estimate; without hop estimates, with what it depends on of
        the hops (the class docstring)."""
        hops = self._pass.hops
        if hops and self.config.method == "window":
            self._estimate(final=False, n=hops[-1][0])  # the peaks the final is checked on
        final = self._estimate(final=True)
        if final is None:
            self._settle_hops()
        return final

    def _settle_hops(self) -> None:
        """Without hop estimates, method welch: the crossing's average becomes that of its
        latest hop not yet settled that gives one (what its hop estimates would have left),
        and the hops are settled. Done when a final estimate fails, and before the wind
        record a hop read is cleared."""
        hops = self._pass.hops
        if self.config.method == "welch":
            for n, wind_ns in reversed(hops):
                t = self._record(n)
                if t is None:
                    continue
                no_wind = wind_ns is None and self.config.compensates_wind
                current, _, _, spans = self._crossing_average(t, wind_ns, no_wind=no_wind)
                if current is not None:
                    self._pass_average = current
                    self._span_averages = spans
                    break
        hops.clear()

    def _record(self, n: int) -> NDArray[np.int64] | None:
        """The stamps of the crossing's first ``n`` samples; None when too short to analyse."""
        t = _column(self._pass.t_ns, np.int64, n)
        if t.size < 8 or (t[-1] - t[0]) / NS_PER_S < self.config.min_window_s:
            return None
        return t

    def _estimate(self, *, final: bool, n: int | None = None) -> Estimate | None:
        """An estimate over the crossing so far (its first ``n`` samples)."""
        cfg = self.config
        t = self._record(len(self._pass.t_ns) if n is None else n)
        if t is None:
            return None
        if cfg.method == "welch":
            return self._welch_estimate(t, final=final)
        x = _column(self._pass.value, np.float64, t.size)
        start = np.searchsorted(t, t[-1] - round(cfg.window_s * NS_PER_S))
        t, rate_hz, (x,) = uniform_grid(t[start:], x[start:])
        spacing_s = 1.0 / rate_hz
        spectrum = amplitude_spectrum(x, rate_hz, window="hann", pad_factor=cfg.pad_factor)
        band = (cfg.band_low_hz, min(cfg.band_high_hz, 0.5 * rate_hz))
        try:
            found = find_peaks_in_band(spectrum, band, count=cfg.peak_count)
        except IdentifyError:
            found = []
        peaks = tuple(self._describe(spectrum, band, p.frequency_hz, p.amplitude) for p in found)
        self._previous_peaks = peaks
        return Estimate(
            window_start_ns=int(t[0]),
            window_end_ns=int(t[-1]),
            window_length_s=x.size * spacing_s,
            sample_rate_hz=rate_hz,
            peaks=peaks,
            spectrum=spectrum,
            final=final,
            pass_index=self._passes,
        )

    def _welch_estimate(self, t: NDArray[np.int64], *, final: bool) -> Estimate | None:
        """Method welch: the crossing so far (and the completed ones) averaged."""
        cfg = self.config
        current, rate_hz, compensated, spans = self._crossing_average(t)
        if current is None:
            return None
        self._pass_average = current
        self._span_averages = spans
        combined = combine(current, *self._completed) if self._completed else current
        spectrum = combined.amplitude_spectrum()
        confidence = ConfidenceConfig(floor_halfwidth_hz=cfg.floor_halfwidth_hz)
        peaks = _assessed_peaks(combined, spectrum, confidence)
        for k, span in enumerate(spans):
            done = self._completed_spans[k]
            pool = ([span] if span is not None else []) + done
            if pool:
                peaks = _confirmed_by_span(peaks, combine(*pool), spectrum, confidence)
        result = tuple(sorted(peaks, key=lambda p: p.frequency_hz))
        self._previous_peaks = result
        return Estimate(
            window_start_ns=int(t[0]),
            window_end_ns=int(t[-1]),
            window_length_s=cfg.segment_s,
            sample_rate_hz=rate_hz,
            peaks=result,
            spectrum=spectrum,
            final=final,
            pass_index=self._passes,
            windows_combined=combined.n_windows,
            passes_combined=combined.n_passes,
            wind_compensated=compensated,
        )

    def _crossing_average(
        self, t: NDArray[np.int64], wind_until_ns: int | None = None, *, no_wind: bool = False
    ) -> tuple[AveragedSpectrum | None, float, bool, list[AveragedSpectrum | None]]:
        """Method welch: the averaged PSD of the crossing's samples stamped ``t`` (None if no
        window), the sample rate (Hz), whether the wind was compensated, and the averages of
        the record's parts on each span of the map (``span_breaks_m``; empty without; None
        for a span with no window yet); the anemometer readings up to ``wind_until_ns``
        (default all) or, ``no_wind``, none."""
        cfg = self.config
        stamps = t
        x = _column(self._pass.value, np.float64, t.size)
        compensated = False
        gate: NDArray[np.float64] | None = None
        if self.vehicle is not None:
            vertical = isinstance(self.vehicle, VerticalContactModel)
            gyro = _column(self._pass.gyro, np.float64, t.size, 3)
            on_tyres = isinstance(self.vehicle, LateralContactModel) and (
                self.vehicle.tyre is not None
            )
            t, rate_hz, (x, gyro) = uniform_grid(stamps, x, gyro)
            gate = _gate(stamps, t, rate_hz)
            speed_mps = self._speed_mps(stamps) if vertical or on_tyres else None
            x = contact_response(
                x,
                gyro,
                rate_hz,
                self.vehicle,
                speed_mps=speed_mps,
                cancel_roughness=cfg.cancel_roughness,
            )
            use_wind = cfg.compensates_wind and not no_wind
            wind = self._wind_record(t, wind_until_ns) if use_wind else None
            if wind is not None and isinstance(self.vehicle, LateralContactModel):
                regressors = side_force_regressors(wind, gyro[:, 0], self.mast_height_m)
                x = compensate_wind(
                    x, regressors, rate_hz, self.vehicle, speed_mps=speed_mps, weights=gate
                ).acceleration_mps2
                compensated = True
        else:
            t, rate_hz, (x,) = uniform_grid(stamps, x)
            gate = _gate(stamps, t, rate_hz)
        averaging = self._averaging
        if averaging.band_high_hz > 0.5 * rate_hz:
            averaging = averaging.replace(band_high_hz=0.5 * rate_hz)
        try:
            current = average_psd([[x]], rate_hz, averaging, gates=[[gate]])
        except IdentifyError:
            current = None
        spans: list[AveragedSpectrum | None] = []
        if cfg.span_breaks_m and current is not None:
            stations = np.interp(
                (t - stamps[0]).astype(np.float64),
                (stamps - stamps[0]).astype(np.float64),
                _column(self._pass.x_m, np.float64, stamps.size),
            )
            span_of = np.searchsorted(np.asarray(cfg.span_breaks_m), stations)
            short = averaging.replace(min_segment_s=SPAN_MIN_SEGMENT_S)
            for k in range(len(cfg.span_breaks_m) + 1):
                part = np.flatnonzero(span_of == k)
                if part.size == 0:
                    spans.append(None)
                    continue
                piece = slice(part[0], part[-1] + 1)
                try:
                    spans.append(
                        average_psd(
                            [[x[piece]]],
                            rate_hz,
                            short,
                            gates=[[None if gate is None else gate[piece]]],
                        )
                    )
                except IdentifyError:
                    spans.append(None)
        return current, rate_hz, compensated, spans

    def _speed_mps(self, t: NDArray[np.int64]) -> float | None:
        """The car's mean speed over the pass so far (least squares on its stations), m/s;
        None if it did not move."""
        x = _column(self._pass.x_m, np.float64, t.size)
        slope = float(np.polyfit((t - t[0]) / NS_PER_S, x - x[0], 1)[0])
        return abs(slope) if abs(slope) > 0.0 else None

    def _describe(
        self, spectrum: Spectrum, band: tuple[float, float], f_hz: float, amplitude: float
    ) -> PeakResult:
        freq, amp = spectrum.frequency_hz, spectrum.amplitude
        in_band = (freq >= band[0]) & (freq <= band[1])
        floor = float(np.median(amp[in_band])) if np.any(in_band) else 0.0
        prominence = _prominence(spectrum, f_hz)
        snr_db = 20.0 * np.log10(amplitude / floor) if floor > 0.0 and amplitude > 0.0 else 0.0
        confidence = float(np.clip((snr_db - 3.0) / 12.0, 0.0, 1.0))
        stable = any(
            abs(p.frequency_hz - f_hz) <= self.config.stability_hz for p in self._previous_peaks
        )
        return PeakResult(
            frequency_hz=f_hz,
            amplitude=amplitude,
            prominence=prominence,
            snr_db=float(snr_db),
            confidence=confidence,
            confirmed=stable and confidence >= self.config.confirm_confidence,
        )


#: The contact model each channel's vehicle removal needs.
CONTACT_MODEL: dict[str, type[LateralContactModel] | type[VerticalContactModel]] = {
    "lateral": LateralContactModel,
    "vertical": VerticalContactModel,
}


#: The shortest part of a crossing on one span that is analysed, s (a 0.25 Hz resolution:
#: KPH's side span takes 9 s at 72 km/h, shorter than the 12 s window, and is analysed as
#: one window of its own length, :func:`~sim_core.identify.averaging.average_psd`'s "pad").
SPAN_MIN_SEGMENT_S = 4.0


def _assessed_peaks(
    averaged: AveragedSpectrum, spectrum: Spectrum, confidence: ConfidenceConfig
) -> list[PeakResult]:
    """The averaged spectrum's peaks in its band with their confidence (method welch)."""
    try:
        found = averaged.peaks()
    except IdentifyError:
        return []
    peaks = []
    for peak, measure in zip(found, assess_peaks(averaged, found, confidence), strict=True):
        margin = float(np.clip((measure.snr_db - measure.snr_threshold_db) / 12.0 + 0.5, 0, 1))
        peaks.append(
            PeakResult(
                frequency_hz=peak.frequency_hz,
                amplitude=peak.amplitude,
                prominence=_prominence(spectrum, peak.frequency_hz),
                snr_db=measure.snr_db,
                confidence=margin * measure.support,
                confirmed=measure.confirmed,
            )
        )
    return peaks


def _confirmed_by_span(
    peaks: list[PeakResult],
    span: AveragedSpectrum,
    spectrum: Spectrum,
    confidence: ConfidenceConfig,
) -> list[PeakResult]:
    """``peaks`` (of the whole crossings' average, read off ``spectrum``) with what the
    average of one span's parts confirms: a whole-average peak within ``near_hz`` of a peak
    the span confirms becomes confirmed (its frequency stays the whole average's); a peak
    confirmed on the span alone is added with its own frequency and measures."""
    near_hz = confidence.near_hz
    out = list(peaks)
    for found in _assessed_peaks(span, span.amplitude_spectrum(), confidence):
        if not found.confirmed:
            continue
        distance = [abs(p.frequency_hz - found.frequency_hz) for p in out]
        nearest = int(np.argmin(distance)) if distance else -1
        if nearest >= 0 and distance[nearest] <= near_hz:
            if not out[nearest].confirmed:
                out[nearest] = replace(out[nearest], confirmed=True)
        else:
            out.append(replace(found, prominence=_prominence(spectrum, found.frequency_hz)))
    return out


def _gate(
    stamps_ns: NDArray[np.int64], grid_ns: NDArray[np.int64], rate_hz: float
) -> NDArray[np.float64] | None:
    """The gate of the IMU's gaps on the analysis grid (:mod:`~sim_core.identify.gating`);
    None for a record without gaps (analysed as before, bit for bit)."""
    in_gap = gap_mask(stamps_ns, grid_ns, rate_hz)
    return gap_gate(in_gap, rate_hz) if np.any(in_gap) else None


def _has_sway(scenario: Any) -> bool:
    """Whether ``scenario``'s test car has a lateral (sway) DOF; True when it has no car."""
    from sim_core.vehicle.model import VehicleModel

    car = getattr(scenario, "test_car", None)
    return car is None or "y" in VehicleModel.from_config(car).dof_names


def breaks_inside(breaks_m: Any, start_m: Any, end_m: Any) -> tuple[float, ...]:
    """The span breaks (m) that lie strictly inside the deck from ``start_m`` to ``end_m``;
    all of them when the ends are not numbers (the config's check then names the bad end)."""
    try:
        start, end = float(start_m), float(end_m)
    except (TypeError, ValueError):
        return tuple(float(b) for b in breaks_m)
    return tuple(float(b) for b in breaks_m if start < float(b) < end)


def contact_response(
    specific_force_mps2: NDArray[np.float64],
    angular_velocity_rps: NDArray[np.float64],
    sample_rate_hz: float,
    vehicle: LateralContactModel | VerticalContactModel,
    *,
    speed_mps: float | None = None,
    cancel_roughness: bool = True,
) -> NDArray[np.float64]:
    """One channel's record with the car removed, as method welch analyses it: the lateral
    contact acceleration (:func:`recover_lateral_contact`) for a lateral model, the front
    axle's deck acceleration (:func:`recover_vertical_contact`, the road cancelled when
    ``cancel_roughness`` and ``speed_mps`` allow) for a vertical one; m/s^2. A lateral model
    on tyres needs ``speed_mps`` and the gyro's yaw rate (``angular_velocity_rps`` (K, 3)).
    """
    if isinstance(vehicle, LateralContactModel):
        return recover_lateral_contact(
            specific_force_mps2,
            angular_velocity_rps,
            sample_rate_hz,
            vehicle,
            speed_mps=speed_mps if vehicle.tyre is not None else None,
        ).acceleration_mps2
    return recover_vertical_contact(
        specific_force_mps2,
        angular_velocity_rps,
        sample_rate_hz,
        vehicle,
        speed_mps=speed_mps,
        config=VerticalRecoveryConfig(cancel_roughness=cancel_roughness),
    ).deck_acceleration_mps2


def _prominence(spectrum: Spectrum, f_hz: float) -> float:
    """Topographic prominence of the spectrum's local maximum nearest ``f_hz``."""
    freq, amp = spectrum.frequency_hz, spectrum.amplitude
    nearest = int(np.argmin(np.abs(freq - f_hz)))
    lo, hi = max(nearest - 1, 0), min(nearest + 2, amp.size)
    index = lo + int(np.argmax(amp[lo:hi]))
    return float(peak_prominences(amp, [index])[0][0])
