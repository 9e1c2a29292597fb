"""``render_mode="rgb_array"``: a side view of body, struts and wheels over the road (and
a rear view for full cars), drawn with numpy alone (no display, no extra dependency).

Vertical motion is drawn ``EXAGGERATION`` times larger than life, so that millimetres of
suspension travel show; horizontal sizes are to scale.
"""

from __future__ import annotations

import numpy as np

#: the render modes of the single env (``SuspensionEnv.metadata``)
RENDER_MODES = ("rgb_array",)
EXAGGERATION = 5.0
PX_PER_M = 110.0
WHEEL_RADIUS = 0.31  #: [m]
BODY_HEIGHT = 0.45  #: [m]
RIDE_HEIGHT = 0.55  #: body underside above the wheel centres at rest [m]
SKY, ROAD, BODY, WHEEL, STRUT, GROUND = ((235, 242, 250), (90, 90, 95), (52, 101, 164),
                                         (30, 30, 30), (200, 60, 40), (170, 160, 140))


class Canvas:
    def __init__(self, width: int, height: int):
        self.img = np.empty((height, width, 3), dtype=np.uint8)
        self.img[:] = SKY
        self.h, self.w = height, width
        yy, xx = np.mgrid[0:height, 0:width]
        self._xx, self._yy = xx + 0.5, yy + 0.5

    def polygon(self, pts, color):
        """Fill a polygon given in pixel coordinates (crossing-number test)."""
        pts = np.asarray(pts, dtype=float)
        x0, y0 = np.floor(pts.min(axis=0)).astype(int)
        x1, y1 = np.ceil(pts.max(axis=0)).astype(int)
        x0, y0, x1, y1 = max(x0, 0), max(y0, 0), min(x1, self.w), min(y1, self.h)
        if x0 >= x1 or y0 >= y1:
            return
        X, Y = self._xx[y0:y1, x0:x1], self._yy[y0:y1, x0:x1]
        inside = np.zeros(X.shape, dtype=bool)
        for (xa, ya), (xb, yb) in zip(pts, np.roll(pts, -1, axis=0)):
            crosses = (ya > Y) != (yb > Y)
            with np.errstate(divide="ignore", invalid="ignore"):
                xint = xa + (Y - ya) * (xb - xa) / (yb - ya)
            inside ^= crosses & (X < xint)
        self.img[y0:y1, x0:x1][inside] = color

    def disc(self, cx, cy, r, color):
        x0, x1 = int(max(cx - r, 0)), int(min(cx + r + 1, self.w))
        y0, y1 = int(max(cy - r, 0)), int(min(cy + r + 1, self.h))
        if x0 >= x1 or y0 >= y1:
            return
        X, Y = self._xx[y0:y1, x0:x1], self._yy[y0:y1, x0:x1]
        self.img[y0:y1, x0:x1][(X - cx) ** 2 + (Y - cy) ** 2 <= r * r] = color

    def line(self, p, q, width, color):
        (xa, ya), (xb, yb) = p, q
        d = np.array([xb - xa, yb - ya])
        L = np.hypot(*d)
        if L == 0:
            return
        nrm = np.array([-d[1], d[0]]) / L * width / 2
        self.polygon([(xa + nrm[0], ya + nrm[1]), (xb + nrm[0], yb + nrm[1]),
                      (xb - nrm[0], yb - nrm[1]), (xa - nrm[0], ya - nrm[1])], color)


def check_render_mode(render_mode: str | None) -> None:
    """Refuse a render mode the env does not have (``ValueError`` naming the modes)."""
    if render_mode is not None and render_mode not in RENDER_MODES:
        raise ValueError(f"render_mode {render_mode!r} is not supported (supported: "
                         f"{list(RENDER_MODES)})")


def render_frame(car) -> np.ndarray:
    """The current frame of a :class:`~suspension_env.envs.car.CarSimulation`."""
    # the outputs of the last step (or reset): the state the frame shows
    y = car.outputs
    n = car.n_actuators
    plant = car.plant
    full = "roll" in car.body_dofs
    side_w, h = 640, 360
    canvas = Canvas(side_w + (320 if full else 0), h)
    ground_px = h - 70  # pixel row of road height 0

    def to_px(x, z, x0=side_w / 2):
        return x0 + x * PX_PER_M, ground_px - z * PX_PER_M

    # positions along the car (front to the right); quarter car: one corner at 0
    xs = np.array([0.0]) if n == 1 else np.array([plant.lf, -plant.lr])
    corners = {1: [0], 2: [0, 1], 4: [0, 2]}[n]  # a full car's side view shows its left side
    # the road under the car, from the stream: what the front wheel met, drawn backwards
    k = car.k
    k_lo = max(k - car.render_rows, car.road.offset, 0)  # (what the car keeps of its road)
    r, _ = car.road.rows(k_lo, k + 1)
    if car.speed > 0 and r.shape[0] > 1:
        xr = xs.max() - car.speed * car.physics_dt * (k - np.arange(k_lo, k + 1))
        zr = r[:, 0] * EXAGGERATION
        pts = [to_px(x, z) for x, z in zip(xr, zr)]
        pts = [(0, pts[0][1])] + pts + [(side_w, pts[-1][1]), (side_w, h), (0, h)]
    else:
        pts = [to_px(-3, r[-1, 0] * EXAGGERATION), to_px(3, r[-1, 0] * EXAGGERATION),
               (side_w, h), (0, h)]
    canvas.polygon(pts, ROAD)

    def draw_view(positions, idx, body_dof, x0, sign=1.0):
        rot = sign * y.get(body_dof, 0.0) * EXAGGERATION if body_dof else 0.0
        z = y.get("z", 0.0) * EXAGGERATION
        base = WHEEL_RADIUS + RIDE_HEIGHT
        for xp, i in zip(positions, idx):
            zu = y[f"zu{i + 1}"] * EXAGGERATION + WHEEL_RADIUS
            zs = y[f"zs{i + 1}"] * EXAGGERATION + base
            canvas.line(to_px(xp, zu, x0), to_px(xp, zs, x0), 7, STRUT)
            cx, cy = to_px(xp, zu, x0)
            canvas.disc(cx, cy, WHEEL_RADIUS * PX_PER_M, WHEEL)
        half = (max(positions) - min(positions)) / 2 + 0.5
        mid = (max(positions) + min(positions)) / 2
        c, s = np.cos(rot), np.sin(rot)
        body = []
        for bx, bz in ((-half, 0.0), (half, 0.0), (half, BODY_HEIGHT), (-half, BODY_HEIGHT)):
            body.append(to_px(mid + bx * c - bz * s, base + z + bx * s + bz * c, x0))
        canvas.polygon(body, BODY)

    draw_view(xs, corners, "pitch" if n > 1 else None, side_w / 2)
    if full:  # rear view: left wheel on the viewer's left, roll left side up
        canvas.polygon([(side_w, ground_px), (side_w + 320, ground_px), (side_w + 320, h),
                        (side_w, h)], GROUND)
        t = plant.tf
        # seen from behind the left side is on the left, so roll (left up) turns the body
        # clockwise on screen: the drawing angle is -roll
        draw_view(np.array([-t, t]), [0, 1], "roll", side_w + 160, sign=-1.0)
        canvas.img[:, side_w - 2:side_w + 2] = (255, 255, 255)
    return canvas.img
