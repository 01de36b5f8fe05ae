"""A small pure runner for testing the sweep machinery alone (not used end to end)."""

import time


def analytic_runner(scenario, overrides):
    """metrics of a 'plant' a, b: fails for a > 1.8, diverges for b > 0.9."""
    a = float(overrides.get("a", 1.0))
    b = float(overrides.get("b", 0.0))
    delay = float(overrides.get("delay", 0.0))
    if delay:
        time.sleep(delay)
    if a > 1.8:
        raise ValueError(f"a: got {a}, expected <= 1.8")
    diverged = {"v": {"t": 1.5, "state": "q[0] = nan"}} if b > 0.9 else {}
    return {
        "metrics": {"v.prod": a * b, "v.sum": a + b},
        "claims": [{"scenario": scenario, "claim": "positive", "holds": a * b > 0}],
        "diverged": diverged,
    }
