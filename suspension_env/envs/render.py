"""Rendering of the single env: ``render_mode="rgb_array"`` frames drawn with numpy alone
(no display, no extra dependency), and ``"human"``, those frames in a pygame window.

The frame (640 x 360; 960 x 360 for full cars) is a side view of body, struts and
wheels over the road, with its readings written in a small bitmap font embedded here
(:data:`FONT`, 5 x 8 pixel glyphs, drawn 1x or 2x):

* top line: the episode time ``t`` [s], the speed [m/s and km/h] and the road
  (``car.road_label``, e.g. ``iso:C``);
* one gauge row per actuator (front, rear; FL, FR, RL, RR): its delivered force ``Fa<i>``
  as a bar centred on zero, full scale ``+-car.force_scale`` (a dark tip when it is
  beyond), with the value in N; and its strut travel ``defl<i>`` (``+`` extends) as a bar
  whose light middle is the working space ``+-car.working_space`` and whose ends are the
  bump stop ``+-car.bump_stop``, green inside the working space, orange beyond it,
  red at the stop, with the value in mm;
* the scene: the road under the front (left) wheel from the road stream, behind the
  car (what it drove) and ahead of it (what it is about to meet), the stretch the
  policy previews (``preview > 0``) edged in yellow with a dot per previewed height;
  full cars add, right of the side view, a section at the front axle seen from behind
  (the left wheel on the viewer's left) on the road under the two front wheels;
* bottom bar: a 1 m scale bar, ``vertical x5`` (vertical motion, road heights and the
  pitch and roll angles are drawn :data:`EXAGGERATION` times larger than life, so that
  millimetres of travel show; horizontal sizes are to scale, :data:`PX_PER_M`) and the
  preview's length in seconds.

Reading the road ahead does not change the episode: the car's
:class:`~suspension_env.envs.roads.RoadStream` generates rows on demand in chunks, and
its rows do not depend on where the chunks end (its random draws are taken in order,
whatever their number per chunk; a deterministic road is a function of the step), so
an episode rendered at every step follows the unrendered one bit for bit
(``tests/test_render.py``).  The renderer reads no row before ``car.k -
car.render_rows`` (what a stream that releases the driven road keeps), and at speed 0
draws the road through the heights under the wheels alone.

``"human"`` is gymnasium's :class:`~gymnasium.wrappers.HumanRendering` around these
frames: ``gymnasium.make(id, render_mode="human")`` builds the env in ``rgb_array``
mode inside that wrapper.  The registered entry points
(:class:`~suspension_env.envs.registration.EnvMaker`) list ``"human"`` among their
render modes and wrap the env themselves (:func:`human_rendering`), so that a missing
pygame is reported by ``make``, naming this package's ``render`` extra.  A
``SuspensionEnv`` built directly takes ``"rgb_array"`` only, and for ``"human"`` says
how to get it (:func:`check_render_mode`).

Cost (2 cores, 24 GiB; ``iso:C`` at 20 m/s, ``preview=10``): 0.8 ms a frame for
``QuarterCarMR-v0``, 1.1 ms for ``HalfCarMR-v0``, 1.8 ms for ``FullCarMR-v0`` (the
renderer before the text and the road ahead: 28, 43 and 64 ms).  Each primitive is a
numpy operation on the pixels of its bounding box, masked fills write whole pixels
through a 3-byte view, and what a car's frames share (sky, captions, gauge tracks,
bottom bar) is drawn once and copied.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

if TYPE_CHECKING:
    import gymnasium as gym
    from gymnasium.wrappers import HumanRendering

    from .car import CarSimulation

#: the render modes of the single env (``SuspensionEnv.metadata``)
RENDER_MODES = ("rgb_array",)
#: the render modes ``gymnasium.make`` offers for the registered ids: ``"human"`` is
#: :func:`human_rendering` around an ``rgb_array`` env
MAKE_RENDER_MODES = (*RENDER_MODES, "human")
#: how to get ``render_mode="human"`` (pygame)
RENDER_EXTRA = 'pip install "suspension_env[render]"'

EXAGGERATION = 5.0  #: vertical motion drawn this many times larger than life
PX_PER_M = 110.0  #: horizontal (and, times EXAGGERATION, vertical) scale [px/m]
WHEEL_RADIUS = 0.31  #: [m]
BODY_HEIGHT = 0.45  #: [m]
RIDE_HEIGHT = 0.55  #: body underside above the wheel centres at rest [m]
HEIGHT, SIDE_W, REAR_W = 360, 640, 320  #: frame height, side- and rear-view widths [px]
CAR_X = 256  #: pixel column of the car's reference point (quarter car: its wheel)
GROUND_PX = 300  #: pixel row of road height 0
BAR_Y = 336  #: first pixel row of the bottom bar
BAR_W, BAR_H = 150, 12  #: gauge bar size [px]
#: gauge labels by number of actuators (wheel order of the actions)
CORNER_LABELS = {1: ("",), 2: ("front", "rear"), 4: ("FL", "FR", "RL", "RR")}

SKY, ROAD, ROAD_EDGE = (235, 242, 250), (90, 90, 95), (150, 150, 156)
BODY, WHEEL, HUB, STRUT = (52, 101, 164), (30, 30, 30), (150, 150, 150), (200, 60, 40)
TEXT, PANEL, PANEL_TEXT = (25, 25, 30), (40, 40, 46), (245, 245, 245)
TRACK, OUTER, TICK = (214, 219, 226), (242, 205, 200), (60, 60, 66)
FORCE, FORCE_OVER = (120, 70, 170), (60, 20, 90)
TRAVEL_OK, TRAVEL_OVER, TRAVEL_STOP = (60, 150, 70), (225, 130, 30), (200, 30, 30)
PREVIEW, PREVIEW_DOT = (245, 200, 40), (170, 85, 0)
#: an RGB colour, each channel 0-255 (the colours above)
Color = tuple[int, int, int]

#: 5 x 8 bitmap font: per character 8 rows, top to bottom, as two hex digits each; bit 4
#: is the leftmost column.  Capitals and digits use rows 0-6, descenders reach row 7.
#: Other ASCII characters are drawn as a box, others as ``?``.
FONT = {
    '0': "0e11131519110e00", '1': "040c040404040e00", '2': "0e11010204081f00",
    '3': "1f02040201110e00", '4': "02060a121f020200", '5': "1f101e0101110e00",
    '6': "0608101e11110e00", '7': "1f01020408080800", '8': "0e11110e11110e00",
    '9': "0e11110f01020c00", 'A': "0e11111f11111100", 'B': "1e11111e11111e00",
    'C': "0e11101010110e00", 'D': "1c12111111121c00", 'E': "1f10101e10101f00",
    'F': "1f10101e10101000", 'G': "0e11101711110f00", 'H': "1111111f11111100",
    'I': "0e04040404040e00", 'J': "0702020202120c00", 'K': "1112141814121100",
    'L': "1010101010101f00", 'M': "111b151511111100", 'N': "1111191513111100",
    'O': "0e11111111110e00", 'P': "1e11111e10101000", 'Q': "0e11111115120d00",
    'R': "1e11111e14121100", 'S': "0f10100e01011e00", 'T': "1f04040404040400",
    'U': "1111111111110e00", 'V': "11111111110a0400", 'W': "1111111515150a00",
    'X': "11110a040a111100", 'Y': "11110a0404040400", 'Z': "1f01020408101f00",
    'a': "00000e010f110f00", 'b': "10101e1111111e00", 'c': "00000e1010110e00",
    'd': "01010f1111110f00", 'e': "00000e111f100e00", 'f': "0609081c08080800",
    'g': "00000f11110f010e", 'h': "1010161911111100", 'i': "04000c0404040e00",
    'j': "020006020202120c", 'k': "1010121418141200", 'l': "0c04040404040e00",
    'm': "00001a1515111100", 'n': "0000161911111100", 'o': "00000e1111110e00",
    'p': "00001e11111e1010", 'q': "00000f11110f0101", 'r': "0000161910101000",
    's': "00000f100e011e00", 't': "08081c0808090600", 'u': "0000111111130d00",
    'v': "00001111110a0400", 'w': "0000111115150a00", 'x': "0000110a040a1100",
    'y': "00001111110f010e", 'z': "00001f0204081f00", ' ': "0000000000000000",
    '.': "00000000000c0c00", ',': "000000000c040800", ':': "000c0c000c0c0000",
    ';': "000c0c000c040800", '-': "0000001f00000000", '+': "0004041f04040000",
    '/': "0001020408100000", '%': "1819020408130300", '(': "0204080808040200",
    ')': "0804020202040800", '[': "0e08080808080e00", ']': "0e02020202020e00",
    '=': "00001f001f000000", '_': "000000000000001f", '<': "0204081008040200",
    '>': "0804020102040800", '!': "0404040404000400", '?': "0e11010204000400",
    "'": "0404080000000000", '"': "0a0a0a0000000000", '*': "0004150e15040000",
    '#': "0a0a1f0a1f0a0a00", '|': "0404040404040404",
}
_BOX = "1f11111111111f00"  #: the glyph of characters without one


@functools.lru_cache(maxsize=4)
def _glyphs(scale: int = 1) -> np.ndarray:
    """``(128, 8 scale, 6 scale)`` bool: each ASCII character's pixels and a blank sixth
    column (the space between characters), each pixel a ``scale x scale`` block."""
    def bits(code):
        rows = np.frombuffer(bytes.fromhex(code), dtype=np.uint8)
        return np.unpackbits(rows[:, None], axis=1)[:, 3:].astype(bool)

    table = np.zeros((128, 8, 6), dtype=bool)
    table[:, :, :5] = bits(_BOX)
    for ch, code in FONT.items():
        table[ord(ch), :, :5] = bits(code)
    table = table.repeat(scale, axis=1).repeat(scale, axis=2)
    table.flags.writeable = False
    return table


def text_mask(s: str, scale: int = 1) -> np.ndarray:
    """The pixels of ``s`` in :data:`FONT`: ``(8 scale, 6 scale len(s))`` bool, each
    character 6 columns wide (its last one blank), each pixel a ``scale x scale`` block."""
    codes = np.frombuffer(s.encode("ascii", "replace"), dtype=np.uint8)
    g = _glyphs(scale)[np.minimum(codes, 127)]
    return g.transpose(1, 0, 2).reshape(g.shape[1], g.shape[2] * len(s))


@functools.lru_cache(maxsize=4)
def _grid(h: int, w: int):
    """Pixel-centre coordinates, ``(1, w)`` and ``(h, 1)`` (broadcast, never copied)."""
    xx, yy = np.arange(w)[None, :] + 0.5, np.arange(h)[:, None] + 0.5
    xx.flags.writeable = yy.flags.writeable = False
    return xx, yy


_PIXEL = np.dtype((np.void, 3))  #: one RGB pixel as a single element (fast masked fills)


@functools.lru_cache(maxsize=64)
def _pixel(color) -> np.void:
    return np.array(color, dtype=np.uint8).view(_PIXEL)[0]


class Canvas:
    """An ``(h, w, 3)`` uint8 image and the primitives a frame is drawn with; each one
    is a numpy operation on the pixels of its bounding box (a masked fill writes whole
    pixels through a 3-byte view of the image)."""

    def __init__(self, image: np.ndarray):
        self.img = image  #: ``(h, w, 3)`` uint8, C-contiguous, drawn on in place
        self.h, self.w = image.shape[:2]
        self._px = image.view(_PIXEL)[..., 0]
        self._xx, self._yy = _grid(self.h, self.w)

    @classmethod
    def blank(cls, width: int, height: int, background: Color = SKY) -> Canvas:
        """A ``width x height`` [px] canvas filled with ``background``."""
        image = np.empty((height, width, 3), dtype=np.uint8)
        image[:] = background
        return cls(image)

    def _box(self, x0, y0, x1, y1):
        """The pixel box ``[x0, x1) x [y0, y1)`` clipped to the image, or None if empty."""
        x0, y0 = max(math.floor(x0), 0), max(math.floor(y0), 0)
        x1, y1 = min(math.ceil(x1), self.w), min(math.ceil(y1), self.h)
        return (x0, y0, x1, y1) if x0 < x1 and y0 < y1 else None

    def _fill(self, x0, y0, x1, y1, mask, color):
        np.putmask(self._px[y0:y1, x0:x1], mask, _pixel(color))

    def rect(self, x0: float, y0: float, x1: float, y1: float, color: Color) -> None:
        """Fill the pixels ``x0 <= x < x1``, ``y0 <= y < y1`` (rounded to whole pixels)."""
        box = self._box(round(x0), round(y0), round(x1), round(y1))
        if box:
            self.img[box[1]:box[3], box[0]:box[2]] = color

    def polygon(self, pts: Sequence[tuple[float, float]], color: Color) -> None:
        """Fill a polygon given in pixel coordinates (crossing-number test)."""
        pts = np.asarray(pts, dtype=float)
        box = self._box(*pts.min(axis=0), *pts.max(axis=0))
        if box is None:
            return
        x0, y0, x1, y1 = box
        X, Y = self._xx[:, x0:x1], self._yy[y0:y1]
        inside = np.zeros((y1 - y0, x1 - x0), dtype=bool)
        for (xa, ya), (xb, yb) in zip(pts.tolist(), np.roll(pts, -1, axis=0).tolist()):
            if ya == yb:
                continue  # (a horizontal edge crosses no row of pixel centres)
            crosses = (ya > Y) != (yb > Y)
            inside ^= crosses & (X < xa + (Y - ya) * ((xb - xa) / (yb - ya)))
        self._fill(x0, y0, x1, y1, inside, color)

    def disc(self, cx: float, cy: float, r: float, color: Color) -> None:
        """Fill the pixels whose centres lie within ``r`` of ``(cx, cy)`` (pixel
        coordinates)."""
        box = self._box(cx - r, cy - r, cx + r + 1, cy + r + 1)
        if box is None:
            return
        x0, y0, x1, y1 = box
        X, Y = self._xx[:, x0:x1], self._yy[y0:y1]
        self._fill(x0, y0, x1, y1, (X - cx) ** 2 + (Y - cy) ** 2 <= r * r, color)

    def line(self, p: tuple[float, float], q: tuple[float, float], width: float,
             color: Color) -> None:
        """Draw a straight line from ``p`` to ``q`` (pixel coordinates), ``width`` pixels
        wide."""
        (xa, ya), (xb, yb) = p, q
        if xa == xb:  # (a strut: upright)
            self.rect(xa - width / 2, min(ya, yb), xa + width / 2, max(ya, yb), color)
            return
        L = math.hypot(xb - xa, yb - ya)
        nx, ny = -(yb - ya) / L * width / 2, (xb - xa) / L * width / 2
        self.polygon([(xa + nx, ya + ny), (xb + nx, yb + ny), (xb - nx, yb - ny),
                      (xa - nx, ya - ny)], color)

    def surface(self, top: npt.ArrayLike, color: Color, x0: int = 0,
                y1: int | None = None) -> None:
        """Fill each column ``x0 + j`` from pixel row ``top[j]`` down to row ``y1``."""
        y1 = self.h if y1 is None else y1
        top = np.asarray(top, dtype=float)[:max(self.w - x0, 0)]
        if top.size == 0:
            return
        x1 = x0 + top.size
        y0, y_full = max(math.floor(top.min()), 0), max(math.ceil(top.max()), 0)
        self.img[min(y_full, y1):y1, x0:x1] = color  # (below the highest row: a slice)
        if y0 < min(y_full, y1):
            y_full = min(y_full, y1)
            self._fill(x0, y0, x1, y_full, self._yy[y0:y_full] >= top, color)

    def band(self, top: npt.ArrayLike, thickness: float, color: Color, x0: int = 0,
             columns: npt.ArrayLike | None = None) -> None:
        """Fill each column ``x0 + j`` (where ``columns[j]``, default all) from pixel row
        ``top[j]`` to ``top[j] + thickness``: an edge along a surface."""
        top = np.asarray(top, dtype=float)[:max(self.w - x0, 0)]
        if columns is not None:
            top = np.where(np.asarray(columns)[:top.size], top, np.inf)
        lo = top[np.isfinite(top)]
        if lo.size == 0:
            return
        box = self._box(x0, lo.min(), x0 + top.size, lo.max() + thickness)
        if box is None:
            return
        _, y0, _, y1 = box
        Y = self._yy[y0:y1]
        self._fill(x0, y0, x0 + top.size, y1, (Y >= top) & (Y < top + thickness), color)

    def text(self, s: str, x: float, y: float, color: Color = TEXT, scale: int = 2,
             align: str = "left") -> int:
        """Write ``s`` with its top-left corner at ``(x, y)`` (``align="right"``: its
        right end at ``x``); returns the column after its end."""
        if not s:
            return round(x)
        m = text_mask(s, scale)
        x = round(x) - (m.shape[1] if align == "right" else 0)
        y = round(y)
        box = self._box(x, y, x + m.shape[1], y + m.shape[0])
        if box:
            x0, y0, x1, y1 = box
            self._fill(x0, y0, x1, y1, m[y0 - y:y1 - y, x0 - x:x1 - x], color)
        return x + m.shape[1]


def check_render_mode(render_mode: str | None) -> None:
    """Refuse a render mode the env does not have (``ValueError`` naming the modes, and
    for ``"human"`` how to get it)."""
    if render_mode == "human":
        raise ValueError(
            "render_mode 'human' is gymnasium's HumanRendering around the env's rgb_array "
            "frames: make the env with gymnasium.make(id, render_mode='human'), or wrap it "
            "yourself, gymnasium.wrappers.HumanRendering(SuspensionEnv(..., "
            f"render_mode='rgb_array')); it needs pygame ({RENDER_EXTRA})")
    if render_mode is not None and render_mode not in RENDER_MODES:
        raise ValueError(f"render_mode {render_mode!r} is not supported (supported: "
                         f"{list(RENDER_MODES)}, and 'human' through gymnasium.make)")


def require_pygame() -> None:
    """Raise gymnasium's ``DependencyNotInstalled``, naming the ``render`` extra, unless
    pygame can be imported."""
    try:
        import pygame  # noqa: F401
    except ImportError as e:
        from gymnasium.error import DependencyNotInstalled
        raise DependencyNotInstalled(
            "render_mode='human' shows the frames in a pygame window, and pygame is not "
            f"installed: {RENDER_EXTRA}") from e


def human_rendering(env: gym.Env) -> HumanRendering:
    """``env`` (``render_mode="rgb_array"``) inside gymnasium's ``HumanRendering``, which
    shows a frame at each ``reset()`` and ``step()`` (at most ``render_fps`` a second);
    raises ``DependencyNotInstalled`` naming the ``render`` extra when pygame is
    missing."""
    require_pygame()
    from gymnasium.wrappers import HumanRendering
    return HumanRendering(env)


# ---------------------------------------------------------------------------- the frame
def render_frame(car: CarSimulation) -> np.ndarray:
    """The current frame of a :class:`~suspension_env.envs.car.CarSimulation`:
    ``(360, 640, 3)`` uint8, ``(360, 960, 3)`` for full cars (see the module docstring)."""
    # the outputs of the last step (or reset): the state the frame shows
    y = car.outputs
    n = car.n_actuators
    full = "roll" in car.body_dofs
    canvas = Canvas(_background(full, n, car.force_scale, car.working_space, car.bump_stop,
                                car.preview * car.control_dt).copy())
    plant = car.plant
    # positions along the car (front to the right); a full car's side view shows its
    # left side (wheels FL and RL)
    xs = [0.0] if n == 1 else [plant.lf, -plant.lr]
    corners = {1: [0], 2: [0, 1], 4: [0, 2]}[n]
    _side_road(canvas, car, xs, corners)
    _draw_car(canvas, y, xs, corners, "pitch" if n > 1 else None, CAR_X)
    if full:  # the section at the front axle, seen from behind
        x0 = SIDE_W + REAR_W / 2
        t = plant.tf
        zr = car.road.rows(car.k, car.k + 1)[0][0]
        cols = (np.arange(SIDE_W, SIDE_W + REAR_W) + 0.5 - x0) / PX_PER_M
        _road(canvas, np.interp(cols, [-t, t], [zr[0], zr[1]]), SIDE_W)
        # seen from behind the left side is on the left, so roll (left up) turns the
        # body clockwise on screen: the drawing angle is -roll
        _draw_car(canvas, y, [-t, t], [0, 1], "roll", x0, sign=-1.0)
        canvas.img[:BAR_Y, SIDE_W - 2:SIDE_W + 2] = (255, 255, 255)
    _readings(canvas, car, y)
    return canvas.img


def road_profile(car: CarSimulation, xs: Sequence[float],
                 corners: Sequence[int]) -> tuple[np.ndarray, np.ndarray]:
    """``(x, z)``: road heights ``z`` [m] at positions ``x`` [m] along the car (from its
    reference point, increasing) across the side view, under the track of the first
    wheel (the front or front-left one), about one sample per pixel column.

    Behind the front wheel the rows it drove, at most ``car.render_rows`` back (what a
    stream that releases the driven road keeps); ahead of it the rows it is about to
    meet, read ahead from the stream (which generates them on demand; the episode then
    reads the same rows; a deterministic road's stream repeats its row of the last step
    the episode reads after it, so near the episode's end the road ahead ends level).
    Standing still the stream knows only the heights under the wheels (``xs``, road
    columns ``corners``): a straight line through them."""
    k, speed = car.k, car.speed
    stream = car.road
    if speed == 0:
        order = np.argsort(xs)
        row = stream.rows(k, k + 1)[0][0]
        return np.asarray(xs, dtype=float)[order], row[np.asarray(corners)[order]]
    dx = speed * car.physics_dt  # [m] per physics step
    xf = max(xs)
    stride = max(1, int(1.0 / (dx * PX_PER_M)))
    back = math.ceil((CAR_X / PX_PER_M + xf) / dx) + stride
    ahead = max(math.ceil(((SIDE_W - CAR_X) / PX_PER_M - xf) / dx) + stride, 0)
    k_lo = max(k - min(back, car.render_rows), stream.offset, 0)
    k_hi = k + ahead + 1
    first = (k - k_lo) % stride  # (samples on the front wheel's own step k)
    z = stream.rows(k_lo, k_hi)[0][first::stride, 0]
    x = xf + (np.arange(k_lo + first, k_hi, stride) - k) * dx
    return x, z


def _road(canvas, z, x0: int = 0) -> np.ndarray:
    """Road heights ``z`` [m] per pixel column from ``x0`` drawn as a surface with a
    light edge; returns the surface's pixel rows."""
    top = GROUND_PX - np.nan_to_num(z) * (EXAGGERATION * PX_PER_M)
    canvas.surface(top, ROAD, x0, BAR_Y)
    canvas.band(top, 2, ROAD_EDGE, x0)
    return top


def _side_road(canvas, car, xs, corners):
    """The side view's road (:func:`road_profile`), the previewed stretch ahead of the
    front wheel edged in yellow with a dot at each previewed height."""
    cols = (np.arange(SIDE_W) + 0.5 - CAR_X) / PX_PER_M  # [m] along the car
    x, z = road_profile(car, xs, corners)
    top = _road(canvas, np.interp(cols, x, z))
    reach = car.preview * car.control_dt * car.speed  # [m] ahead of the front wheel
    if reach <= 0:
        return
    xf = max(xs)
    canvas.band(top - 1, 4, PREVIEW, 0, (cols >= xf) & (cols <= xf + reach))
    step_px = car.control_dt * car.speed * PX_PER_M
    if step_px >= 5:  # (closer dots would merge into the edge)
        xj = xf + car.control_dt * car.speed * np.arange(1, car.preview + 1)
        xj = xj[CAR_X + xj * PX_PER_M < SIDE_W]
        rows = GROUND_PX - np.interp(xj, x, z) * (EXAGGERATION * PX_PER_M)
        for c, r in zip((CAR_X + xj * PX_PER_M).tolist(), rows.tolist()):
            canvas.rect(c - 2, r - 2, c + 2, r + 2, PREVIEW_DOT)


def _finite(v: float) -> float:
    """``v``, or 0 where it is not finite (a blown-up state is drawn at rest)."""
    return v if math.isfinite(v) else 0.0


def _draw_car(canvas, y, positions, idx, body_dof, x0, sign=1.0):
    """Struts, wheels and body of one view: wheels at ``positions`` [m] from pixel column
    ``x0``, corners ``idx``, the body turned by ``sign`` times output ``body_dof``."""
    def px(x, z):
        return x0 + x * PX_PER_M, GROUND_PX - z * PX_PER_M

    rot = sign * _finite(y[body_dof]) * EXAGGERATION if body_dof else 0.0
    z = _finite(y["z"]) * EXAGGERATION if "z" in y else 0.0
    base = WHEEL_RADIUS + RIDE_HEIGHT
    for xp, i in zip(positions, idx):
        zu = _finite(y[f"zu{i + 1}"]) * EXAGGERATION + WHEEL_RADIUS
        zs = _finite(y[f"zs{i + 1}"]) * EXAGGERATION + base
        canvas.line(px(xp, zu), px(xp, zs), 7, STRUT)
        cx, cy = px(xp, zu)
        canvas.disc(cx, cy, WHEEL_RADIUS * PX_PER_M, WHEEL)
        canvas.disc(cx, cy, 0.35 * WHEEL_RADIUS * PX_PER_M, HUB)
    half = (max(positions) - min(positions)) / 2 + 0.5
    mid = (max(positions) + min(positions)) / 2
    c, s = math.cos(rot), math.sin(rot)
    canvas.polygon([px(mid + bx * c - bz * s, base + z + bx * s + bz * c)
                    for bx, bz in ((-half, 0.0), (half, 0.0), (half, BODY_HEIGHT),
                                   (-half, BODY_HEIGHT))], BODY)


def _gauge_columns(n: int):
    """Labels and pixel columns of the gauge rows: ``(labels, x_force, x_force_end,
    x_travel, x_travel_end)`` (the ``_end`` ones: right end of the value's text)."""
    labels = CORNER_LABELS.get(n) or tuple(str(i + 1) for i in range(n))
    lw = 12 * max(len(s) for s in labels)
    x_force = 8 + lw + (8 if lw else 0)
    x_force_end = x_force + BAR_W + 8 + 96  # (room for "-1234 N")
    x_travel = x_force_end + 12
    return labels, x_force, x_force_end, x_travel, x_travel + BAR_W + 8 + 108


def gauge_row(i: int) -> int:
    """Top pixel row of actuator ``i``'s gauges (its bars start a row lower)."""
    return 38 + 18 * i


@functools.lru_cache(maxsize=16)
def _background(full: bool, n: int, force_scale: float, working_space: float,
                bump_stop: float, preview_s: float) -> np.ndarray:
    """What a car's frames share (read-only): sky, gauge captions, labels and tracks,
    the bottom bar with its scales."""
    canvas = Canvas.blank(SIDE_W + (REAR_W if full else 0), HEIGHT)
    labels, x_force, _, x_travel, _ = _gauge_columns(n)
    canvas.text(f"force [N] (+ lifts body), full +-{force_scale:.0f}", x_force, 26, scale=1)
    canvas.text(f"travel [mm] (+ extends), ws +-{working_space * 1e3:.0f}, stop "
                f"+-{bump_stop * 1e3:.0f}", x_travel, 26, scale=1)
    w_in = working_space / bump_stop * BAR_W / 2
    for i in range(n):
        row = gauge_row(i)
        canvas.text(labels[i], 8, row)
        canvas.rect(x_force, row + 1, x_force + BAR_W, row + 1 + BAR_H, TRACK)
        canvas.rect(x_travel, row + 1, x_travel + BAR_W, row + 1 + BAR_H, OUTER)
        c = x_travel + BAR_W / 2
        canvas.rect(c - w_in, row + 1, c + w_in, row + 1 + BAR_H, TRACK)
    canvas.rect(0, BAR_Y, canvas.w, canvas.h, PANEL)
    x, ty = 10, BAR_Y + 4
    canvas.rect(x, BAR_Y + 10, x + PX_PER_M, BAR_Y + 14, PANEL_TEXT)  # the 1 m bar
    canvas.rect(x, BAR_Y + 6, x + 2, BAR_Y + 18, PANEL_TEXT)
    canvas.rect(x + PX_PER_M - 2, BAR_Y + 6, x + PX_PER_M, BAR_Y + 18, PANEL_TEXT)
    x = canvas.text("1 m", x + PX_PER_M + 8, ty, PANEL_TEXT)
    x = canvas.text(f"vertical x{EXAGGERATION:g}", x + 24, ty, PANEL_TEXT)
    if preview_s:
        canvas.rect(x + 24, BAR_Y + 8, x + 44, BAR_Y + 16, PREVIEW)
        canvas.text(f"preview {preview_s:g} s", x + 52, ty, PANEL_TEXT)
    if full:
        canvas.img[:, SIDE_W - 2:SIDE_W + 2] = (255, 255, 255)
        canvas.text("front axle from behind", SIDE_W + 16, ty, PANEL_TEXT)
    canvas.img.flags.writeable = False
    return canvas.img


def _newtons(f: float) -> str:
    return f"{f:+.0f} N" if abs(f) < 9999.5 else f"{f / 1000:+.1f} kN"


def _readings(canvas, car, y):
    """What changes from frame to frame above the scene: time, speed and road; each
    actuator's force and strut travel (bars and values)."""
    v, kmh = car.speed, car.speed * 3.6
    canvas.text(f"t {car.t:.2f} s   v {v:.1f} m/s ({kmh:.{0 if kmh >= 9.95 else 1}f} km/h)"
                f"   road {car.road_label}", 8, 5)
    n = car.n_actuators
    _, x_force, x_force_end, x_travel, x_travel_end = _gauge_columns(n)
    fs, ws, stop = car.force_scale, car.working_space, car.bump_stop
    for i in range(n):
        row = gauge_row(i)
        force, travel = y[f"Fa{i + 1}"], y[f"defl{i + 1}"]
        _force_bar(canvas, x_force, row + 1, force / fs)
        canvas.text(_newtons(force), x_force_end, row, align="right")
        _travel_bar(canvas, x_travel, row + 1, travel, ws, stop)
        canvas.text(f"{travel * 1e3:+.1f} mm", x_travel_end, row, align="right")


def _force_bar(canvas, x, y, frac):
    """A bar from the middle of its track, ``frac`` of full scale (clipped, a dark tip
    beyond)."""
    frac = _finite(frac)
    c = x + BAR_W / 2
    end = c + max(-1.0, min(1.0, frac)) * BAR_W / 2
    canvas.rect(min(c, end), y + 2, max(c, end), y + BAR_H - 2, FORCE)
    if abs(frac) > 1:
        tip = end - 4 if frac > 0 else end
        canvas.rect(tip, y + 2, tip + 4, y + BAR_H - 2, FORCE_OVER)
    canvas.rect(c - 1, y - 2, c + 1, y + BAR_H + 2, TICK)


def _travel_bar(canvas, x, y, travel, ws, stop):
    """A bar from the middle of its track, whose ends are the bump stop and light middle
    the working space: green inside it, orange beyond, red at the stop."""
    travel = _finite(travel)
    half = BAR_W / 2
    c = x + half
    a = abs(travel)
    color = TRAVEL_OK if a <= ws else TRAVEL_OVER if a < stop else TRAVEL_STOP
    end = c + max(-1.0, min(1.0, travel / stop)) * half
    canvas.rect(min(c, end), y + 2, max(c, end), y + BAR_H - 2, color)
    w_in = ws / stop * half
    for tx in (c - w_in, c + w_in):
        canvas.rect(tx - 0.5, y - 2, tx + 0.5, y + BAR_H + 2, TICK)
    canvas.rect(c - 1, y - 2, c + 1, y + BAR_H + 2, TICK)
