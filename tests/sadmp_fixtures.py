"""Synthetic demonstrations shared by the sadmp tests (deterministic, seeded)."""

from __future__ import annotations

import numpy as np


def min_jerk(s: np.ndarray) -> np.ndarray:
    """Minimum-jerk profile 10s³ − 15s⁴ + 6s⁵ (starts and ends at rest)."""
    return 10 * s**3 - 15 * s**4 + 6 * s**5


def reaching_demo(
    t: np.ndarray, start: np.ndarray, goal: np.ndarray, bump: np.ndarray
) -> np.ndarray:
    """A reaching movement at rest at both ends with a sideways bump (the style), (T, D)."""
    s = (t - t[0]) / (t[-1] - t[0])
    return start + np.outer(min_jerk(s), goal - start) + np.outer(np.sin(np.pi * s) ** 2, bump)


def demo_3d(n: int = 500, duration: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """The benchmark's demonstration: 3-D, ``duration`` s, ``n`` samples, at rest at both ends."""
    t = np.linspace(0.0, duration, n)
    x = reaching_demo(t, np.array([0.0, 0.0, 0.0]), np.array([0.4, 0.1, -0.2]),
                      np.array([0.05, 0.3, 0.1]))
    return t, x


def two_style_demos(
    n_per_style: int = 10, seed: int = 0, n: int = 120, duration: float = 0.8
) -> tuple[list[tuple[np.ndarray, np.ndarray]], np.ndarray]:
    """Two styles of 2-D reaching with human-like variation; returns (demos, true labels)."""
    rng = np.random.default_rng(seed)
    demos, labels = [], []
    specs = [(np.array([1.0, 0.2]), np.array([0.0, 0.5])),
             (np.array([0.3, 1.0]), np.array([0.5, -0.4]))]
    for label, (goal, bump) in enumerate(specs):
        for _ in range(n_per_style):
            dur = duration * rng.uniform(0.9, 1.1)
            t = np.sort(np.concatenate([[0.0, dur], rng.uniform(0.0, dur, n - 2)]))
            g = goal + rng.normal(0.0, 0.01, 2)
            b = bump * rng.uniform(0.85, 1.15)
            x = reaching_demo(t, np.zeros(2) + rng.normal(0.0, 0.003, 2), g, b)
            demos.append((t, x))
            labels.append(label)
    order = rng.permutation(len(demos))
    return [demos[i] for i in order], np.array(labels)[order]
