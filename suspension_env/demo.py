"""Physics demo: the passive seed-000 half car on an ISO 8608 road.

Run ``python -m suspension_env.demo [--road-class C] [--speed 20] [--seed 0]``.  It
prints the Wk-weighted r.m.s. body acceleration (ISO 2631-1) from a time simulation
and, as a cross-check, from the frequency-domain integral of the linear model.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence

import numpy as np

from suspension_env.command_line import description
from suspension_env.physics import get_parameter_set, simulate
from suspension_env.physics.metrics import (
    a_w_rms,
    comfort_label,
    dynamic_tire_load_ratio,
    road_response_rms,
    static_tire_loads,
    travel_usage,
    weighted_acceleration,
)
from suspension_env.physics.road import RoadInput, iso8608_tracks


def passive_half_car_aw(road_class: str = "C", speed: float = 20.0, seed: int = 0,
                        duration: float = 120.0, fs: float = 1000.0) -> dict:
    """Simulate the passive (MR dampers off) seed-000 half car and return its metrics."""
    pset = get_parameter_set("seed000_halfcar_mr")
    model = pset.linear_model()  # nominal M0 = 800 kg, I0 = 1275 kg m^2, tau0 = 0.02 s
    rng = np.random.default_rng(seed)
    track = iso8608_tracks(rng, road_class, tracks=1)[0]
    road = RoadInput.for_plant(pset.plant, track)  # rear wheel delayed by wheelbase / V
    dt = 1.0 / fs
    t = np.arange(int(duration * fs)) * dt
    u = np.zeros((len(model.inputs), t.size))
    u[model.input_index(["zr1", "zr2"])] = road.time_series(t, speed)
    _, y = simulate(model, u, dt)
    acc = y[model.output_index("z_acc")[0]]
    skip = int(5 * fs)  # drop the start-up transient
    aw = a_w_rms(weighted_acceleration(acc, fs, "Wk")[skip:])
    # dynamic tire force kt (zr - zu) + ct (zr' - zu'): the model has no tire_force
    # output where ct > 0 (it needs the road velocity), so form it here
    p = pset.plant
    kt, ct = np.array([[p.kt_f], [p.kt_r]]), np.array([[p.ct_f], [p.ct_r]])
    tire = y[model.output_index(["tire1", "tire2"])]
    zu_vel = y[model.output_index(["zu1_vel", "zu2_vel"])]
    zr_vel = road.velocities(speed * t, speed)
    force = -kt * tire + ct * (zr_vel - zu_vel)
    dtl = dynamic_tire_load_ratio(force[:, skip:], static_tire_loads(p))
    travel = travel_usage(y[model.output_index(["defl1", "defl2"])][:, skip:],
                          pset.working_space)

    # frequency domain: a_w^2 = int |Wk (H1 + H2 e^{-j 2 pi f L/V})|^2 Gd(f) df
    aw_freq = road_response_rms(model, "z_acc", pset.plant, speed, road_class,
                                weighting="Wk")["z_acc"]
    return {"a_w": float(aw), "a_w_frequency_domain": aw_freq,
            "comfort": comfort_label(aw), "dynamic_tire_load_ratio": dtl,
            "travel_peak_ratio": travel["peak_ratio"]}


def main(argv: Sequence[str] | None = None) -> None:
    """Run the demo with the command-line arguments ``argv`` (default ``sys.argv[1:]``)
    and print the metrics."""
    ap = argparse.ArgumentParser(description=description(__doc__))
    ap.add_argument("--road-class", default="C",
                    help="ISO 8608 road class, A to H (default C)")
    ap.add_argument("--speed", type=float, default=20.0, help="vehicle speed [m/s]")
    ap.add_argument("--seed", type=int, default=0, help="the road's random seed (default 0)")
    ap.add_argument("--duration", type=float, default=120.0, help="simulated time [s]")
    args = ap.parse_args(argv)
    r = passive_half_car_aw(args.road_class, args.speed, args.seed, args.duration)
    print(f"passive seed-000 half car, ISO 8608 class {args.road_class} at {args.speed} m/s")
    print(f"  Wk-weighted rms body acceleration a_w = {r['a_w']:.3f} m/s^2 "
          f"(time simulation; frequency-domain integral {r['a_w_frequency_domain']:.3f})")
    print(f"  ISO 2631-1 Annex C: {' / '.join(r['comfort'])}")
    print("  dynamic tire load ratio front/rear = "
          + " / ".join(f"{v:.3f}" for v in r["dynamic_tire_load_ratio"]))
    print("  peak strut travel / working space front/rear = "
          + " / ".join(f"{v:.2f}" for v in r["travel_peak_ratio"]))


if __name__ == "__main__":
    main()
