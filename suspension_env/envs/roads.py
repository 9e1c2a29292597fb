"""Road specifications of the environments: ``"iso:C"``, ``"bump"``, ``"sine:<Hz>"``,
``"chirp"``, ``"step"``, ``"pothole"``, ``"flat"`` or a physics-layer road object.

Each episode streams its road from the road's own random stream (:class:`RoadStream`).
ISO roads are the exactly discretised shaping filter (the Ornstein-Uhlenbeck process of
:func:`~suspension_env.physics.road.shaping_filter_road`) stepped in time, chunk by
chunk, which keeps ``reset()`` cheap; a full car's left and right tracks get a constant
coherence (``ISO_LR_COHERENCE``).  For an isotropic coherence pass tracks from
:func:`~suspension_env.physics.road.iso8608_tracks` as the road.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import numpy as np

from ..physics.loads import LoadScenario
from ..physics.params import PlantParams
from ..physics.road import (
    ISO_LR_COHERENCE,
    SHAPING_FILTER_N00,
    Chirp,
    Flat,
    Pothole,
    Profile,
    RoadInput,
    Sine,
    Step,
    Tabulated,
    iso8608_gd0,
    seed000_bump,
    shaping_filter_step,
    wheel_layout,
)
from ._jit import njit_cached

SINE_AMPLITUDE = 0.01  #: [m], seed 000 Eq. (30)
CHIRP_SECONDS = 9.0  #: sweep duration of ``"chirp"`` [s] (0.5 -> 20 Hz, log sweep)
KINDS = ("iso:<A..H>", "bump", "sine:<Hz>", "chirp", "step", "pothole", "flat")
ISO_CLASSES = "ABCDEFGH"  #: ISO 8608's road classes, smoothest first


@dataclass(frozen=True)
class RoadSpec:
    """A parsed road specification (``kind`` plus its parameter)."""

    kind: str
    road_class: str | None = None
    frequency: float | None = None
    profile: object = None

    @property
    def label(self) -> str:
        """The road as a label: ``"iso:C"``, ``"sine:2"``, ``"bump"``, ... (the kind for
        a ``Profile`` or ``RoadInput``: ``"profile"``, ``"input"``)."""
        if self.kind == "iso":
            return f"iso:{self.road_class}"
        if self.kind == "sine":
            return f"sine:{self.frequency:g}"
        return self.kind


def parse_road(road: str | RoadSpec | Profile | Sequence[Profile] | RoadInput) -> RoadSpec:
    """Validate a road argument; raises ``ValueError`` naming what was wrong."""
    if isinstance(road, RoadSpec):
        return road
    if isinstance(road, Profile) or (isinstance(road, Sequence) and not isinstance(road, str)
                                     and road and all(isinstance(r, Profile) for r in road)):
        return RoadSpec("profile", profile=road)
    if isinstance(road, RoadInput):
        return RoadSpec("input", profile=road)
    if not isinstance(road, str):
        raise ValueError(f"road must be one of {KINDS} or a road Profile / RoadInput, got "
                         f"{road!r}")
    # names are case-insensitive: "ISO:C", "iso:c" and "Iso:C" are the same road
    kind, sep, arg = road.strip().partition(":")
    kind = kind.lower()
    if kind == "iso":
        iso8608_gd0(arg)  # raises for an unknown class
        return RoadSpec("iso", road_class=arg.upper())
    if kind == "sine":
        try:
            f = float(arg)
        except ValueError:
            f = float("nan")
        if not math.isfinite(f) or f <= 0:
            raise ValueError(f"road 'sine:<Hz>' needs a positive frequency in Hz, got {road!r}")
        return RoadSpec("sine", frequency=f)
    if kind in ("bump", "chirp", "step", "pothole", "flat"):
        if sep:
            raise ValueError(f"road {kind!r} takes no argument, got {road!r}")
        return RoadSpec(kind)
    raise ValueError(f"unknown road {road!r}; valid roads are {KINDS} or a road Profile")


def parse_roads(road: str | Sequence[str] | RoadSpec | Profile | Sequence[Profile] | RoadInput
                ) -> tuple[RoadSpec, ...]:
    """A road argument as the set of roads an episode draws from (one road: a set of
    one): ``"iso:B-D"`` (every ISO 8608 class from B to D), a list of road names
    (``["iso:B", "iso:D", "bump"]``), or one road (:func:`parse_road`).  Raises
    ``ValueError`` naming what was wrong; a set lists each road once."""
    if isinstance(road, str):
        kind, _, arg = road.strip().partition(":")
        lo, dash, hi = arg.partition("-")
        if kind.lower() == "iso" and dash:
            classes = ISO_CLASSES
            lo, hi = lo.strip().upper(), hi.strip().upper()
            if lo not in classes or hi not in classes or classes.index(lo) > classes.index(hi):
                raise ValueError(f"road {road!r}: a range of ISO 8608 classes is "
                                 f"'iso:<first>-<last>' with classes {list(classes)}, the "
                                 "first not after the last")
            return tuple(RoadSpec("iso", road_class=c)
                         for c in classes[classes.index(lo):classes.index(hi) + 1])
        return (parse_road(road),)
    if (isinstance(road, Sequence) and road and all(isinstance(r, str) for r in road)):
        specs = tuple(dict.fromkeys(s for r in road for s in parse_roads(r)))
        return specs
    return (parse_road(road),)


def make_road(spec: RoadSpec, plant: PlantParams, speed: float) -> RoadInput:
    """The deterministic (or user-given) road under each wheel; ISO roads are streamed by
    :class:`RoadStream` instead."""
    if spec.kind == "input":
        return spec.profile
    if spec.kind == "profile":
        return RoadInput.for_plant(plant, spec.profile)
    if spec.kind == "bump":
        profile: Profile = seed000_bump(speed)
    elif spec.kind == "sine":
        profile = Sine.at_frequency(SINE_AMPLITUDE, spec.frequency, speed)
    elif spec.kind == "chirp":
        profile = Chirp(SINE_AMPLITUDE, 0.5, 20.0, CHIRP_SECONDS, speed, start=0.5 * speed)
    elif spec.kind == "step":
        profile = Step(0.02, start=0.5 * speed)
    elif spec.kind == "pothole":
        profile = Pothole(0.05, 0.5, start=1.0 * speed)
    elif spec.kind == "flat":
        profile = Flat()
    else:
        raise ValueError(f"make_road does not build {spec.kind!r} roads")
    return RoadInput.for_plant(plant, profile)


WHEEL_NAMES = {1: ("wheel",), 2: ("front wheel", "rear wheel"),
               4: ("front-left wheel", "front-right wheel", "rear-left wheel",
                   "rear-right wheel")}


def check_covers(road: RoadInput, x_end: float, why: str) -> None:
    """Refuse a road whose tables do not cover the episode: raise ``ValueError`` unless
    every track with ends (a :class:`~suspension_env.physics.road.Tabulated` with
    ``outside="error"``, which raises beyond them) covers the whole path of each wheel
    on it while the front axle drives from ``x = 0`` to ``x_end`` [m].  A wheel
    ``o`` metres behind the front axle reads the track at ``x - o``
    (:meth:`RoadInput.heights`), so a half car's rear wheel starts at ``x = -wheelbase``.
    ``why`` (in the message) says what the path is made of.  A table with ``outside``
    ``"hold"`` or ``"zero"`` defines the road beyond its ends and always covers it."""
    names = WHEEL_NAMES.get(road.n_wheels) or tuple(f"wheel {i + 1}"
                                                    for i in range(road.n_wheels))
    for t, track in enumerate(road.tracks):
        if not isinstance(track, Tabulated) or track.outside != "error":
            continue
        wheels = [(o, w) for w, (tt, o) in enumerate(zip(road.wheel_track,
                                                          road.wheel_offset)) if tt == t]
        if not wheels:
            continue
        lo, hi = float(track.x[0]), float(track.x[-1])
        o_back, o_front = max(wheels)[0], min(wheels)[0]
        start, end = 0.0 - o_back, x_end - o_front  # (as RoadInput.heights computes them)
        problems = []
        if start < lo:
            behind = (f" ({_m(o_back)} m behind the front axle, which starts at x = 0 m)"
                      if o_back else "")
            problems.append(f"{_wheels(names, wheels, o_back, 'starts', 'start')} at x = "
                            f"{_m(start, up=False)} m{behind}, so the table must start there "
                            f"or earlier")
        if end > hi:
            problems.append(f"{_wheels(names, wheels, o_front, 'reaches', 'reach')} x = "
                            f"{_m(end)} m ({why}), so the table must reach that far")
        if problems:
            of = f" of track {t}" if len(road.tracks) > 1 else ""
            raise ValueError(f"the road table{of} covers x = [{_m(lo)}, {_m(hi)}] m, but "
                             + "; ".join(problems) + "; or give it outside='hold' or "
                             "'zero', which define the road beyond the table's ends")


def _wheels(names, wheels, offset, one: str, many: str) -> str:
    """"the rear wheel starts", "the rear-left and rear-right wheels start": the wheels
    at ``offset`` with the verb."""
    at = [names[w] for o, w in sorted(wheels, key=lambda p: p[1]) if o == offset]
    if len(at) == 1:
        return f"the {at[0]} {one}"
    return f"the {' and '.join(n.removesuffix(' wheel') for n in at)} wheels {many}"


def _m(v: float, up: bool = True) -> str:
    """``v`` in the fewest digits (6 or more) that still round up (``up``) or down to a
    bound a table can meet."""
    for digits in range(6, 18):
        s = f"{v:.{digits}g}"
        if (float(s) >= v) if up else (float(s) <= v):
            return s
    return repr(v)


class RoadStream:
    """The episode's road under each wheel, sampled at the physics rate and generated in
    chunks as the car drives (so ``reset()`` only pays for the first chunk).

    ``rows(k0, k1)`` returns the input rows (the heights under the ``n_wheels`` wheels,
    then the body loads of ``load_channels``) and the road vertical velocities at physics
    steps ``k0 .. k1 - 1`` (time ``k dt``, front axle at ``x = V k dt``).  ISO roads are
    the exactly discretised shaping filter (Ornstein-Uhlenbeck) stepped in time,
    ``dx = V dt`` per sample; a wheel ``o`` metres behind the front axle reads the track
    ``o / dx`` samples back, interpolated linearly, and the track starts far enough
    behind the car to cover the rear wheels.  Road velocities of sampled tracks are the
    slopes of that linear interpolation.  Two tracks (a full car) are
    ``left = w1``, ``right = c w1 + sqrt(1 - c^2) w2`` of two independent OU processes.

    ``k_last``: the last physics step the episode reads (None: no end).  A deterministic
    road is evaluated only up to it: the rows after it, which the stream's chunks and
    the vector env's road window hold beyond the episode's end but no step reads, repeat
    the row of ``k_last``, so a table that covers the episode (:func:`check_covers`) is
    never read past its end.  ``capacity``: the rows its buffers start with (they
    double when full).

    ``buffers``: two arrays ``(R, V)`` of rows (input rows, road velocities) for the
    stream to write its rows into instead of buffers of its own (the vector env's road
    window of a car: its compiled step reads them in place, no copy).  They never grow:
    the caller releases the driven rows (:meth:`release`) before it asks for more, and
    ``max_chunk`` bounds what one generation appends; a request that does not fit is a
    ``RuntimeError`` naming the rows.
    """

    FIRST_CHUNK, MAX_CHUNK = 32, 2048  #: chunks grow geometrically from the first one

    def __init__(self, spec: RoadSpec, plant: PlantParams, speed: float, dt: float,
                 rng: np.random.Generator, load: LoadScenario | None = None,
                 load_channels: tuple[str, ...] = (),
                 k_origin: int = 0, k_last: int | None = None, capacity: int = 1024,
                 buffers: tuple[np.ndarray, np.ndarray] | None = None,
                 max_chunk: int | None = None):
        self.spec, self.speed, self.dt = spec, float(speed), float(dt)
        self.k_last = None if k_last is None else int(k_last)
        #: physics step at which the episode's clock (and the loads' time) starts: the
        #: run-in on a random road drives the steps before it, under the loads of t = 0
        self.k_origin = int(k_origin)
        self.rng = rng
        self.load, self.load_channels = load, tuple(load_channels)
        self.wheel_track, self.offsets = wheel_layout(plant)
        self.nw = len(self.wheel_track)
        self._k_end = 0
        self._chunk = self.FIRST_CHUNK
        self._max_chunk = self.MAX_CHUNK if max_chunk is None else int(max_chunk)
        R, V = (None, None) if buffers is None else buffers
        self._R = _Growing(self.nw + len(self.load_channels), capacity, R)
        self._vel = _Growing(self.nw, capacity, V)
        self.iso = spec.kind == "iso" and self.speed > 0
        if self.iso:
            (self._dx, self._a, self._q, self._sigma, self.n_tracks, self._back,
             self._shift, self._frac, self._wheel_track_a) = _iso_geometry(
                spec.road_class, self.speed, self.dt, self.wheel_track, self.offsets)
            self._shift_max = int(self._shift.max())  # (the rearmost wheel's lag)
            self._last = np.zeros(self.n_tracks)  # last state of each OU process
            self._tracks = _Growing(self.n_tracks, capacity)  # left (and right) track
        else:
            if spec.kind == "iso":  # standing still on a random road: a flat one
                self.spec = spec = RoadSpec("flat")
            self._input = make_road(spec, plant, speed)

    def _extend_tracks(self, n_new: int):
        xi = self.rng.standard_normal((n_new, self.n_tracks))
        first = self._tracks.end == 0
        start = self._tracks.reserve(n_new)
        _ou_tracks(xi, self._a, self._q, self._sigma, ISO_LR_COHERENCE, first, self._last,
                   self._tracks._buf[start:start + n_new])

    def _generate(self, k_end: int):
        k0, k1 = self._k_end, max(k_end, self._k_end + self._chunk)
        # (the next chunk twice this one: a caller asking for long windows, the vector
        # env's refills, gets them in a few calls from the start)
        self._chunk = min(2 * (k1 - k0), self._max_chunk)
        m = k1 - k0
        i0, j0 = self._R.reserve(m), self._vel.reserve(m)
        assert i0 == j0  # (the two buffers grow and drop in step: one offset serves both)
        R, V = self._R._buf[i0:i0 + m], self._vel._buf[i0:i0 + m]
        if self.iso:
            need = self._back + k1 + 1
            if self._tracks.end < need:
                self._extend_tracks(need - self._tracks.end + self._chunk)
            # (track rows are stored from track index ``_tracks.offset`` on)
            _wheel_rows(self._tracks._buf, k0, self._back - self._tracks.offset,
                        self._wheel_track_a, self._shift, self._frac, self.dt, R, V)
        else:
            k = np.arange(k0, k1)
            if self.k_last is not None:
                np.minimum(k, self.k_last, out=k)
            x = self.speed * self.dt * k
            R[:, :self.nw] = self._input.heights(x).T
            V[:] = self._input.velocities(x, self.speed).T
        if self.load_channels:
            # (during a run-in the loads hold their value at the episode's start, so
            # the car arrives at t = 0 settled under them, as a start at rest would be)
            if self.load is None:
                R[:, self.nw:] = 0.0
            else:
                t = np.maximum(np.arange(k0, k1) - self.k_origin, 0) * self.dt
                R[:, self.nw:] = self.load.evaluate(t, self.load_channels).T
        self._k_end = k1

    def coarse_rows(self, k_fine: int, every: int, chunk: int, k_keep: int | None = None,
                    k_serve: int | None = None) -> Iterator[np.ndarray]:
        """The input rows a coarse run-in reads (``CarSimulation``'s start): the rows of
        physics steps ``0, every, 2 every, ..., k_fine`` (``k_fine`` a multiple of
        ``every``), yielded ``chunk + 1`` rows at a time at most (consecutive pieces
        share their boundary row, so a piece of ``m + 1`` rows drives ``m`` steps);
        afterwards the stream serves the rows from ``k_keep`` (default ``k_fine``; at
        most it) on as usual (the rows before it are not kept), or from ``k_serve``
        (``k_keep .. k_fine``) if given: the road is the one of ``k_keep`` (which track
        samples the pass keeps decides its draws), without the rows before ``k_serve``
        (a vector env's car, which draws nothing, keeps no rows behind its window).
        Only on a fresh stream (nothing generated yet).

        On an ISO road the track is sampled exactly where those rows read it (each
        coarse step's front-axle and rear-axle positions) and at every track sample the
        rows from ``k_fine`` on read, all in one pass of the Ornstein-Uhlenbeck process
        over the positions in increasing order (its transition over any spacing is
        exact), so the coarse rows have the law of every ``every``-th row of a stream
        started at step 0 (up to the linear interpolation of the rear wheels' rows
        between track samples ``V dt`` apart), jointly with the rows after them, at a
        few draws per coarse step instead of ``every``.  The normals are drawn in
        blocks of :data:`COARSE_NORMALS_BLOCK` per track, so the road does not depend
        on ``chunk``.  The loads hold their value of the episode's start (as in
        :meth:`rows` before ``k_origin``)."""
        if self._k_end or self._R.end:
            raise RuntimeError("coarse_rows() needs a fresh road stream")
        if k_fine % every:
            raise ValueError(f"k_fine = {k_fine} is not a multiple of every = {every}")
        n_c = k_fine // every  # coarse steps: rows 0 .. n_c
        k_keep = k_fine if k_keep is None else int(k_keep)
        if not 0 <= k_keep <= k_fine:
            raise ValueError(f"k_keep = {k_keep} is not in [0, k_fine = {k_fine}]")
        k_serve = k_keep if k_serve is None else int(k_serve)
        if not k_keep <= k_serve <= k_fine:
            raise ValueError(f"k_serve = {k_serve} is not in [k_keep = {k_keep}, k_fine = "
                             f"{k_fine}]")
        loads = (self.load.evaluate(np.zeros(1), self.load_channels)[:, 0]
                 if self.load is not None and self.load_channels else None)
        width = self.nw + len(self.load_channels)
        fill, finish = (self._coarse_iso(k_fine, k_keep, every, n_c) if self.iso
                        else (self._coarse_profile(every), None))
        prev = None  # (the last row of the previous piece starts the next)
        for c0 in range(0, n_c + 1, chunk):
            c1 = min(c0 + chunk, n_c + 1)
            R = np.zeros((c1 - c0 + (prev is not None), width))
            fill(c0, c1, R[-(c1 - c0):])
            if loads is not None:
                R[:, self.nw:] = loads
            if prev is not None:
                R[0] = prev
            prev = R[-1].copy()
            yield R
        if finish is not None:
            finish()
        for buf in (self._R, self._vel):  # the stream goes on from k_serve
            buf.offset = buf._drop = k_serve
        self._k_end = k_serve

    def _coarse_profile(self, every):
        """:meth:`coarse_rows`' rows of a deterministic road: its heights where the
        wheels are at the coarse steps ``c0 .. c1 - 1``."""
        def fill(c0, c1, rows):
            k = every * np.arange(c0, c1)
            if self.k_last is not None:
                np.minimum(k, self.k_last, out=k)
            rows[:, :self.nw] = self._input.heights(self.speed * self.dt * k).T
        return fill

    def _coarse_iso(self, k_fine, k_keep, every, n_c):
        """:meth:`coarse_rows`' pass on an ISO road (:func:`_ou_pass`): ``fill`` writes
        the wheels' heights at the coarse steps ``c0 .. c1 - 1``, ``finish`` hands the
        kept track samples and the processes' states to the stream."""
        nt = self.n_tracks
        lag = float(max(self.offsets)) / self._dx  # the rear axle, in track samples
        j0 = self._back + k_keep - self._shift_max - 1  # first sample kept
        j_end = self._back + k_fine  # under the front axle at k_fine
        grid = np.empty((max(1024, 2 * (j_end - j0 + 1)), nt))
        ring = np.empty((int(lag // every) + 3, nt))  # rear values ahead of the front
        rear = np.asarray(self.offsets) > 0
        st = np.zeros(1 + nt)  # [position of the last sample, its OU states]
        ist = np.array([0, 0, 0, j0, 0])  # [started, next front, rear, sample, normal]
        xi = [self.rng.standard_normal(COARSE_NORMALS_BLOCK * nt)]

        def fill(c0, c1, rows):
            while _ou_pass(st, ist, xi[0], c0, c1, c1 > n_c, self._back, every, lag, n_c,
                           j0, j_end, self._a, self._sigma, ISO_LR_COHERENCE,
                           self._wheel_track_a, rear, rows, ring, grid):
                xi[0] = self.rng.standard_normal(COARSE_NORMALS_BLOCK * nt)
                ist[4] = 0

        def finish():
            tracks = self._tracks
            tracks._buf, tracks._n = grid, j_end - j0 + 1
            tracks.offset = tracks._drop = j0
            self._last[:] = st[1:]
        return fill, finish

    def rows(self, k0: int, k1: int) -> tuple[np.ndarray, np.ndarray]:
        """Input rows ``[zr_1..zr_n, loads]`` and road velocities for steps ``k0..k1-1``
        (views of the buffers)."""
        R, V, i0 = self.window(k0, k1)
        return R[i0:i0 + k1 - k0], V[i0:i0 + k1 - k0]

    def window(self, k0: int, k1: int) -> tuple[np.ndarray, np.ndarray, int]:
        """``(R, V, i0)``: the input-row and road-velocity buffers with rows up to step
        ``k1 - 1`` generated, and the index of step ``k0``'s row in them (the compiled
        step reads rows ``i0 ..`` in place)."""
        if k1 > self._k_end:
            self._generate(k1)
        off = self._R.offset  # (self.offset, without the property: once per step)
        if k0 < off:
            raise ValueError(f"road rows before physics step {off} were released "
                             f"(asked for {k0}..{k1 - 1})")
        return self._R._buf, self._vel._buf, k0 - off

    @property
    def offset(self) -> int:
        """Physics step of the first row kept in the buffers (0 unless released)."""
        return self._R.offset

    @property
    def generated_end(self) -> int:
        """One past the last physics step whose row is generated (what :meth:`rows`
        serves without generating more)."""
        return self._k_end

    def rebind(self, R: np.ndarray, V: np.ndarray) -> None:
        """Write into (and read from) ``R``, ``V`` from now on, given ``buffers``
        holding the same rows (a vector env's copy: its own road windows, equal to the
        original's)."""
        self._R.rebind(R)
        self._vel.rebind(V)

    def release(self, k: int) -> None:
        """Allow the rows before physics step ``k`` to be dropped (the vector env, which
        copies what it needs, keeps a long episode's memory bounded this way)."""
        self._R.release(k)
        self._vel.release(k)
        # (the two buffers grow and drop in step: same lengths, same rule)
        assert self._R.offset == self._vel.offset
        if self.iso:  # the wheels at step k read track indices >= back + k - shift - 1
            self._tracks.release(self._back + k - self._shift_max - 1)


@functools.lru_cache(maxsize=256)
def _iso_geometry(road_class: str, speed: float, dt: float, wheel_track: tuple,
                  offsets: tuple) -> tuple:
    """What an ISO road stream derives from its class, speed, physics step and wheels
    (the same for every episode of a car at one speed: cached, ~20 us a reset): the
    track's sample spacing ``dx = V dt`` [m], the shaping filter's exact step ``(a, q,
    sigma)`` over it, the number of tracks, the track samples kept behind the front
    axle, and each wheel's lag behind it in samples (whole ``shift``, fraction
    ``frac``) and track (the arrays read-only: shared by the streams)."""
    dx = speed * dt
    a, q, sigma = shaping_filter_step(iso8608_gd0(road_class), SHAPING_FILTER_N00, dx)
    lag = np.asarray(offsets) / dx
    back = int(math.ceil(lag.max())) + 1  # track samples behind the car
    shift = np.floor(lag).astype(np.int64)
    frac = lag - shift
    track = np.asarray(wheel_track, dtype=np.int64)
    for arr in (shift, frac, track):
        arr.flags.writeable = False
    return dx, a, q, sigma, 2 if max(wheel_track) > 0 else 1, back, shift, frac, track


#: normals per track drawn at a time by :meth:`RoadStream.coarse_rows`
COARSE_NORMALS_BLOCK = 256


class _Growing:
    """Rows appended in place with capacity doubling (amortised O(1) per row).

    Rows are numbered from the start of the stream; ``_buf`` holds rows ``offset ..
    end - 1`` (``offset`` grows when :meth:`release` drops old rows).  Given ``buffer``
    (rows of the right width), it writes there and never grows: an append that does not
    fit once the released rows are dropped is a ``RuntimeError``."""

    def __init__(self, width: int, capacity: int = 1024, buffer: np.ndarray | None = None):
        if buffer is not None and (buffer.ndim != 2 or buffer.shape[1] != width):
            raise ValueError(f"a road buffer must have {width} columns, got shape "
                             f"{buffer.shape}")
        self._buf = np.empty((capacity, width)) if buffer is None else buffer
        self._fixed = buffer is not None
        self._n = 0
        self.offset = 0
        self._drop = 0  # rows before this one may be dropped

    def rebind(self, buffer: np.ndarray):
        """Use ``buffer`` (holding the same rows) in place of the given one."""
        if not self._fixed or buffer.shape != self._buf.shape:
            raise ValueError(f"rebind() takes a buffer of shape {self._buf.shape} in place "
                             "of the one the rows were given in")
        self._buf = buffer

    def __len__(self):
        return self._n

    @property
    def end(self) -> int:
        """One past the last row's number."""
        return self.offset + self._n

    def release(self, k: int):
        """Let rows before row number ``k`` go.  They are dropped (the kept rows moved to
        the front) once they are half the buffer, or when an append would otherwise
        grow it; so each row moves O(1) times and the buffer stays about twice what is
        kept plus one append."""
        self._drop = max(self._drop, k)
        if 2 * (self._drop - self.offset) >= self._buf.shape[0]:
            self._compact()

    def _compact(self):
        d = min(self._drop - self.offset, self._n)
        if d > 0:
            self._buf[:self._n - d] = self._buf[d:self._n]
            self._n -= d
            self.offset += d

    @property
    def data(self) -> np.ndarray:
        return self._buf[:self._n]

    def reserve(self, m: int) -> int:
        """Append ``m`` rows (to be written by the caller); returns the first one's index
        in ``_buf``."""
        if self._n + m > self._buf.shape[0]:
            self._compact()
        if self._n + m > self._buf.shape[0] and self._fixed:
            raise RuntimeError(f"the road buffer of {self._buf.shape[0]} rows cannot take "
                               f"{m} more rows after the {self._n} it keeps (rows "
                               f"{self.offset}..{self.end - 1}); release the driven rows "
                               "first, or give the stream a larger buffer")
        if self._n + m > self._buf.shape[0]:
            new = np.empty((max(2 * self._buf.shape[0], self._n + m), self._buf.shape[1]))
            new[:self._n] = self._buf[:self._n]
            self._buf = new
        self._n += m
        return self._n - m


@njit_cached()
def _ou_tracks(xi, a, q, sigma, c, first, last, out):
    """The exactly discretised shaping filter (OU process) driven by the standard normal
    draws ``xi`` (rows: samples, columns: tracks), continuing from ``last`` (the last
    state of each process, updated) or, if ``first``, starting in its stationary
    distribution (``sigma``).  Two tracks: ``left = w1``, ``right = c w1 + sqrt(1 - c^2)
    w2`` (same PSD, left/right coherence ``c``)."""
    m, nt = xi.shape
    for t in range(nt):
        z = sigma * xi[0, t] if first else a * last[t] + q * xi[0, t]
        out[0, t] = z
        for i in range(1, m):
            z = a * z + q * xi[i, t]
            out[i, t] = z
        last[t] = z
    if nt == 2:
        s = np.sqrt(1.0 - c * c)
        for i in range(m):
            out[i, 1] = c * out[i, 0] + s * out[i, 1]


@njit_cached()
def _wheel_rows(tracks, k0, back, wheel_track, shift, frac, dt, R, V):
    """Heights and velocities under each wheel at physics steps ``k0, k0 + 1, ...``
    (rows of ``R``, ``V``): wheel ``w`` reads its track ``shift + frac`` samples behind
    the front axle, interpolated linearly; the velocity is the interpolant's slope."""
    for i in range(R.shape[0]):
        for w in range(wheel_track.shape[0]):
            j = back + k0 + i - shift[w]  # track index at or just ahead of the wheel
            z1 = tracks[j, wheel_track[w]]
            z0 = tracks[j - 1, wheel_track[w]]
            R[i, w] = z1 - frac[w] * (z1 - z0)
            V[i, w] = (z1 - z0) / dt


@njit_cached()
def _ou_pass(st, ist, xi, c0, c1, last, back, every, lag, n_c, j0, j_end, a, sigma, coh,
             wheel_track, rear, rows, ring, grid):
    """:meth:`RoadStream.coarse_rows`' pass over the track positions (in track samples)
    in increasing order: the coarse steps' front-axle positions ``back + c every``, rear
    ones ``back + c every - lag`` and the kept samples ``j0 .. j_end``, up to the front
    position of coarse step ``c1`` (all that remain if ``last``).  Each position's
    value is the OU transition over its distance from the previous one (``a`` per
    sample; ``sigma`` stationary, the first position drawn from it); two tracks are
    mixed as :func:`_ou_tracks` mixes them.  A rear value waits in ``ring`` until its
    step's front value completes the step's row in ``rows`` (row ``c - c0``); kept
    samples go to ``grid``.  ``st`` = [position, OU states], ``ist`` = [started, next
    front, next rear, next kept sample, next normal in ``xi``] carry the pass across
    calls.  Returns 1 when ``xi`` runs out (the caller draws more and calls again), 0
    when the positions up to the bound are done."""
    nt = grid.shape[1]
    s_mix = np.sqrt(1.0 - coh * coh)
    q1 = sigma * np.sqrt(1.0 - a * a)
    n_ring = ring.shape[0]
    bound = np.inf if last else back + c1 * every
    v = np.empty(nt)
    while True:
        cf, cr, g = ist[1], ist[2], ist[3]
        pf = back + cf * every if cf < c1 else np.inf
        pr = back + cr * every - lag if lag > 0.0 and cr <= n_c else np.inf
        pg = float(g) if g <= j_end else np.inf
        if pr >= bound:
            pr = np.inf
        if pg >= bound:
            pg = np.inf
        p = min(pf, pr, pg)
        if p == np.inf:
            return 0
        if ist[4] + nt > xi.shape[0]:
            return 1
        i = ist[4]
        if ist[0] == 0:
            for t in range(nt):
                st[1 + t] = sigma * xi[i + t]
            ist[0] = 1
        else:
            d = p - st[0]
            if d == 1.0:  # (the kept samples, one apart: the stream's own step)
                ad, qd = a, q1
            else:
                ad = a ** d
                qd = sigma * np.sqrt(max(0.0, 1.0 - ad * ad))
            for t in range(nt):
                st[1 + t] = ad * st[1 + t] + qd * xi[i + t]
        ist[4] += nt
        st[0] = p
        v[0] = st[1]
        if nt == 2:
            v[1] = coh * st[1] + s_mix * st[2]
        if p == pr:  # (ties: the rear first, then the front, then the kept sample)
            for t in range(nt):
                ring[cr % n_ring, t] = v[t]
            ist[2] += 1
        elif p == pf:
            for w in range(wheel_track.shape[0]):
                t = wheel_track[w]
                rows[cf - c0, w] = ring[cf % n_ring, t] if rear[w] else v[t]
            ist[1] += 1
        else:
            for t in range(nt):
                grid[g - j0, t] = v[t]
            ist[3] += 1
