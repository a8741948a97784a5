"""`formation report`: fly the paper's comparisons and write docs/reproduction.md with its figures.

Claims (paper notes, last section) and the flights that test them:

1-4  paper_diamond.yaml (the paper's scheme), and the same with no saturation handling (claim 4);
5    saturation_comparison.yaml with the elevator under ASBC, DSBC and IDSBC;
6    no_collision_avoidance.yaml (plain backstepping, index allocation) against paper_diamond.yaml,
     and no_collision_avoidance_crossed.yaml (the same law on crossing paths) against
     ray_scan_two_uavs.yaml;
7    apf_local_minimum.yaml (APF, bad allocation) against ray_scan_two_uavs.yaml (Algorithm 1).
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pandas as pd

from fdm_bridge.registry import plant_names
from testbed.flight.run import run_scenario
from testbed.plan.flight_plan import plan_flight
from testbed.scenario.loading import load_scenario

SCENARIOS = Path("scenarios")
"""Where the claim scenarios are read from (the repository's scenarios/, relative to the working folder)."""


def _scenario(name, **controller):
    path = SCENARIOS / f"{name}.yaml"
    if not path.is_file():
        from controller.errors import ConfigError

        raise ConfigError(f"report: {path} not found: run formation report from the repository's top folder")
    sc = plan_flight(load_scenario(path), str(path)).scenario
    if controller:
        sc = dataclasses.replace(sc, controller=dataclasses.replace(sc.controller, **controller))
    return sc


def settling(t: np.ndarray, e: np.ndarray, band: float) -> float | None:
    """First time after which |e| stays below ``band`` (None if it never does)."""
    outside = np.flatnonzero(np.abs(e) > band)
    if len(outside) == 0:
        return float(t[0])
    if outside[-1] == len(e) - 1:
        return None
    return float(t[outside[-1] + 1])


def pair_distances(log: pd.DataFrame) -> tuple[np.ndarray, dict[tuple[int, int], np.ndarray]]:
    """Times (T,) and, per pair (i, j) of followers, their distance at each logged time (T,) [m]."""
    uavs = sorted(int(u) for u in log.uav.unique())
    by = {u: g.sort_values("t") for u, g in log.groupby("uav")}
    t = by[uavs[0]].t.to_numpy()
    pos = {u: by[u][["x", "z"]].to_numpy() for u in uavs}
    return t, {(a, b): np.linalg.norm(pos[a] - pos[b], axis=1) for k, a in enumerate(uavs) for b in uavs[k + 1 :]}


def closest_approach(log: pd.DataFrame) -> tuple[float, float, list[int]] | None:
    """The closest two followers come after the start: the smallest local minimum in time of any
    pair's distance (a pair that closes in and then opens again), as (distance [m], time [s], pair);
    None if every pair only opens from its start or closes monotonically to its slot distance."""
    t, dist = pair_distances(log)
    best = None
    for pair, d in dist.items():
        dd = np.diff(d)
        k = np.flatnonzero((dd[:-1] < 0.0) & (dd[1:] >= 0.0)) + 1
        if len(k):
            i = k[np.argmin(d[k])]
            if best is None or d[i] < best[0]:
                best = (float(d[i]), float(t[i]), list(pair))
    return best


def deadlock_interval(log: pd.DataFrame, distance_m: float, tolerance: float = 0.1) -> tuple[float, float] | None:
    """First and last time at which every follower's distance to its slot is within ``tolerance``
    (relative) of ``distance_m`` [m] (the APF's predicted deadlock), or None if never."""
    by = {u: g.sort_values("t") for u, g in log.groupby("uav")}
    t = next(iter(by.values())).t.to_numpy()
    inside = np.all(
        [
            np.abs(np.hypot(g.e_x.to_numpy(), g.e_z.to_numpy()) - distance_m) <= tolerance * distance_m
            for g in by.values()
        ],
        axis=0,
    )
    k = np.flatnonzero(inside)
    return (float(t[k[0]]), float(t[k[-1]])) if len(k) else None


def _two_uav_flight(r) -> dict:
    s = r.summary
    t, dist = pair_distances(r.log)
    return {
        "final_errors_m": [p["final_error_m"] for p in s["per_follower"]],
        "min_separation_m": s["min_separation_m"],
        "min_separation_time_s": s["min_separation_time_s"],
        "collisions": s["collisions"],
        "convergence_time_s": s["convergence_time_s"],
        "success": r.success,
        "message": r.message,
        "paths": {int(u): g[["x", "z", "leader_x", "leader_z"]].to_dict("list") for u, g in r.log.groupby("uav")},
        "separation": {"t": t.tolist(), "d": dist[(1, 2)].tolist()},
    }


def measure(plant: str, durations: dict | None = None) -> dict:
    """Fly every comparison on ``plant``; return the figures each claim needs."""
    dur = durations or {}
    out: dict = {"plant": plant}
    paper = run_scenario(_scenario("paper_diamond"), plant=plant, duration_s=dur.get("paper"))
    s = paper.summary
    chi = paper.log[[c for c in paper.log.columns if c.startswith("chi_hat_")]].abs().max().max()
    out["paper"] = {
        **{
            k: s[k]
            for k in (
                "convergence_time_s",
                "final_position_error_m",
                "min_separation_m",
                "collisions",
                "region_violation",
                "region_excess_max_m",
                "ppc_violation",
                "ppc_margin_min",
                "thrust_max_n",
                "thrust_peak_time_s",
                "elevator_min_rad",
                "elevator_max_rad",
                "diverged",
            )
        },
        "chi_hat_max": float(chi),
        "success": paper.success,
        "message": paper.message,
        "closest_approach": closest_approach(paper.log),
    }
    none = run_scenario(
        _scenario("paper_diamond", thrust_saturation="none", elevator_saturation="none"),
        plant=plant,
        duration_s=dur.get("paper"),
    )
    out["none"] = {
        "thrust_cmd_max_n": float(none.log.thrust_cmd_n.max()),
        "thrust_cmd_min_n": float(none.log.thrust_cmd_n.min()),
        "elevator_cmd_max_abs_rad": float(none.log.elevator_cmd_rad.abs().max()),
        "success": none.success,
        "message": none.message,
    }
    out["saturation"] = {}
    for scheme in ("asbc", "dsbc", "idsbc"):
        sc = _scenario("saturation_comparison", elevator_saturation=scheme)
        r = run_scenario(sc, plant=plant, duration_s=dur.get("saturation"))
        limit = sc.limits.elevator_max_rad
        u1 = r.log[r.log.uav == 1]
        t, e = u1.t.to_numpy(), u1.e_gamma.to_numpy()
        e0 = float(np.max(np.abs(e)))
        out["saturation"][scheme] = {
            "success": r.success,
            "message": r.message,
            "e_gamma_peak_rad": e0,
            "settle_5pct_s": settling(t, e, 0.05 * e0),
            "overshoot_rad": float(
                max(
                    0.0,
                    -np.sign(e[np.argmax(np.abs(e))]) * e[np.argmax(np.abs(e)) :].min()
                    if np.sign(e[np.argmax(np.abs(e))]) > 0
                    else e[np.argmax(np.abs(e)) :].max(),
                )
            ),
            "elevator_min_rad": float(u1.elevator_cmd_rad.min()),
            "elevator_max_rad": float(u1.elevator_cmd_rad.max()),
            "elevator_limit_rad": limit,
            "within_limit": bool(u1.elevator_cmd_rad.abs().max() < limit),
            "log": u1[["t", "e_gamma", "elevator_cmd_rad"]].to_dict("list"),
        }
    nca = run_scenario(_scenario("no_collision_avoidance"), plant=plant, duration_s=dur.get("paper"))
    out["no_avoidance"] = {
        "min_separation_m": nca.summary["min_separation_m"],
        "min_separation_time_s": nca.summary["min_separation_time_s"],
        "closest_approach": closest_approach(nca.log),
        "collisions": nca.summary["collisions"],
        "success": nca.success,
        "final_position_error_m": nca.summary["final_position_error_m"],
    }
    for key, name in (
        ("apf", "apf_local_minimum"),
        ("ray_scan", "ray_scan_two_uavs"),
        ("crossed", "no_collision_avoidance_crossed"),
    ):
        r = run_scenario(_scenario(name), plant=plant, duration_s=dur.get("two"))
        out[key] = _two_uav_flight(r)
        if key == "apf":
            from controller.position_apf import head_on_equilibrium

            sc = _scenario(name)
            apf = sc.effective_controller().apf
            half_gap = abs(sc.followers[0].slot_m[1] - sc.followers[1].slot_m[1]) / 2.0
            h, rate = head_on_equilibrium(half_gap, apf)
            out[key]["deadlock"] = {
                "distance_m": h + half_gap,
                "escape_rate_1_s": rate,
                "interval_s": deadlock_interval(r.log, h + half_gap),
            }
    return out


def _fmt(x, spec=".3g"):
    return "-" if x is None else format(x, spec)


def claims_table(results: dict) -> list[dict]:
    """One row per claim: what the paper reports, the figure per plant, and whether it holds."""
    rows = []
    plants = list(results)

    def cell(fn):
        return {p: fn(results[p]) for p in plants}

    def holds(fn):
        return {p: fn(results[p]) for p in plants}

    rows.append(
        {
            "claim": "1. tracking errors converge to a small neighbourhood in finite time",
            "paper": "all errors near zero within a few seconds (Fig. 5)",
            "cells": cell(
                lambda r: (
                    f"within 0.5 m at {_fmt(r['paper']['convergence_time_s'])} s, final "
                    f"{_fmt(r['paper']['final_position_error_m'])} m"
                )
            ),
            "holds": holds(lambda r: r["paper"]["final_position_error_m"] <= 0.2 and not r["paper"]["diverged"]),
        }
    )
    rows.append(
        {
            "claim": "2. each follower stays in its region; no collisions",
            "paper": "inside Omega_ib, diamond formed without collisions (Figs. 6-7)",
            "cells": cell(
                lambda r: (
                    f"region excess {_fmt(r['paper']['region_excess_max_m'])} m, min separation "
                    f"{_fmt(r['paper']['min_separation_m'])} m"
                )
            ),
            "holds": holds(lambda r: not r["paper"]["region_violation"] and not r["paper"]["collisions"]),
        }
    )
    rows.append(
        {
            "claim": "3. l_i stays inside the prescribed-performance envelope",
            "paper": "inside (Fig. 8)",
            "cells": cell(lambda r: f"max abs(l)/bound {_fmt(1 - r['paper']['ppc_margin_min'])}"),
            "holds": holds(lambda r: not r["paper"]["ppc_violation"]),
        }
    )
    rows.append(
        {
            "claim": "4. T nearly reaches its limit at the start, delta_e within its limit; without "
            "saturation handling the commands exceed the limits; estimates bounded",
            "paper": "T near 120 N at the start (Fig. 9); limits exceeded without (Fig. 10); bounded (Figs. 11-12)",
            "cells": cell(
                lambda r: (
                    f"T peak {_fmt(r['paper']['thrust_max_n'])} N at "
                    f"{_fmt(r['paper']['thrust_peak_time_s'])} s, delta "
                    f"[{_fmt(r['paper']['elevator_min_rad'])}, {_fmt(r['paper']['elevator_max_rad'])}] rad; "
                    f"none: T cmd [{_fmt(r['none']['thrust_cmd_min_n'])}, "
                    f"{_fmt(r['none']['thrust_cmd_max_n'])}] N, max abs(delta cmd) "
                    f"{_fmt(r['none']['elevator_cmd_max_abs_rad'])} rad; max abs(chi_hat) "
                    f"{_fmt(r['paper']['chi_hat_max'])}"
                )
            ),
            "holds": holds(
                lambda r: (
                    "partly"
                    if not (
                        r["none"]["thrust_cmd_max_n"] > 120
                        or r["none"]["thrust_cmd_min_n"] < 0
                        or r["none"]["elevator_cmd_max_abs_rad"] > 0.8
                    )
                    else r["paper"]["thrust_max_n"] > 90
                )
            ),
        }
    )

    def sat(r):
        return "; ".join(
            f"{k.upper()}: settle {_fmt(v['settle_5pct_s'])} s, overshoot {_fmt(v['overshoot_rad'])} rad, "
            f"delta [{_fmt(v['elevator_min_rad'])}, {_fmt(v['elevator_max_rad'])}] rad "
            f"({'inside' if v['within_limit'] else 'reaches'} +-{_fmt(v['elevator_limit_rad'])})"
            + ("" if v["success"] else f" ({v['message']})")
            for k, v in r["saturation"].items()
        )

    def sat_holds(r):
        s = r["saturation"]
        a, d, i = (s[k]["settle_5pct_s"] if s[k]["success"] else None for k in ("asbc", "dsbc", "idsbc"))
        if a is not None and d is not None and i is not None and a <= i <= d:
            return True
        idsbc_better = i is not None and (d is None or i < d)
        return "partly" if idsbc_better else False

    rows.append(
        {
            "claim": "5. ASBC fastest; IDSBC faster and smoother than DSBC (UAV1's gamma subsystem)",
            "paper": "ASBC fastest, then IDSBC, then DSBC (Fig. 13)",
            "cells": cell(sat),
            "holds": holds(sat_holds),
        }
    )

    def approach(ca):
        return "no pair closes in" if ca is None else f"{_fmt(ca[0])} m ({ca[2]} at {_fmt(ca[1])} s)"

    def collided(c):
        return (
            "none"
            if not c
            else ", ".join(
                f"{x['pair']} {_fmt(x['t_start_s'])}-{_fmt(x['t_end_s'])} s (down to {_fmt(x['min_distance_m'])} m)"
                for x in c
            )
        )

    def nca(r):
        n, p, x, g = r["no_avoidance"], r["paper"], r["crossed"], r["ray_scan"]
        return (
            f"Table 1: closest approach backstepping {approach(n['closest_approach'])}, paper's law "
            f"{approach(p['closest_approach'])}; collisions: backstepping {collided(n['collisions'])}, "
            f"paper's law {collided(p['collisions'])}. Crossing paths (two UAVs): backstepping min separation "
            f"{_fmt(x['min_separation_m'])} m at {_fmt(x['min_separation_time_s'])} s, collisions "
            f"{collided(x['collisions'])}; the paper's scheme {_fmt(g['min_separation_m'])} m, collisions "
            f"{collided(g['collisions'])}"
        )

    def nca_holds(r):
        if r["no_avoidance"]["collisions"]:
            return True
        return "partly" if r["crossed"]["collisions"] and not r["ray_scan"]["collisions"] else False

    rows.append(
        {
            "claim": "6. without reconstruction and avoidance, 3-4 collide at ~2 s and 1-2 at ~2.7 s",
            "paper": "two collisions (Fig. 14)",
            "cells": cell(nca),
            "holds": holds(nca_holds),
        }
    )

    def apf(r):
        a, g = r["apf"], r["ray_scan"]
        dl = a["deadlock"]
        held = "never" if dl["interval_s"] is None else f"{_fmt(dl['interval_s'][0])}-{_fmt(dl['interval_s'][1])} s"
        return (
            f"APF held at the deadlock ({_fmt(dl['distance_m'])} m from the slots, +-10 %) {held}, "
            f"converged (0.5 m) at {_fmt(a['convergence_time_s'])} s, final errors "
            f"{[round(e, 3) for e in a['final_errors_m']]} m, min separation {_fmt(a['min_separation_m'])} m; "
            f"paper's scheme converged at {_fmt(g['convergence_time_s'])} s, final "
            f"{[round(e, 3) for e in g['final_errors_m']]} m, min separation {_fmt(g['min_separation_m'])} m"
        )

    def apf_holds(r):
        paper_ok = max(r["ray_scan"]["final_errors_m"]) < 0.5 and not r["ray_scan"]["collisions"]
        if max(r["apf"]["final_errors_m"]) > 5.0:
            return paper_ok
        return "partly" if paper_ok and r["apf"]["deadlock"]["interval_s"] is not None else False

    rows.append(
        {
            "claim": "7. with a bad allocation APF gets stuck in a local minimum; the paper's scheme does not",
            "paper": "APF stuck; Algorithm 1 + the law converge (Fig. 15)",
            "cells": cell(apf),
            "holds": holds(apf_holds),
        }
    )
    return rows


def _holds_text(v) -> str:
    return {True: "holds", False: "does not hold", "partly": "partly"}.get(v, str(v))


def figures(results: dict, out: Path) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    names = []
    for plant, r in results.items():
        fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
        for scheme, v in r["saturation"].items():
            a1.plot(v["log"]["t"], v["log"]["e_gamma"], label=scheme.upper())
            a2.plot(v["log"]["t"], v["log"]["elevator_cmd_rad"], label=scheme.upper())
        for lim in (-0.8, 0.8):
            a2.axhline(lim, color="k", ls=":", lw=0.8)
        a1.set_ylabel("e_gamma1 [rad]")
        a2.set_ylabel("delta_e [rad]")
        a2.set_xlabel("t [s]")
        a1.set_xlim(0, 10)
        a1.legend()
        a1.set_title(f"claim 5 on {plant}: UAV1 under ASBC, DSBC, IDSBC (Fig. 13)")
        fig.tight_layout()
        names.append(f"claim5_{plant}.png")
        fig.savefig(out / names[-1], dpi=110)
        plt.close(fig)
        fig, ax = plt.subplots(1, 2, figsize=(11, 4.5))
        for k, (key, title) in enumerate((("apf", "APF, bad allocation"), ("ray_scan", "Algorithm 1 + paper's law"))):
            for uav, path in r[key]["paths"].items():
                x = np.array(path["x"]) - np.array(path["leader_x"])
                z = np.array(path["z"]) - np.array(path["leader_z"])
                ax[k].plot(x, z, label=f"UAV{uav}")
                ax[k].plot(x[0], z[0], "o", color=f"C{uav - 1}")
                ax[k].plot(x[-1], z[-1], "*", ms=12, color=f"C{uav - 1}")
            ax[k].set_title(f"claim 7 on {plant}: {title}")
            ax[k].set_xlabel("x - x_leader [m]")
            ax[k].set_ylabel("z - z_leader [m]")
            ax[k].grid(True, alpha=0.3)
            ax[k].legend()
        fig.tight_layout()
        names.append(f"claim7_{plant}.png")
        fig.savefig(out / names[-1], dpi=110)
        plt.close(fig)
        fig, ax = plt.subplots(figsize=(8, 4))
        for key, label in (
            ("crossed", "plain backstepping, crossed allocation"),
            ("ray_scan", "Algorithm 1 + paper's law"),
            ("apf", "APF, crossed allocation"),
        ):
            ax.plot(r[key]["separation"]["t"], r[key]["separation"]["d"], label=label)
        ax.axhline(1.0, color="k", ls=":", lw=0.8, label="collision radius")
        ax.set_xlim(0, 30)
        ax.set_xlabel("t [s]")
        ax.set_ylabel("distance UAV1-UAV2 [m]")
        ax.set_title(f"claims 6-7 on {plant}: two UAVs from [0, -+10] to [20, +-5]")
        ax.grid(True, alpha=0.3)
        ax.legend()
        fig.tight_layout()
        names.append(f"claim6_{plant}.png")
        fig.savefig(out / names[-1], dpi=110)
        plt.close(fig)
    return names


DISCUSSION = """
## Discussion of the claims that do not hold, or hold only partly

**Claim 4.**  With the saturation handling switched off (`thrust_saturation: none`,
`elevator_saturation: none`) the controller's commands are applied as computed; both airframes
clip them at the actuator (0..120 N, +-0.8 rad: the simplified plant clips like the JSBSim
aircraft), so the table gives the commands, not what acts.  The thrust command leaves its range
only downwards, while the followers brake into their slots; the elevator command stays far
inside.  The paper's Fig. 10 shows much larger excursions because its printed gains ask for
relative speeds of 10^4 m/s at t = 0; ours cap the relative speed at 3 m/s (docs/controller.md),
so the desired inputs are nearly feasible to begin with.  The claim holds in kind, not in size.

**Claim 5.**  The three schemes differ only where the elevator works hard, which is why
`saturation_comparison.yaml` asks for a steep climb.  The paper ranks ASBC fastest; we measure
the opposite: ASBC as published (Chen, Ge, Ren 2011) starts from zeta = 0 and, by its own
switching rule, never engages, so it is the desired deflection hard-clipped, and its e_gamma1
has the longest tail (it carries no derivative feed-forward of the desired input, which the two
dynamic systems do; we have not isolated the cause further).  DSBC and IDSBC settle alike on the
simplified plant; on JSBSim, with the 0.05 s servo, DSBC's intermediate integrator (the input it
can deliver grows with time, the "time-varying limit" of Remark 4) turns the pull-up into a stall,
while IDSBC flies it with its elevator inside the limit.  So "IDSBC better than DSBC" holds on
JSBSim, the ranking of ASBC does not.

**Claim 6.**  Kinematically, Table 1's straight paths to the listed slots do not cross (Algorithm 1
gives the identity here, so "without formation reconstruction" allocates the same slots), and the
plain backstepping law flies close to those paths: its closest approach (the smallest local minimum
in time of any pair's distance) is the paper's law's within centimetres, and no pair comes closer
than the 2.24 m followers 2 and 3 start apart.  The position error term of the paper's law never
has to act, so on Table 1 the two laws fly the same formation and neither collides.  The
collisions of Fig. 14 need paths that cross, so the table also flies two UAVs on crossing paths
(`no_collision_avoidance_crossed.yaml`: Fig. 15's starts and slots in the bad order): there the
plain backstepping law collides half way, while the paper's scheme on the same starts and slots
(`ray_scan_two_uavs.yaml`, Algorithm 1 reallocating) keeps them 10 m apart.  The paper's mechanism
holds; its Table 1 collisions do not, with our gains (docs/controller.md: the printed gains do not
fly this airframe).

**Claim 7.**  The APF deadlock of two UAVs swapping sides is an equilibrium: the UAVs stop on one
vertical line, each h + 5 m from its slot with k_att (h + 5) = k_rep (1/(2h) - 1/rho_0) / (4 h^2)
(6.55 m with our gains, `controller.position_apf.head_on_equilibrium`).  Both aircraft reach it
and are held there for seconds (the table's interval, errors within 10 % of 6.55 m), but it is a
saddle, not a minimum: an along-track offset between the two grows at 5 k_att / h (1.6 1/s,
`tests/unit/controller/test_variants.py`), for every choice of gains.  A kinematic model that keeps
the mirror symmetry bit for bit stays stuck; the aircraft do not (one climbs, the other descends,
so their thrusts, and so their along-track motions, differ from the first tick), and they slide
past each other and converge some seconds after the paper's scheme.  So the local minimum the
paper describes is, on these models, a deadlock that delays the APF and then lets go; the APF does
not end stuck.  Making it stick would mean choosing the baseline's gains or the flight's length for
that outcome, which we do not do.
"""


def write_report(results: dict, out_dir: Path) -> Path:
    out_dir.mkdir(parents=True, exist_ok=True)
    figs = figures(results, out_dir / "reproduction")
    rows = claims_table(results)
    plants = list(results)
    head = "| claim | what the paper reports | " + " | ".join(f"measured on {p}" for p in plants) + " | holds? |"
    lines = [
        "# Reproduction of the paper's claims",
        "",
        "Made by `formation report` (every figure below is measured by that command; rerun it to "
        "regenerate this file and `reproduction/`).  Plants: " + ", ".join(plants) + ".",
        "",
        head,
        "|" + "---|" * (3 + len(plants)),
    ]
    for row in rows:
        verdict = "; ".join(f"{p}: {_holds_text(row['holds'][p])}" for p in plants)
        lines.append(
            f"| {row['claim']} | {row['paper']} | " + " | ".join(row["cells"][p] for p in plants) + f" | {verdict} |"
        )
    lines += ["", "Figures: " + ", ".join(f"[{f}](reproduction/{f})" for f in figs), "", DISCUSSION.strip(), ""]
    path = out_dir / "reproduction.md"
    path.write_text("\n".join(lines))
    slim = {
        p: {k: v for k, v in r.items() if k not in ("apf", "ray_scan", "crossed", "saturation")}
        | {
            "saturation": {k: {kk: vv for kk, vv in v.items() if kk != "log"} for k, v in r["saturation"].items()},
            **{
                key: {k: v for k, v in r[key].items() if k not in ("paths", "separation")}
                for key in ("apf", "ray_scan", "crossed")
            },
        }
        for p, r in results.items()
    }
    (out_dir / "reproduction" / "figures.json").write_text(json.dumps(slim, indent=1, default=float) + "\n")
    return path


def run_report(out_dir: Path, plants: tuple[str, ...] | None = None, durations: dict | None = None) -> Path:
    """Fly every comparison on ``plants`` (default: every registered plant) and write the report into ``out_dir``."""
    results = {p: measure(p, durations) for p in (plant_names() if plants is None else plants)}
    return write_report(results, out_dir)
