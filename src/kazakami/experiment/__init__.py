"""Many runs in one command: the paper's experiments and parameter sweeps, each a plan of runs,
their execution (reusing finished runs, resuming stopped ones, on an executor: here, local
processes or a Dask cluster) and the comparison report."""

from .execute import ExperimentError, PlanResult, run_experiment, run_plan
from .plans import EXPERIMENTS, Experiment, plan_for
from .sweep import Sweep, SweepError, plan_sweep, run_sweep, write_sweep_report

__all__ = ["EXPERIMENTS", "Experiment", "ExperimentError", "PlanResult", "Sweep", "SweepError",
           "plan_for", "plan_sweep", "run_experiment", "run_plan", "run_sweep",
           "write_sweep_report"]
