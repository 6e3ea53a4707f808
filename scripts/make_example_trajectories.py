#!/usr/bin/env python3
"""Regenerates the bundled example trajectories in examples/ (see examples/README.md).

A 90 s lawn-mower survey at about 10 m altitude (2 m/s, 30 m legs, 6 m spacing) as the
ground truth, and two estimates with random-walk drift in position and yaw plus white
noise: `survey_vio.tum` (small drift) and `survey_vo.tum` (larger drift, 1 % scale error).
They exist so `perch eval` has a default input that ships with the project.
"""
import math
import random

RATE_HZ = 20.0
DURATION_S = 90.0
T0_NS = 1_700_000_000_000_000_000


def ground_truth(t):
    speed, leg, radius = 2.0, 30.0, 3.0
    s = speed * t
    period = leg + math.pi * radius
    k, r = int(s // period), s % period
    forward = k % 2 == 0
    y0 = 2 * radius * k
    if r < leg:
        x, y, yaw = (r if forward else leg - r), y0, (0.0 if forward else math.pi)
    else:
        a = (r - leg) / radius
        cx = leg if forward else 0.0
        sign = 1.0 if forward else -1.0
        x, y = cx + sign * radius * math.sin(a), y0 + radius - radius * math.cos(a)
        yaw = (0.0 if forward else math.pi) + a
    return x, y, 10.0 + 0.3 * math.sin(0.2 * t), yaw


def quaternion(roll, pitch, yaw):
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy, cr * cp * cy + sr * sp * sy)


def write(path, drift_m=0.0, drift_yaw=0.0, noise_m=0.0, scale=1.0, seed=7):
    rng = random.Random(seed)
    ex = ey = ez = eyaw = 0.0
    with open(path, "w") as f:
        f.write("# t[s] x y z qx qy qz qw  (perch example, see examples/README.md)\n")
        for i in range(int(DURATION_S * RATE_HZ)):
            t = i / RATE_HZ
            x, y, z, yaw = ground_truth(t)
            if drift_m > 0.0:
                ex += rng.gauss(0, drift_m)
                ey += rng.gauss(0, drift_m)
                ez += rng.gauss(0, drift_m / 2)
                eyaw += rng.gauss(0, drift_yaw)
                c, s = math.cos(eyaw), math.sin(eyaw)
                x, y = c * x - s * y, s * x + c * y
                x = scale * x + ex + rng.gauss(0, noise_m)
                y = scale * y + ey + rng.gauss(0, noise_m)
                z = scale * z + ez + rng.gauss(0, noise_m)
                yaw += eyaw
            q = quaternion(0.04 * math.cos(0.4 * t), 0.04 * math.sin(0.5 * t), yaw)
            t_ns = T0_NS + round(t * 1e9)
            f.write("%d.%09d %.6f %.6f %.6f %.9f %.9f %.9f %.9f\n"
                    % (t_ns // 10**9, t_ns % 10**9, x, y, z, *q))


if __name__ == "__main__":
    write("examples/survey_gt.tum")
    write("examples/survey_vio.tum", drift_m=0.004, drift_yaw=0.00005, noise_m=0.01, seed=1)
    write("examples/survey_vo.tum", drift_m=0.012, drift_yaw=0.0002, noise_m=0.02, scale=1.01, seed=2)
