"""The sweep's summary: per engine, condition and controller the median and 95th percentile of the
IAE and of the final error; the proposed controller's win rate against each baseline over paired
runs (same engine, seed, path, disturbance, noise and robot variation) with a bootstrap confidence
interval. Computed from the results rows alone, sorted by key, so a resumed sweep and an
uninterrupted one print the same summary."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

BOOTSTRAP_SAMPLES = 2000
CONFIDENCE = 0.95
BOOTSTRAP_SEED = 0


@dataclass(frozen=True)
class GroupStats:
    engine: str
    condition: str
    controller: str
    runs: int
    iae_median: float
    iae_p95: float
    final_median: float
    final_p95: float


@dataclass(frozen=True)
class WinRate:
    engine: str
    baseline: str
    pairs: int
    rate: float  # ties count half
    low: float
    high: float


@dataclass(frozen=True)
class Summary:
    groups: list[GroupStats]
    wins: list[WinRate]
    proposed: str

    def as_dict(self) -> dict[str, object]:
        return {"proposed": self.proposed, "groups": [g.__dict__ for g in self.groups],
                "win_rates": [w.__dict__ for w in self.wins]}

    def text(self) -> str:
        out = ["| engine | condition | controller | runs | IAE median | IAE p95 | final error median [m] | "
               "final error p95 [m] |", "| --- | --- | --- | --- | --- | --- | --- | --- |"]
        out += [f"| {g.engine} | {g.condition} | {g.controller} | {g.runs} | {g.iae_median:.2f} | {g.iae_p95:.2f} | "
                f"{g.final_median:.3f} | {g.final_p95:.3f} |" for g in self.groups]
        if self.wins:
            out += ["", f"| engine | {self.proposed} vs | pairs | win rate (IAE lower) | "
                        f"{100 * CONFIDENCE:.0f} % bootstrap CI |", "| --- | --- | --- | --- | --- |"]
            out += [f"| {w.engine} | {w.baseline} | {w.pairs} | {100 * w.rate:.1f} % | "
                    f"{100 * w.low:.1f}-{100 * w.high:.1f} % |" for w in self.wins]
        return "\n".join(out)


def condition_of(row: dict[str, str], several_noise_levels: bool) -> str:
    cond = f"{row['path']}, {row['disturbance']}"
    return cond + (f", noise {float(row['noise_sigma']):g} m" if several_noise_levels else "")


def bootstrap_ci(wins: np.ndarray, rng: np.random.Generator) -> tuple[float, float]:
    """Percentile interval of the mean of `wins` (1, 0.5 or 0 per pair) over resampled pairs."""
    idx = rng.integers(0, len(wins), (BOOTSTRAP_SAMPLES, len(wins)))
    means = wins[idx].mean(axis=1)
    tail = (1 - CONFIDENCE) / 2
    return float(np.quantile(means, tail)), float(np.quantile(means, 1 - tail))


def summarise(rows: list[dict[str, str]], proposed: str, controllers: tuple[str, ...]) -> Summary:
    rows = sorted(rows, key=lambda r: (r["engine"], r["path"], r["disturbance"], float(r["noise_sigma"]),
                                       r["controller"], int(r["seed"]), int(r["variation"])))
    several_noise = len({r["noise_sigma"] for r in rows}) > 1
    order = {c: i for i, c in enumerate(controllers)}
    grouped: dict[tuple[str, str, str], list[tuple[float, float]]] = {}
    for r in rows:
        key = (r["engine"], condition_of(r, several_noise), r["controller"])
        grouped.setdefault(key, []).append((float(r["iae"]), float(r["final_error_m"])))
    groups = []
    for (engine, cond, ctrl), values in sorted(grouped.items(), key=lambda kv: (kv[0][0], kv[0][1],
                                                                                 order.get(kv[0][2], 99))):
        v = np.array(values)
        groups.append(GroupStats(engine, cond, ctrl, len(v), float(np.median(v[:, 0])),
                                 float(np.percentile(v[:, 0], 95)), float(np.median(v[:, 1])),
                                 float(np.percentile(v[:, 1], 95))))
    pair_key = lambda r: (r["engine"], r["seed"], r["path"], r["disturbance"], r["noise_sigma"], r["variation"])  # noqa: E731
    iae = {(pair_key(r), r["controller"]): float(r["iae"]) for r in rows}
    wins = []
    rng = np.random.default_rng(BOOTSTRAP_SEED)
    for engine in sorted({r["engine"] for r in rows}):
        mine = sorted({pair_key(r) for r in rows if r["engine"] == engine and r["controller"] == proposed})
        for baseline in (c for c in controllers if c != proposed):
            scores = [1.0 if iae[(k, proposed)] < iae[(k, baseline)] else
                      0.5 if iae[(k, proposed)] == iae[(k, baseline)] else 0.0
                      for k in mine if (k, baseline) in iae]
            if not scores:
                continue
            s = np.array(scores)
            low, high = bootstrap_ci(s, rng)
            wins.append(WinRate(engine, baseline, len(s), float(s.mean()), low, high))
    return Summary(groups, wins, proposed)
