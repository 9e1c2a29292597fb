"""The rgb_array frames (text, gauges, the road ahead, the preview) and human mode."""

import sys

import gymnasium as gym
import numpy as np
import pytest

import suspension_env  # noqa: F401  (registers the ids)
from suspension_env.envs import SuspensionEnv, render
from suspension_env.physics.road import seed000_bump


def make(env_id="HalfCarMR-v0", **kw):
    env = gym.make(env_id, render_mode="rgb_array", **kw)
    env.reset(seed=0)
    return env


def is_color(frame, color):
    return np.all(frame == np.asarray(color, dtype=np.uint8), axis=-1)


def find_text(frame, s, scale=2, color=render.TEXT):
    """Top-left corners ``(row, column)`` where ``s`` is written in the frame: its
    pixels in ``color`` and the blank ones of its glyphs in another."""
    mask = render.text_mask(s, scale)
    ink = is_color(frame, color)
    windows = np.lib.stride_tricks.sliding_window_view(ink, mask.shape)
    return [tuple(p) for p in np.argwhere((windows == mask).all(axis=(2, 3)))]


def set_outputs(env, **values):
    """Overwrite outputs of the last step (what the frame shows) by signal name."""
    sim = env.unwrapped.sim
    for name, v in values.items():
        sim.y[sim.signal_names.index(name)] = v


def surface_rows(frame, cols):
    """Per pixel column the first row of road (fill or edge) in the scene."""
    region = frame[render.GROUND_PX - 80:render.BAR_Y, cols]
    road = is_color(region, render.ROAD) | is_color(region, render.ROAD_EDGE)
    assert road.any(axis=0).all()
    return render.GROUND_PX - 80 + np.argmax(road, axis=0)


@pytest.mark.parametrize("env_id,width", [("QuarterCarMR-v0", 640), ("HalfCarSharp-v0", 640),
                                          ("FullCarMR-v0", 960)])
def test_frame_shape_and_dtype(env_id, width):
    frame = make(env_id).render()
    assert frame.shape == (360, width, 3) and frame.dtype == np.uint8
    assert frame.flags.c_contiguous and frame.flags.writeable  # (a fresh array each call)


def test_font():
    glyphs = {ch: render.text_mask(ch).tobytes() for ch in render.FONT}
    assert len(set(glyphs.values())) == len(glyphs)  # every glyph its own
    assert not render.text_mask(" ").any()
    assert render.text_mask("m/s", 2).shape == (16, 36)
    # a character without a glyph is a box; non-ASCII is "?"
    assert np.array_equal(render.text_mask("\x01")[[0, 6], :5], np.ones((2, 5), bool))
    assert np.array_equal(render.text_mask("\u00b1"), render.text_mask("?"))


def test_text_shows_time_speed_and_road():
    env = make("HalfCarMR-v0", road="iso:C")
    first = env.render()
    header = "t 0.00 s   v 20.0 m/s (72 km/h)   road iso:C"
    assert find_text(first, header) == [(5, 8)]
    for _ in range(50):
        env.step(np.zeros(2))
    later = env.render()
    assert find_text(later, "t 0.50 s") == [(5, 8)]
    assert np.any(later[:22] != first[:22])
    slow = make("QuarterCarSharp-v0", road="bump", speed=5.0).render()
    assert find_text(slow, "v 5.0 m/s (18 km/h)") and find_text(slow, "road bump")
    walking = make("QuarterCarMR-v0", road="flat", speed=1.5).render()
    assert find_text(walking, "v 1.5 m/s (5.4 km/h)")
    # the scales
    assert find_text(first, "vertical x5", color=render.PANEL_TEXT)
    assert find_text(first, "1 m", color=render.PANEL_TEXT)
    assert find_text(first, "ws +-80, stop +-120", scale=1)  # (HalfCarMR: 80 mm, 1.5x)
    assert find_text(first, "full +-3000", scale=1)  # (force_scale)


def test_bars_follow_force_and_travel():
    env = make("QuarterCarMR-v0", road="flat")
    car = env.unwrapped.sim
    fs, ws = car.force_scale, car.working_space
    top = render.gauge_row(0) + 1
    rows = slice(top, top + render.BAR_H)

    def columns(frame, color):  # how many columns the bar of ``color`` spans (ticks on it)
        c = np.flatnonzero(is_color(frame[rows], color).any(axis=0))
        return c.max() - c.min() + 1 if c.size else 0

    set_outputs(env, Fa1=0.0, defl1=0.0)
    rest = env.render()
    assert columns(rest, render.FORCE) == 0 and columns(rest, render.TRAVEL_OK) == 0
    assert find_text(rest, "+0 N") and find_text(rest, "+0.0 mm")
    half = render.BAR_W / 2
    set_outputs(env, Fa1=0.5 * fs, defl1=0.5 * ws)
    frame = env.render()
    assert abs(columns(frame, render.FORCE) - 0.5 * half) <= 1.5
    stop = car.bump_stop
    assert abs(columns(frame, render.TRAVEL_OK) - 0.5 * ws / stop * half) <= 1.5
    assert find_text(frame, f"+{0.5 * fs:.0f} N") and find_text(frame, f"+{500 * ws:.1f} mm")
    set_outputs(env, Fa1=-2 * fs, defl1=-1.2 * ws)  # beyond full scale; beyond the ws
    frame = env.render()
    assert abs(columns(frame, render.FORCE) + columns(frame, render.FORCE_OVER) - half) <= 1.5
    assert columns(frame, render.FORCE_OVER) > 0
    assert abs(columns(frame, render.TRAVEL_OVER) - 1.2 * ws / stop * half) <= 1.5
    set_outputs(env, defl1=2 * stop)  # at the bump stop: the whole half, red
    assert abs(columns(env.render(), render.TRAVEL_STOP) - half) <= 1.5
    set_outputs(env, Fa1=float("nan"), defl1=float("inf"))  # a blown-up state still draws
    assert env.render().shape == rest.shape


def test_road_ahead_is_the_bump_to_come():
    env = make("HalfCarMR-v0", road="bump", speed=5.0)
    car = env.unwrapped.sim
    x_front = render.CAR_X + car.plant.lf * render.PX_PER_M
    cols = np.arange(int(x_front + render.WHEEL_RADIUS * render.PX_PER_M) + 3, render.SIDE_W)
    rows = surface_rows(env.render(), cols)
    # the bump (3 cm, 0.8 m long) starts 0.5 m ahead of the front wheel at t = 0
    x = (cols + 0.5 - x_front) / render.PX_PER_M
    expected = render.GROUND_PX - seed000_bump(5.0).height(x) * 5 * render.PX_PER_M
    assert np.ptp(rows) >= 15  # (not flat: 3 cm drawn 5x is 16.5 px)
    assert np.max(np.abs(rows - np.ceil(expected - 0.5))) <= 1


def test_road_ahead_is_what_the_car_then_drives():
    """On a random road the stretch drawn ahead of the car is the one drawn behind it
    once the car has driven over it (20 m/s: 10 steps are 2 m, 220 px)."""
    env = make("HalfCarMR-v0", road="iso:C")
    before = env.render()
    for _ in range(10):
        env.step(np.zeros(2))
    after = env.render()
    cols = np.arange(380, render.SIDE_W)
    # (not under the front wheel of the later frame, whose tire covers the road there)
    x_front = render.CAR_X + env.unwrapped.sim.plant.lf * render.PX_PER_M
    cols = cols[np.abs(cols - 220 - x_front) > render.WHEEL_RADIUS * render.PX_PER_M + 2]
    ahead, behind = surface_rows(before, cols), surface_rows(after, cols - 220)
    assert np.ptp(ahead) >= 3  # (not flat)
    assert np.mean(ahead == behind) > 0.95 and np.max(np.abs(ahead - behind)) <= 1


def test_preview_marked_ahead_of_the_front_wheel():
    env = make("HalfCarMR-v0", road="iso:C", preview=10)
    car = env.unwrapped.sim
    frame = env.render()
    scene = frame[render.GROUND_PX - 80:render.BAR_Y]
    marked = np.flatnonzero((is_color(scene, render.PREVIEW)
                             | is_color(scene, render.PREVIEW_DOT)).any(axis=0))
    x_front = render.CAR_X + car.plant.lf * render.PX_PER_M
    reach = 10 * car.control_dt * car.speed * render.PX_PER_M  # 2 m
    assert marked.min() >= x_front - 1 and marked.max() <= x_front + reach + 2  # (a dot)
    # (the front wheel is drawn over the band's start where its tire is compressed into
    # the road: at most its radius is hidden)
    assert marked.size >= reach - render.WHEEL_RADIUS * render.PX_PER_M
    # a 4x4 dot per height; the first, 0.2 m ahead, may lie partly under the front wheel
    # (radius 0.31 m, drawn after the road) where the road ahead rises
    assert 9 * 16 <= is_color(scene, render.PREVIEW_DOT).sum() <= 10 * 16
    assert find_text(frame, "preview 0.1 s", color=render.PANEL_TEXT)
    plain = make("HalfCarMR-v0", road="iso:C").render()
    assert not is_color(plain, render.PREVIEW).any()


@pytest.mark.parametrize("env_id,kw,released", [
    ("FullCarMR-v0", {"road": "iso:C", "preview": 5}, True),
    ("HalfCarMR-v0", {"road": "bump", "speed": 5.0}, True),
    # the slowest car: 90 rows a pixel, 35 000 rows read ahead
    ("QuarterCarMR-v0", {"road": "iso:B", "speed": 0.1}, False),
])
def test_rendering_does_not_change_the_episode(env_id, kw, released):
    """Reading the road ahead (and the frames) leaves the trajectory bit for bit, also
    where the road is released behind the car meanwhile."""
    shown, plain = (gym.make(env_id, render_mode=m, episode_seconds=3.0, **kw)
                    for m in ("rgb_array", None))
    rng = np.random.default_rng(1)
    a = rng.uniform(-1, 1, (300, shown.action_space.shape[0]))
    o1, _ = shown.reset(seed=7)
    shown.render()
    o2, _ = plain.reset(seed=7)
    assert np.array_equal(o1, o2)
    for i in range(300):
        s1, s2 = shown.step(a[i]), plain.step(a[i])
        shown.render()
        assert np.array_equal(s1[0], s2[0]) and s1[1:4] == s2[1:4], i
        assert np.array_equal(shown.unwrapped.sim.y, plain.unwrapped.sim.y), i
    assert (shown.unwrapped.sim.road.offset > 0) == released


def test_standing_still():
    env = make("FullCarSharp-v0", road="flat", speed=0.0, preview=3)
    frame = env.render()
    assert find_text(frame, "v 0.0 m/s (0.0 km/h)")
    rows = surface_rows(frame, np.arange(render.SIDE_W - 2))  # (less the views' border)
    assert np.ptp(rows) == 0  # flat, and nothing previewed ahead
    assert not is_color(frame[:render.BAR_Y], render.PREVIEW).any()


def test_human_mode_shows_the_frames(monkeypatch):
    pygame = pytest.importorskip("pygame")
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    env = gym.make("HalfCarMR-v0", render_mode="human", episode_seconds=0.05)
    try:
        assert env.render_mode == "human" and env.unwrapped.render_mode == "rgb_array"
        assert "human" in env.metadata["render_modes"]
        env.reset(seed=0)
        for _ in range(3):
            env.step(np.zeros(2))
        window = pygame.display.get_surface()
        assert window.get_size() == (640, 360)
        shown = pygame.surfarray.array3d(window).transpose(1, 0, 2)
        assert np.array_equal(shown, env.unwrapped.render())
        assert env.render() is None  # (HumanRendering draws at reset and step)
    finally:
        env.close()


def test_human_mode_without_pygame_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "pygame", None)  # (import pygame fails)
    with pytest.raises(gym.error.DependencyNotInstalled, match=r'suspension_env\[render\]'):
        gym.make("HalfCarMR-v0", render_mode="human")
    # built directly: says how to get human mode
    with pytest.raises(ValueError, match="gymnasium.make.*HumanRendering.*suspension_env"):
        SuspensionEnv("HalfCarMR-v0", render_mode="human")
    with pytest.raises(ValueError, match="'ansi' is not supported"):
        SuspensionEnv("HalfCarMR-v0", render_mode="ansi")


@pytest.mark.parametrize("env_id,width", [("QuarterCarMR-v0", 640), ("FullCarMR-v0", 960)])
def test_record_video_writes_the_frames(tmp_path, env_id, width):
    """gymnasium's RecordVideo (moviepy) records a whole episode of the rgb_array view
    (full cars: the side and the rear view), at the env's frame rate."""
    pytest.importorskip("moviepy")
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")
    from gymnasium.wrappers import RecordVideo
    env = gym.make(env_id, render_mode="rgb_array", episode_seconds=0.5)
    env = RecordVideo(env, str(tmp_path / "videos"), episode_trigger=lambda e: e == 0,
                      disable_logger=True)
    env.reset(seed=0)
    first = env.unwrapped.render()
    steps, done = 0, False
    while not done:
        steps, done = steps + 1, any(env.step(env.action_space.sample())[2:4])
    env.close()
    (video,) = (tmp_path / "videos").glob("*.mp4")
    frames = imageio_ffmpeg.read_frames(str(video))
    meta = next(frames)
    assert meta["size"] == (width, 360)
    assert meta["fps"] == env.metadata["render_fps"]
    decoded = np.frombuffer(next(frames), np.uint8).reshape(360, width, 3)
    assert np.abs(decoded.astype(int) - first).mean() < 8  # (lossy: close, not equal)
    assert 1 + sum(1 for _ in frames) == steps + 1  # the reset frame and one per step
