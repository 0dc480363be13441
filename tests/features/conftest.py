"""Shared helpers of the feature tests: a machine-frequency dict from closed-form kinematics.

The kinematics are those of docs/model.md §2 (Harris & Kotzalas, outer ring fixed),
written out here independently of the package: fc = fi/2 (1 - gamma),
fb = Dm/(2 Db) (1 - gamma**2) fi, BPFO = Z fc, BPFI = Z (fi - fc),
gamma = Db cos(alpha0) / Dm, for the paper's bearing (Z = 10, Db = 12.7 mm,
Dm = 70 mm, alpha0 = 10.2 deg) and gear pair (26/157).
"""
import math

import numpy as np
import pytest

from faultgen.signals import Signals, channel_names

Z = 10
DB_M, DM_M, ALPHA0_RAD = 12.7e-3, 70e-3, math.radians(10.2)
GAMMA = DB_M * math.cos(ALPHA0_RAD) / DM_M


def bearing_freqs(fi_hz, z=Z):
    fc = 0.5 * fi_hz * (1 - GAMMA)
    fb = DM_M / (2 * DB_M) * (1 - GAMMA ** 2) * fi_hz
    return {"shaft_hz": fi_hz, "cage_hz": fc, "ball_spin_hz": fb, "ball_pass_outer_hz": z * fc,
            "ball_pass_inner_hz": z * (fi_hz - fc), "ball_count": z}


def make_machine(input_hz=20.0, teeth=(26, 157)):
    out_hz = input_hz * teeth[0] / teeth[1]
    return {
        "input_shaft_hz": input_hz,
        "output_shaft_hz": out_hz,
        "mesh_hz": teeth[0] * input_hz,
        "teeth": list(teeth),
        "bearings": {"B1": bearing_freqs(input_hz), "B2": bearing_freqs(input_hz),
                     "B3": bearing_freqs(out_hz), "B4": bearing_freqs(out_hz)},
    }


def noise_run(machine, fs_hz=10_000.0, n=2 ** 15, seed=0, sigma=1e-3, names=None, extra=None,
              metadata=None):
    """Signals of white noise on every channel, plus ``extra[name](t)`` added per channel."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / fs_hz
    names = channel_names() if names is None else names
    ch = {}
    for name in names:
        x = sigma * rng.standard_normal(n)
        if extra and name in extra:
            x = x + extra[name](t)
        ch[name] = x.astype(np.float32)
    meta = {"machine": machine} if metadata is None else metadata
    return Signals(ch, fs_hz, meta)


@pytest.fixture
def machine():
    return make_machine()


@pytest.fixture
def mk_machine():
    return make_machine


@pytest.fixture
def mk_run():
    return noise_run
