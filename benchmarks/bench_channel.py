"""Benchmark of the channel step: SNR map on a 1000 x 1000 grid with 8 obstacles and fading.

Run: ``python benchmarks/bench_channel.py``. Prints the median of a few runs of each stage, side
by side with the bundled 0.5 m grid (200 x 200 cells), and the ratio to the 2 s target.
"""

from __future__ import annotations

import statistics
import time

import numpy as np

from canav_verify.channel import compute_snr_map, effective_workspace
from canav_verify.channel.random_fields import rician_fading_db, shadowing_field
from canav_verify.channel.snr_model import DeterministicChannel
from canav_verify.channel.snrmap import grid_nodes
from canav_verify.workspace import Workspace

TARGET_S = 2.0


def _workspace(shadowing: bool, holes: bool = False) -> Workspace:
    """8 obstacles on a ring around a central base station.

    ``holes=False``: strong shadows that reach the boundary (they set R'). ``holes=True``: weak
    shadows and 15 dB less power, so that fading digs holes inside R' (virtual obstacles).
    """
    ring = [(50 + 30 * np.cos(a), 50 + 30 * np.sin(a)) for a in np.linspace(0, 2 * np.pi, 9)[:-1]]
    obstacles = [{"name": f"o{k}", "center": [float(x), float(y)], "radius": 4.0 + (k % 3),
                  "attenuation_db_per_m": 0.3 if holes else 0.5 + 0.25 * k}
                 for k, (x, y) in enumerate(ring)]
    return Workspace.from_dict({
        "name": "bench-8-obstacles",
        "workspace": {"center": [50.0, 50.0], "radius": 50.0},
        "robots": [{"name": "r1", "radius": 2.0, "start": [40.0, 50.0]},
                   {"name": "r2", "radius": 2.0, "start": [50.0, 40.0]}],
        "obstacles": obstacles,
        "base_station": {"position": [50.0, 50.0]},
        "target": {"start": [60.0, 55.0], "region": {"center": [60.0, 55.0], "radius": 2.0}},
        "navigation": {"kappa": 10.0, "log10_mu": 3.0},
        "certification": {"delta": 1.0, "epsilon": 4.0},
        "channel": {"transmit_power_dbm": -5.0 if holes else 10.0, "noise_floor_dbm": -120.0,
                    "grid_resolution_m": 0.1,
                    "fading": {"enabled": True, "seed": 2},
                    "shadowing": {"enabled": shadowing, "seed": 1}},
    })


def _median_time(fn, repeat=3):
    times, out = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times), out


def main() -> None:
    rows = []
    for holes in (False, True):
        for shadowing in (False, True):
            ws = _workspace(shadowing, holes)
            for res in (0.5, 0.1):
                t_map, m = _median_time(lambda ws=ws, res=res: compute_snr_map(ws, resolution=res))
                t_eff, eff = _median_time(
                    lambda ws=ws, m=m: effective_workspace(ws, m, check_feasible=False))
                rows.append((holes, shadowing, m.shape, t_map, t_eff, m.counts(), eff))
    print("SNR map and virtual-obstacle extraction, 8 obstacles, Rician fading (median of 3)")
    print(f"{'layout':>7} {'lognorm':>7} {'cells':>11} {'map s':>7} {'/target':>7} "
          f"{'extract s':>9} {'unsafe':>7} {'undecid':>7} {'virtual':>7} {'merged':>6} "
          f"{'R_eff':>6}")
    for holes, sh, shape, tm, te, c, eff in rows:
        merged = sum(v.source == "merged" for v in eff.virtual_obstacles)
        print(f"{'holes' if holes else 'shadow':>7} {str(sh):>7} {shape[0]:>5}x{shape[1]:<5} "
              f"{tm:7.3f} {tm / TARGET_S:7.2f} {te:9.3f} {c['unsafe']:7d} {c['undecided']:7d} "
              f"{len(eff.virtual_obstacles):7d} {merged:6d} {eff.radius:6.2f}")

    # Stage breakdown on the 1000 x 1000 grid (fading only).
    ws = _workspace(False)
    x, y = grid_nodes(ws, 0.1)
    det = DeterministicChannel.from_workspace(ws)
    t_nodes, _ = _median_time(lambda: det.snr_db(x[None, :], y[:, None]))
    t_cells, _ = _median_time(lambda: det.enclose_cells(x, y))
    t_fade, _ = _median_time(lambda: rician_fading_db((y.size, x.size), k_factor=14.56, seed=2))
    t_shadow, _ = _median_time(lambda: shadowing_field((y.size, x.size), 0.1, variance=10.24,
                                                       decorrelation=3.09, seed=1))
    print("\nStage breakdown, 1001 x 1001 nodes (median of 3):")
    for name, t in [("deterministic SNR at nodes", t_nodes),
                    ("sound cell enclosure (8 chords)", t_cells),
                    ("Rician fading field", t_fade),
                    ("log-normal shadowing (circulant embedding)", t_shadow)]:
        print(f"  {name:45s} {t:7.3f} s")


if __name__ == "__main__":
    main()
