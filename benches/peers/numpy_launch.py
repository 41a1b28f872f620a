#!/usr/bin/env python3
"""The NumPy peer of the lane benchmark (benches/lane_backend.rs).

A lean four-wheel launch model written the way a NumPy user would, vectorized
over the variants: longitudinal dynamics only, open differentials at front,
centre and rear (each wheel gets a quarter of the motor torque), a
magic-formula tire per wheel with its own friction (split: left dry, right
ice), quasi-static longitudinal load transfer from the previous step's
acceleration, aerodynamic drag, explicit Euler at dt = 1 ms. It is simpler
than diffsweep's model (no lateral or yaw dynamics, no roll or pitch, no
implicit wheel solve), so it is a generous yardstick for speed.

    python3 benches/peers/numpy_launch.py [--variants N] [--duration S]

prints one line `numpy_launch variants=N steps=K seconds=T rate=R` (R in
variant-steps per second) and the mean final speed as a sanity check. NumPy
runs element-wise kernels on one core; OPENBLAS/OMP threads are irrelevant.
"""

import argparse
import time

import numpy as np


def launch(n, duration_s, dt=1e-3):
    rng = np.random.default_rng(7)
    m = 1900.0 + 300.0 * rng.random(n)  # kg
    a, b, h = 1.35, 1.45, 0.60  # m: CG to axles, CG height
    L = a + b
    r, J = 0.35, 1.2  # m, kg m^2
    B, C, E = 10.0, 1.9, 0.97
    mu = np.empty((n, 4))
    mu[:, [0, 2]] = 1.0  # left wheels on dry
    mu[:, [1, 3]] = 0.1  # right wheels on ice
    torque = 1500.0 + 500.0 * rng.random(n)  # N m at the wheels in total
    drag = 0.5 * 1.2 * 0.35 * 2.6
    g = 9.81
    vx = np.zeros(n)
    omega = np.zeros((n, 4))
    ax = np.zeros(n)
    t_wheel = (torque / 4.0)[:, None]
    steps = int(round(duration_s / dt))
    for _ in range(steps):
        fz_front = m * (g * b - ax * h) / L / 2.0
        fz_rear = m * (g * a + ax * h) / L / 2.0
        fz = np.stack([fz_front, fz_front, fz_rear, fz_rear], axis=1)
        slip_speed = omega * r - vx[:, None]
        den = np.maximum(np.maximum(np.abs(vx)[:, None], np.abs(omega * r)), 1.0)
        kappa = slip_speed / den
        bk = B * kappa
        fx = mu * fz * np.sin(C * np.arctan(bk - E * (bk - np.arctan(bk))))
        omega += dt * (t_wheel - r * fx) / J
        ax = (fx.sum(axis=1) - drag * vx * np.abs(vx)) / m
        vx += dt * ax
    return steps, vx


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--variants", type=int, default=10_000)
    ap.add_argument("--duration", type=float, default=10.0)
    args = ap.parse_args()
    t0 = time.perf_counter()
    steps, vx = launch(args.variants, args.duration)
    el = time.perf_counter() - t0
    rate = args.variants * steps / el
    print(
        f"numpy_launch variants={args.variants} steps={steps} seconds={el:.3f} "
        f"rate={rate:.4e} mean_final_speed_mps={vx.mean():.2f}"
    )


if __name__ == "__main__":
    main()
