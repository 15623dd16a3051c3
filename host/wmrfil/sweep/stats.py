"""The sweep's summary: per engine, condition and controller the median and 95th percentile of the
IAE and of the final error; each proposed controller's win rate against each baseline over paired
runs (same engine, robot, seed, path, disturbance, noise and robot variation) with a bootstrap
confidence interval; and, per (engine, robot, disturbance[, noise]) over all its paths, whether
the proposed controller's median IAE is at most every baseline's ("conditions won", with a
bootstrap interval of the share won). Computed from the results rows alone, sorted by key, so a
resumed sweep and an uninterrupted one print the same summary."""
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
    proposed: str
    baseline: str
    pairs: int
    rate: float  # ties count half
    low: float
    high: float


@dataclass(frozen=True)
class ConditionMedians:
    """One (engine, robot, disturbance[, noise]) condition over all its paths and variations."""

    engine: str
    condition: str
    runs: int  # per controller
    medians: dict[str, float]  # controller -> median IAE
    won: dict[str, bool]  # proposed controller -> median at most every baseline's


@dataclass(frozen=True)
class ConditionsWon:
    engine: str
    proposed: str
    won: int
    conditions: int
    low: float  # bootstrap interval of the share won (runs resampled within each condition)
    high: float
    lost: tuple[str, ...]  # "condition (to BASELINE)"


@dataclass(frozen=True)
class Summary:
    groups: list[GroupStats]
    wins: list[WinRate]
    proposed: tuple[str, ...]
    conditions: list[ConditionMedians]
    conditions_won: list[ConditionsWon]

    def as_dict(self) -> dict[str, object]:
        return {"proposed": list(self.proposed), "groups": [g.__dict__ for g in self.groups],
                "win_rates": [w.__dict__ for w in self.wins],
                "conditions": [c.__dict__ for c in self.conditions],
                "conditions_won": [{**c.__dict__, "lost": list(c.lost)} for c in self.conditions_won]}

    def text(self) -> str:
        out = ["| engine | condition | controller | runs | IAE median | IAE p95 | final error median [m] | "
               "final error p95 [m] |", "| --- | --- | --- | --- | --- | --- | --- | --- |"]
        out += [f"| {g.engine} | {g.condition} | {g.controller} | {g.runs} | {g.iae_median:.2f} | {g.iae_p95:.2f} | "
                f"{g.final_median:.3f} | {g.final_p95:.3f} |" for g in self.groups]
        if self.wins:
            out += ["", f"| engine | controller | vs | pairs | win rate (IAE lower) | "
                        f"{100 * CONFIDENCE:.0f} % bootstrap CI |", "| --- | --- | --- | --- | --- | --- |"]
            out += [f"| {w.engine} | {w.proposed} | {w.baseline} | {w.pairs} | {100 * w.rate:.1f} % | "
                    f"{100 * w.low:.1f}-{100 * w.high:.1f} % |" for w in self.wins]
        if self.conditions_won:
            names = list(self.conditions[0].medians)
            out += ["", "Median IAE per (robot, disturbance) condition over all its paths (**bold**: the lowest):",
                    "", "| engine | condition | runs | " + " | ".join(names) + " |",
                    "| --- " * (3 + len(names)) + "|"]
            for c in self.conditions:
                best = min(c.medians.values())
                out.append(f"| {c.engine} | {c.condition} | {c.runs} | " + " | ".join(
                    f"**{m:.2f}**" if m == best else f"{m:.2f}" for m in c.medians.values()) + " |")
            out += ["", "| engine | controller | conditions won (median IAE <= every baseline's) | "
                        f"{100 * CONFIDENCE:.0f} % bootstrap CI | lost |", "| --- | --- | --- | --- | --- |"]
            out += [f"| {c.engine} | {c.proposed} | {c.won} of {c.conditions} ({100 * c.won / c.conditions:.0f} %) | "
                    f"{100 * c.low:.0f}-{100 * c.high:.0f} % | {', '.join(c.lost) or 'none'} |"
                    for c in self.conditions_won]
        return "\n".join(out)


def condition_of(row: dict[str, str], several_noise_levels: bool, several_robots: bool = False,
                 with_path: bool = True) -> str:
    cond = ", ".join([*([row["robot"]] if several_robots or not with_path else []),
                      *([row["path"]] if with_path else []), row["disturbance"]])
    return cond + (f", noise {float(row['noise_sigma']):g} m" if several_noise_levels else "")


def bootstrap_ci(wins: np.ndarray, rng: np.random.Generator) -> tuple[float, float]:
    """Percentile interval of the mean of `wins` (1, 0.5 or 0 per pair) over resampled pairs."""
    idx = rng.integers(0, len(wins), (BOOTSTRAP_SAMPLES, len(wins)))
    means = wins[idx].mean(axis=1)
    tail = (1 - CONFIDENCE) / 2
    return float(np.quantile(means, tail)), float(np.quantile(means, 1 - tail))


def conditions_won(rows: list[dict[str, str]], proposed: tuple[str, ...], controllers: tuple[str, ...],
                   several_noise: bool, rng: np.random.Generator) -> tuple[list[ConditionMedians], list[ConditionsWon]]:
    """Per (engine, robot, disturbance[, noise]) the median IAE of each controller over every path and
    variation; a proposed controller wins a condition when its median is at most every baseline's.
    The interval of the share won resamples the paired runs within each condition."""
    baselines = [c for c in controllers if c not in proposed]
    table: dict[tuple[str, str], dict[tuple[str, ...], dict[str, float]]] = {}
    for r in rows:
        runs = table.setdefault((r["engine"], condition_of(r, several_noise, with_path=False)), {})
        runs.setdefault((r["seed"], r["path"], r["variation"]), {})[r["controller"]] = float(r["iae"])
    medians, won_all = [], []
    matrices: dict[tuple[str, str], np.ndarray] = {}
    for (engine, cond), runs in sorted(table.items()):
        complete = [v for _, v in sorted(runs.items()) if all(c in v for c in controllers)]
        if not complete or not baselines:
            continue
        m = np.array([[v[c] for c in controllers] for v in complete])
        matrices[(engine, cond)] = m
        med = dict(zip(controllers, (float(x) for x in np.median(m, axis=0))))
        medians.append(ConditionMedians(engine, cond, len(m), med, {
            p: med[p] <= min(med[b] for b in baselines) for p in proposed}))
    col = {c: i for i, c in enumerate(controllers)}
    base_cols = [col[b] for b in baselines]
    for engine in sorted({c.engine for c in medians}):
        mats = [mat for (e, _), mat in matrices.items() if e == engine]
        conds = [c for c in medians if c.engine == engine]
        for p in proposed:
            def share(ms: list[np.ndarray]) -> float:
                return float(np.mean([np.median(x[:, col[p]]) <= np.median(x[:, base_cols], axis=0).min()
                                      for x in ms]))
            draws = [share([x[rng.integers(0, len(x), len(x))] for x in mats]) for _ in range(BOOTSTRAP_SAMPLES)]
            tail = (1 - CONFIDENCE) / 2
            lost = tuple(f"{c.condition} (to {min(baselines, key=lambda b: c.medians[b])})"
                         for c in conds if not c.won[p])
            won_all.append(ConditionsWon(engine, p, sum(c.won[p] for c in conds), len(conds),
                                         float(np.quantile(draws, tail)), float(np.quantile(draws, 1 - tail)), lost))
    return medians, won_all


def summarise(rows: list[dict[str, str]], proposed: tuple[str, ...] | str, controllers: tuple[str, ...]) -> Summary:
    proposed = (proposed,) if isinstance(proposed, str) else tuple(proposed)
    rows = sorted(rows, key=lambda r: (r["engine"], r["robot"], r["path"], r["disturbance"], float(r["noise_sigma"]),
                                       r["controller"], int(r["seed"]), int(r["variation"])))
    several_noise = len({r["noise_sigma"] for r in rows}) > 1
    several_robots = len({r["robot"] for r in rows}) > 1
    order = {c: i for i, c in enumerate(controllers)}
    grouped: dict[tuple[str, str, str], list[tuple[float, float]]] = {}
    for r in rows:
        key = (r["engine"], condition_of(r, several_noise, several_robots), r["controller"])
        grouped.setdefault(key, []).append((float(r["iae"]), float(r["final_error_m"])))
    groups = []
    for (engine, cond, ctrl), values in sorted(grouped.items(), key=lambda kv: (kv[0][0], kv[0][1],
                                                                                 order.get(kv[0][2], 99))):
        v = np.array(values)
        groups.append(GroupStats(engine, cond, ctrl, len(v), float(np.median(v[:, 0])),
                                 float(np.percentile(v[:, 0], 95)), float(np.median(v[:, 1])),
                                 float(np.percentile(v[:, 1], 95))))
    pair_key = lambda r: (r["engine"], r["robot"], r["seed"], r["path"], r["disturbance"], r["noise_sigma"], r["variation"])  # noqa: E731
    iae = {(pair_key(r), r["controller"]): float(r["iae"]) for r in rows}
    wins = []
    rng = np.random.default_rng(BOOTSTRAP_SEED)
    for engine in sorted({r["engine"] for r in rows}):
        for mine_name in proposed:
            mine = sorted({pair_key(r) for r in rows if r["engine"] == engine and r["controller"] == mine_name})
            for baseline in (c for c in controllers if c != mine_name and (c not in proposed or len(proposed) > 1)):
                if baseline in proposed and proposed.index(baseline) < proposed.index(mine_name):
                    continue  # each pair of proposed controllers once
                scores = [1.0 if iae[(k, mine_name)] < iae[(k, baseline)] else
                          0.5 if iae[(k, mine_name)] == iae[(k, baseline)] else 0.0
                          for k in mine if (k, baseline) in iae]
                if not scores:
                    continue
                s = np.array(scores)
                low, high = bootstrap_ci(s, rng)
                wins.append(WinRate(engine, mine_name, baseline, len(s), float(s.mean()), low, high))
    medians, won = conditions_won(rows, proposed, controllers, several_noise, rng) if len(proposed) > 1 or \
        several_robots else ([], [])
    return Summary(groups, wins, proposed, medians, won)
