"""kazakami's step against a plain SciPy cKDTree + numpy reference of the same step
(`benchmarks/reference_step.py`), in one process, on the same state.

1. Build fig9a's domain scaled to about `--particles` air (upwind setting, `settle = "none"`;
   the sizing of `benchmarks/scaling.py`, with fig9a's emission rate per particle), and step
   it until `--flames` flames exist (numba threads: `--threads`, default 2).
2. **Agreement** on that state: kazakami's radii + bin + pair pass + particle terms against
   the reference's forces, as max relative errors of the accelerations (also `tdot`, density):
   relative to each row's sum of |terms| (the meaningful one: a net force can cancel to ~0)
   and to the largest value. Then **one full step** of each from the same state (emission
   paused for it, kazakami's `dt` given to the reference, which computes its own too):
   the positions of the particles that both still have, by id. The boundary rules, which
   only kazakami runs, move a few near the faces; everything else must agree.
3. **Speed**: kazakami's `Simulation.step()` (median of `--steps`, after the warm-up steps) and
   the reference step (median of `--ref-steps`), alternating so that a change in the machine's
   load hits both; particle-steps/s = live particles / step time, and the ratio. Also the
   force stages alone (kazakami: radii + bin + pair pass + particle terms; reference: radii +
   trees + pair terms + particle terms), since the reference step skips emission and the
   boundary rules (so the full-step ratio understates kazakami's advantage a little).
   The reference is the two-tree one (small / large radii, see reference_step.py); one step
   of the plainest version, one tree queried at the largest interaction distance `2 r_max`,
   is timed too and reported beside it (`--no-one-tree` skips it).

    python benchmarks/reference_compare.py                  # ~200k air, 5 + 3 steps
    python benchmarks/reference_compare.py --particles 50000 --json cmp.json
    python benchmarks/reference_compare.py --threads 1      # single-threaded kazakami
"""

from __future__ import annotations

import argparse
import sys
import time

import harness
import numpy as np
import reference_step as rs
import scaling
from harness import median

TARGET_RATIO = 8.0


def build(args):
    """The simulation, stepped until `--flames` flames exist (and the warm-up done)."""
    from kazakami.scene import load_scene
    from kazakami.simulation import Simulation

    sized = scaling.fig9a_sized(args.particles)
    emission = scaling.emission_overrides("fig9a", sized["overrides"], sized["particles"])
    overrides = ['air.settle="none"', *sized["overrides"], *emission, *args.set]
    flames = args.flames if args.flames is not None else max(
        1, round(scaling.FLAME_SHARE * sized["particles"]))
    t0 = time.perf_counter()
    sim = Simulation(load_scene("fig9a", overrides=overrides))
    build_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    pre = 0
    while (sim.counts()["n_flame"] < flames or pre < args.warmup) and pre < args.max_preroll:
        sim.step()
        pre += 1
    return sim, {"overrides": overrides, "flames_target": flames, "build_s": build_s,
                 "preroll_steps": pre, "preroll_s": time.perf_counter() - t0}


def kazakami_forces(sim):
    """Stages 2-5 of kazakami's step on the current state (no time advance): acc, tdot."""
    sim._update_radii()
    sim._bin_and_pair_pass()
    return sim._particle_terms()


def check_forces(sim, params) -> dict:
    p = sim.particles
    acc, tdot = kazakami_forces(sim)
    n = p.n
    ref = rs.reference_forces(p.position, p.velocity, p.temperature, p.radius, p.mass, p.kind,
                              sim.box, sim.open_face, params, pending=p.pending, scales=True)
    err = rs.agreement(ref, acc, tdot, sim.pair.density[:n])
    err["stiffness_rel_global"] = float(np.abs(sim.pair.stiffness[:n] - ref["stiffness"]).max()
                                        / np.abs(ref["stiffness"]).max())
    err["u_avg_rel_global"] = float(np.abs(sim.pair.u_avg[:n] - ref["u_avg"]).max()
                                    / max(np.abs(ref["u_avg"]).max(), 1e-300))
    # the four step limits from each side's own forces
    from kazakami.timestep import step_limits

    dt_k, lim_k = step_limits(p, acc, sim.pair.stiffness[:n], sim.r_air, sim.scene.time).binding()
    dt_r, lim_r = rs.step_limits(p.velocity, ref["acc"], p.mass, ref["stiffness"], p.kind,
                                 p.pending, params)
    err["dt_kazakami"], err["dt_limit_kazakami"] = dt_k, lim_k
    err["dt_reference"], err["dt_limit_reference"] = dt_r, lim_r
    err["dt_rel"] = abs(dt_k - dt_r) / dt_k
    err["particles"] = int(n)
    err["pairs"] = ref["n_pairs"]
    err["candidates"] = ref["n_candidates"]
    return err


def check_step(sim, params) -> dict:
    """One step of each from the same state; positions compared by id."""
    sources, sim.sources = sim.sources, []  # no emission in this step: same particles
    try:
        ref = rs.ReferenceStep.from_particles(sim.particles, params, sim.box, sim.open_face)
        rec = sim.step()
    finally:
        sim.sources = sources
    r = ref.step(dt=rec.dt)
    p = sim.particles
    common, ia, ib = np.intersect1d(p.id, ref.s["id"], assume_unique=True, return_indices=True)
    dx = np.abs(p.position[ia] - ref.s["position"][ib]).max(axis=1)
    tol = 1e-9 * sim.r_air
    bad = dx > tol
    return {"dt_kazakami": rec.dt, "dt_limit_kazakami": rec.dt_limit,
            "dt_reference_own": r["dt_own"], "dt_limit_reference": r["dt_limit"],
            "common_particles": len(common), "removed_or_added": int(p.n + ref.n
                                                                          - 2 * len(common)),
            "position_tolerance": tol, "positions_differing": int(bad.sum()),
            "max_position_difference_agreeing": float(dx[~bad].max(initial=0.0)),
            "max_position_difference": float(dx.max(initial=0.0))}


def measure(sim, args, params) -> dict:
    """Alternate kazakami steps and reference steps (each on its own copy of the state)."""
    ref = rs.ReferenceStep.from_particles(sim.particles, params, sim.box, sim.open_face)
    one = (rs.ReferenceStep.from_particles(sim.particles, params, sim.box, sim.open_face,
                                           r_cut=None) if args.one_tree else None)
    kz, rf, r1, kf = [], [], [], []
    for k in range(max(args.steps, args.ref_steps)):
        if k < args.steps:
            with harness.stopwatch() as s:
                rec = sim.step()
            kz.append({"n": int(sim.particles.n), "dt": rec.dt,
                       "n_flame": rec.counts["n_flame"], **_timing(s)})
        if k < args.ref_steps:
            with harness.stopwatch() as s:
                r = ref.step()
            rf.append({"n": ref.n, "dt": r["dt"], "stages_s": r["stages_s"],
                       "pairs": r["n_pairs"], "candidates": r["n_candidates"], **_timing(s)})
        if one is not None and k < 1:
            t0 = time.perf_counter()
            r = one.step()
            r1.append({"wall_s": time.perf_counter() - t0, "n": one.n,
                       "candidates": r["n_candidates"], "stages_s": r["stages_s"]})
    # kazakami's force stages alone, same count as its steps (no time advance)
    for _ in range(args.steps):
        t0 = time.perf_counter()
        kazakami_forces(sim)
        kf.append(time.perf_counter() - t0)
    return {"kazakami": kz, "reference": rf, "reference_one_tree": r1,
            "kazakami_force_stages_s": kf}


def _timing(s: harness.Sample) -> dict:
    return {"wall_s": s.wall_s, "cpu_s": s.cpu_s, "other_cores": s.other_cores}


def summarise(m: dict) -> dict:
    kz, rf = m["kazakami"], m["reference"]
    force_keys = ("radii", "trees_and_pairs", "pair_terms", "particle_terms")
    out = {
        "kazakami_s_per_step": median([s["wall_s"] for s in kz]),
        "kazakami_particle_steps_per_s": median([s["n"] / s["wall_s"] for s in kz]),
        "kazakami_particles": median([s["n"] for s in kz]),
        "kazakami_flames": [min(s["n_flame"] for s in kz), max(s["n_flame"] for s in kz)],
        "kazakami_other_cores": median([s["other_cores"] for s in kz]),
        "kazakami_cpu_per_wall": median([s["cpu_s"] / s["wall_s"] for s in kz]),
        "reference_s_per_step": median([s["wall_s"] for s in rf]),
        "reference_particle_steps_per_s": median([s["n"] / s["wall_s"] for s in rf]),
        "reference_particles": median([s["n"] for s in rf]),
        "reference_other_cores": median([s["other_cores"] for s in rf]),
        "reference_cpu_per_wall": median([s["cpu_s"] / s["wall_s"] for s in rf]),
        "reference_stages_s": {k: median([s["stages_s"][k] for s in rf])
                               for k in rf[0]["stages_s"]},
        "reference_pairs_per_step": median([s["pairs"] for s in rf]),
        "reference_candidates_per_step": median([s["candidates"] for s in rf]),
        "kazakami_force_stages_s": median(m["kazakami_force_stages_s"]),
        "reference_force_stages_s": median([sum(s["stages_s"][k] for k in force_keys)
                                            for s in rf]),
    }
    out["ratio"] = out["kazakami_particle_steps_per_s"] / out["reference_particle_steps_per_s"]
    out["force_stages_ratio"] = out["reference_force_stages_s"] / out["kazakami_force_stages_s"]
    if m["reference_one_tree"]:
        s = m["reference_one_tree"][0]
        out["reference_one_tree_s_per_step"] = s["wall_s"]
        out["reference_one_tree_particle_steps_per_s"] = s["n"] / s["wall_s"]
        out["reference_one_tree_candidates"] = s["candidates"]
        out["ratio_one_tree"] = (out["kazakami_particle_steps_per_s"]
                                 / out["reference_one_tree_particle_steps_per_s"])
    return out


def print_report(rep: dict) -> None:
    s, a, c = rep["summary"], rep["agreement"], rep["step_check"]
    th = rep["threads"]
    print()
    print(f"numba threads {th['numba_threads_used']} ({th['threading_layer']}); scipy "
          f"{rep['scipy']}; code {rep['code']}")
    print(f"scene: fig9a {' '.join(rep['setup']['overrides'][1:])}; "
          f"{rep['setup']['preroll_steps']} steps before measuring")
    print()
    w = 16
    print(f"{'':34}{'kazakami':>{w}}{'reference':>{w}}{'ratio':>{w}}")
    rows = [
        ("particles (median)", f"{s['kazakami_particles']:,.0f}",
         f"{s['reference_particles']:,.0f}", ""),
        ("steps measured", f"{len(rep['raw']['kazakami'])}", f"{len(rep['raw']['reference'])}",
         ""),
        ("median s/step", f"{s['kazakami_s_per_step']:.3f}", f"{s['reference_s_per_step']:.3f}",
         f"{s['reference_s_per_step'] / s['kazakami_s_per_step']:.1f}x"),
        ("particle-steps/s", f"{s['kazakami_particle_steps_per_s'] / 1e6:.2f} M",
         f"{s['reference_particle_steps_per_s'] / 1e6:.3f} M", f"{s['ratio']:.1f}x"),
        ("force stages s/step", f"{s['kazakami_force_stages_s']:.3f}",
         f"{s['reference_force_stages_s']:.3f}", f"{s['force_stages_ratio']:.1f}x"),
        ("CPU s per wall s", f"{s['kazakami_cpu_per_wall']:.2f}",
         f"{s['reference_cpu_per_wall']:.2f}", ""),
        ("other processes [cores]", _f(s["kazakami_other_cores"], "{:.2f}"),
         _f(s["reference_other_cores"], "{:.2f}"), ""),
    ]
    for label, *cells in rows:
        print(f"{label:34}" + "".join(f"{x:>{w}}" for x in cells))
    print(f"flames during kazakami's steps: {s['kazakami_flames'][0]:,}-"
          f"{s['kazakami_flames'][1]:,}")
    print("reference step, median ms per stage: " + ", ".join(
        f"{k} {1e3 * v:.0f}" for k, v in s["reference_stages_s"].items())
        + f"; {s['reference_pairs_per_step']:,.0f} interacting pairs of "
          f"{s['reference_candidates_per_step']:,.0f} candidates")
    if "reference_one_tree_s_per_step" in s:
        print(f"reference with one tree at 2 r_max (one step): "
              f"{s['reference_one_tree_s_per_step']:.3f} s, "
              f"{s['reference_one_tree_particle_steps_per_s'] / 1e6:.3f} M particle-steps/s, "
              f"{s['reference_one_tree_candidates']:,} candidates; kazakami "
              f"{s['ratio_one_tree']:.1f}x that")
    verdict = "met" if s["ratio"] >= TARGET_RATIO else "NOT met"
    print(f"target: kazakami >= {TARGET_RATIO:.0f}x the reference: {verdict} ({s['ratio']:.1f}x)")
    print()
    print(f"agreement of forces on the state ({a['particles']:,} particles, {a['pairs']:,} pairs):")
    print(f"  acceleration: max |da| / row's sum of |terms| {a['acc_rel_scale']:.1e}; "
          f"max |da| / max |a| {a['acc_rel_global']:.1e}; max |da|/|a| {a['acc_rel_own']:.1e} "
          f"(rows with |a| > 1e-6 of their scale: {a['acc_rel_own_rows']:,})")
    print(f"  temperature rate: {a['tdot_rel_scale']:.1e} (row scale), "
          f"{a['tdot_rel_global']:.1e} (global); density: {a['density_rel_scale']:.1e}; "
          f"stiffness {a['stiffness_rel_global']:.1e}; u_avg {a['u_avg_rel_global']:.1e}")
    print(f"  step limits: dt {a['dt_kazakami']:.4e} ({a['dt_limit_kazakami']}) against "
          f"{a['dt_reference']:.4e} ({a['dt_limit_reference']}), relative difference "
          f"{a['dt_rel']:.1e}")
    print(f"one step from the same state with kazakami's dt {c['dt_kazakami']:.3e}: "
          f"{c['common_particles']:,} particles in both, "
          f"{c['positions_differing']:,} positions differ by > {c['position_tolerance']:.1e} "
          f"(the boundary rules' work), the rest by <= "
          f"{c['max_position_difference_agreeing']:.1e}")


def _f(v, fmt):
    return "-" if v is None else fmt.format(v)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--particles", type=int, default=200_000,
                    help="about this many air particles (default 200000)")
    ap.add_argument("--flames", type=int, default=None,
                    help="advance until this many flames exist (default: fig9a's emission "
                         "benchmark share, 3,000 per 964,549 particles)")
    ap.add_argument("--steps", type=int, default=5, help="kazakami steps measured (default 5)")
    ap.add_argument("--ref-steps", type=int, default=3,
                    help="reference steps measured (default 3)")
    ap.add_argument("--warmup", type=int, default=2,
                    help="kazakami steps before measuring, at least (default 2)")
    ap.add_argument("--max-preroll", type=int, default=400)
    ap.add_argument("--threads", type=int, default=2, help="numba threads (default 2)")
    ap.add_argument("--wait-idle", type=float, default=0.0, metavar="SECONDS",
                    help="before measuring, wait up to this long for the rest of the machine "
                         "to go idle (default 0: do not wait)")
    ap.add_argument("--no-one-tree", dest="one_tree", action="store_false",
                    help="skip the one step of the single-tree reference (query_pairs at the "
                         "largest interaction distance 2 r_max)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=TOML",
                    help="extra scene override")
    ap.add_argument("--json", metavar="PATH", help="also write the figures as JSON")
    args = ap.parse_args(argv)

    import numba
    import scipy

    numba.set_num_threads(args.threads)
    machine = harness.print_header(f"kazakami against a cKDTree + numpy reference: "
                                   f"~{args.particles:,} air")
    print(f"building ~{args.particles:,} air and stepping until flames exist ...", flush=True)
    sim, setup = build(args)
    params = rs.ReferenceParams.from_scene(sim.scene)
    c = sim.counts()
    print(f"    {sim.particles.n:,} particles, {c['n_flame']:,} flames after "
          f"{setup['preroll_steps']} steps ({setup['preroll_s']:.1f} s)", flush=True)
    print("checking agreement ...", flush=True)
    agreement = check_forces(sim, params)
    step_check = check_step(sim, params)
    if args.wait_idle > 0:
        setup["other_cores_at_start"] = harness.wait_for_idle(args.wait_idle).other_cores
    print(f"measuring {args.steps} kazakami and {args.ref_steps} reference steps ...",
          flush=True)
    raw = measure(sim, args, params)
    code = harness.code_fingerprint()
    report = {"machine": machine, "scipy": scipy.__version__, "args": vars(args),
              "setup": setup, "params": params.__dict__, "agreement": agreement,
              "step_check": step_check, "summary": summarise(raw), "raw": raw,
              "threads": harness.threads_info(), "target_ratio": TARGET_RATIO,
              "code": f"{code['git']}/{code['src_sha1']}"}
    print_report(report)
    harness.print_footer(machine)
    harness.write_json(args.json, report)
    return 0


if __name__ == "__main__":
    sys.exit(main())
